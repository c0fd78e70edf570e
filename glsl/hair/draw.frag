#version 450
#extension GL_GOOGLE_include_directive : require
// hair: cards drawn after `forward` onto the scene colour, depth-tested by hand against the
// scene's depth (sample 0), alpha-tested strands (no sorting). Kajiya–Kay diffuse
// (sin of the angle between strand and light) from the shadow light, shadowed by the shadow
// map and by the hair's own thickness term from min_max_depth, plus the SH ambient (c0).
#include "particles.glsl"
#include "particle_shading.glsl"
#include "color.glsl"
layout(location = 0) in vec3 world;
layout(location = 1) in vec3 tangent;
layout(location = 2) in vec2 uv;
layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 4) readonly buffer Coeffs { vec4 c[]; } sh;
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_map;
layout(set = 0, binding = 6) uniform sampler2D min_max;
layout(set = 0, binding = 7) uniform sampler2DMS scene_depth;
layout(push_constant) uniform Push {
    vec4 albedo;  // rgb; w: 1 for the hair-shadow debug view
} pc;

void main() {
    // Strands across the card, thinning to the tip.
    float strands = abs(fract(uv.x * 4.0 + 0.5) - 0.5) * 2.0;
    if (strands > 1.0 - 0.6 * uv.y || gl_FragCoord.z > texelFetch(scene_depth, ivec2(gl_FragCoord.xy), 0).r) {
        discard;
    }
    vec4 lc = pf.light_view_proj * vec4(world, 1.0);
    vec3 coord = vec3(lc.xy / lc.w * 0.5 + 0.5, lc.z / lc.w);
    float shadow = 1.0;
    if (coord.x >= 0.0 && coord.x <= 1.0 && coord.y >= 0.0 && coord.y <= 1.0 && coord.z <= 1.0) {
        shadow = texture(shadow_map, coord);
    }
    float atten = particle_attenuation(texture(min_max, coord.xy), light_depth(world));
    // Directional or point light by a select, not a branch on the uniform: lavapipe
    // re-specializes a shader on uniforms its control flow reads, anew each frame.
    float directional = float(pf.light_towards.w < 0.5);
    vec3 d = pf.light_towards.xyz - world;
    float d2 = max(dot(d, d), 1e-8);
    vec3 l = mix(d * inversesqrt(d2), pf.light_towards.xyz, directional);
    vec3 e = pf.light_radiance.rgb / mix(d2, 1.0, directional);
    float tl = dot(normalize(tangent), l);
    float kajiya = sqrt(max(1.0 - tl * tl, 0.0));
    vec3 ambient = sh.c[0].rgb * 0.282094791773878143;
    vec3 colour = pc.albedo.rgb * (ambient + e * kajiya * shadow * atten / 3.14159265);
    if (pc.albedo.w > 0.5) {
        colour = vec3(shadow * atten);
    }
    out_color = vec4(hdr_store(colour), 1.0);
}
