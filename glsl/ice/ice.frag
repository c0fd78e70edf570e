#version 450
#extension GL_GOOGLE_include_directive : require
// The ice (the seed): the hero's reflection by N rays in a cone around the reflection vector
// against her oriented box (the fraction that hit lerps her colour in), the scene behind
// refracted from a copy of the scene colour at the refracted ray's offset through the sheet's
// depth (samples in front of the ice rejected by depth), absorbed along the refracted path,
// under a Schlick Fresnel for n = 1.31. Drawn after `forward` into the resolved HDR target,
// depth-tested by hand against the MSAA scene depth.
#define NO_FORWARD_PUSH
#include "forward.glsl"
#include "color.glsl"
#include "ice.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
// The sheet's own (u, v) across each face: frost thickens towards the edges.
layout(location = 2) in vec2 sheet_uv;
layout(location = 0) out vec4 out_color;

layout(set = 0, binding = 1) uniform sampler2D scene_copy;
layout(set = 0, binding = 2) uniform sampler2DMS scene_depth;

// centre.w: rays; axis_x.w: cos(cone half-angle); axis_y.w: depth d; axis_z.w: absorption
// per metre; hero.rgb: the hero's flat colour; tint.rgb: the ice's colour.
layout(push_constant) uniform IcePush {
    vec4 centre;
    vec4 axis_x;
    vec4 axis_y;
    vec4 axis_z;
    vec4 half_extent;
    vec4 hero;
    vec4 tint;
} ice;

// Reflectance at normal incidence of ice (n = 1.31): ((n − 1)/(n + 1))².
const float ICE_F0 = 0.0165;

void main() {
    float scene_z = texelFetch(scene_depth, ivec2(gl_FragCoord.xy), 0).r;
    if (scene_z < gl_FragCoord.z) {
        discard;  // something nearer hides the ice
    }
    vec3 n = normalize(world_normal);
    vec3 v = normalize(frame.eye.xyz - world_pos);
    mat3 axes = mat3(ice.axis_x.xyz, ice.axis_y.xyz, ice.axis_z.xyz);
    float hit = ice_hit_fraction(world_pos, reflect(-v, n), ice.axis_x.w, uint(ice.centre.w), ice.centre.xyz, axes, ice.half_extent.xyz);
    vec3 env = frame.ambient.rgb;
    vec3 reflected = mix(env, ice.hero.rgb, hit);
    float fresnel = ICE_F0 + (1.0 - ICE_F0) * pow(1.0 - max(dot(n, v), 0.0), 5.0);

    // The tangent frame of the surface, and the eye in it.
    vec3 t = abs(n.y) < 0.999 ? normalize(cross(vec3(0.0, 1.0, 0.0), n)) : vec3(1.0, 0.0, 0.0);
    vec3 b = cross(n, t);
    vec3 to_eye = vec3(dot(v, t), dot(v, b), dot(v, n));
    float d = ice.axis_y.w;
    vec2 offset = ice_parallax_offset(to_eye, d);
    vec4 clip = frame.view_proj * vec4(world_pos + t * offset.x + b * offset.y - n * d, 1.0);
    vec2 size = vec2(textureSize(scene_copy, 0));
    vec2 here = gl_FragCoord.xy / size;
    vec2 uv = clip.w > 0.0 ? clamp(clip.xy / clip.w * 0.5 + 0.5, vec2(0.0), vec2(1.0)) : here;
    // A refracted sample of something in front of the ice would pull it through: reject it.
    float z_at = texelFetch(scene_depth, ivec2(min(uv * size, size - 1.0)), 0).r;
    if (z_at < gl_FragCoord.z) {
        uv = here;
    }
    vec3 behind = texture(scene_copy, uv).rgb;
    float sin_t = min(length(to_eye.xy), 1.0) / ICE_ETA;
    float path = d / sqrt(1.0 - sin_t * sin_t);
    vec3 transmitted = exp(-ice.axis_z.w * path * (vec3(1.0) - ice.tint.rgb));
    // Frost near the sheet's rim scatters more of the light back (the ice is cloudier there).
    vec2 rim = abs(sheet_uv - 0.5) * 2.0;
    float frost = smoothstep(0.7, 1.0, max(rim.x, rim.y));
    transmitted *= 1.0 - 0.6 * frost;
    vec3 body = transmitted * behind + (vec3(1.0) - transmitted) * ice.tint.rgb * env;
    out_color = vec4(hdr_store(fresnel * reflected + (1.0 - fresnel) * body), 1.0);
}
