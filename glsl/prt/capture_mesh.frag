#version 450
#extension GL_GOOGLE_include_directive : require
// cube_capture's environment geometry, shaded for what it sends toward the hero: emission, the
// light map (Lambert: albedo/π·E), the sky hemisphere term, and the scene's lights as Lambert
// diffuse, unshadowed (a 64² capture cannot resolve shadow-map detail; the hero's own shadowing
// is in its PRT transfer). No fog: the capture point is inside the scene.
#include "forward.glsl"
#include "color.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv1;
layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 2) uniform sampler2D lightmap;

const float PI = 3.14159265358979;

void main() {
    vec3 n = normalize(world_normal);
    vec3 albedo = pc.material.rgb;
    vec3 radiance = albedo * frame.ambient.rgb * (0.5 + 0.5 * n.y) + pc.emission.rgb;
    if (pc.lightmap.x > 0.5) {
        radiance += albedo / PI * texture(lightmap, uv1).rgb;
    }
    int count = min(int(frame.ambient.w), MAX_LIGHTS);
    for (int i = 0; i < count; ++i) {
        Light light = frame.lights[i];
        vec3 l = light.position.xyz;
        vec3 e = light.radiance.rgb;
        if (light.position.w != LIGHT_DIRECTIONAL) {
            vec3 to_light = light.position.xyz - world_pos;
            float d2 = max(dot(to_light, to_light), 1e-8);
            l = to_light * inversesqrt(d2);
            e /= d2;
            if (light.position.w == LIGHT_SPOT) {
                e *= smoothstep(light.axis.w, light.cone.x, dot(-l, light.axis.xyz));
            }
        }
        radiance += e * albedo / PI * max(dot(n, l), 0.0);
    }
    out_color = vec4(hdr_store(radiance), 1.0);
}
