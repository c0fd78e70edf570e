#version 450
#extension GL_GOOGLE_include_directive : require
// Directional lights, a sky hemisphere term and Blinn-Phong specular, in linear HDR radiance.
#include "forward.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 0) out vec4 out_color;

const vec3 ALBEDO = vec3(0.72, 0.18, 0.16);

void main() {
    vec3 n = normalize(world_normal);
    vec3 v = normalize(pc.eye.xyz - world_pos);
    vec3 radiance = ALBEDO * scene.ambient.rgb * (0.5 + 0.5 * n.y);
    int count = min(int(scene.ambient.w), MAX_LIGHTS);
    for (int i = 0; i < count; ++i) {
        vec3 l = scene.lights[i].direction.xyz;
        vec3 h = normalize(l + v);
        float ndl = max(dot(n, l), 0.0);
        float spec = pow(max(dot(n, h), 0.0), 64.0) * ndl;
        radiance += scene.lights[i].radiance.rgb * (ALBEDO * ndl + 0.8 * spec);
    }
    out_color = vec4(radiance, 1.0);
}
