#version 450
#extension GL_GOOGLE_include_directive : require
// particles: the sprite's disk, self-shadowed by the min/max target (the light crosses the
// part of the volume in front of the particle: exp(−d·ρ_avg)), faded where it meets the scene
// (soft particles), premultiplied for back-to-front blending onto the scene colour.
#include "particles.glsl"
#include "particle_shading.glsl"
#include "color.glsl"

layout(location = 0) in vec2 uv;
layout(location = 1) in vec3 ambient;
layout(location = 2) in vec3 direct;
layout(location = 3) in vec3 light_coord;
layout(location = 4) in float light_z;
layout(location = 5) in float view_z;
layout(location = 6) in vec4 albedo_opacity;
layout(location = 0) out vec4 out_color;

layout(set = 0, binding = 6) uniform sampler2D min_max;
layout(set = 0, binding = 7) uniform sampler2DMS scene_depth;
#ifdef SHADOW_PER_PIXEL
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_map;
#endif

// Pushed: x = 1 for the hair-shadow debug view (shadow term only).
layout(push_constant) uniform Push { vec4 view; } pc;

void main() {
    float r2 = dot(uv, uv);
    if (r2 > 1.0) {
        discard;
    }
    float mask = 1.0 - smoothstep(0.5, 1.0, r2);
    float shadow = 1.0;
#ifdef SHADOW_PER_PIXEL
    if (light_coord.x >= 0.0 && light_coord.x <= 1.0 && light_coord.y >= 0.0 && light_coord.y <= 1.0 && light_coord.z <= 1.0) {
        shadow = texture(shadow_map, light_coord);
    }
#endif
    float atten = particle_attenuation(texture(min_max, light_coord.xy), light_z);
    float d = texelFetch(scene_depth, ivec2(gl_FragCoord.xy), 0).r;
    float fade = soft_fade(d, view_z, pf.eye.w, pf.camera_right.w, pf.camera_up.w);
    vec3 colour = albedo_opacity.rgb * (ambient + direct * shadow * atten);
    if (pc.view.x > 0.5) {
        colour = vec3(atten * shadow);
    }
    float alpha = albedo_opacity.a * mask * fade;
    out_color = vec4(hdr_store(colour) * alpha, alpha);
}
