#version 450
#extension GL_GOOGLE_include_directive : require
// cube_capture's environment geometry, shaded for what it sends toward the hero: emission, the
// light map (Lambert: albedo/π·E), the sky hemisphere term, and the scene's lights as Lambert
// diffuse, unshadowed (a 64² capture cannot resolve shadow-map detail; the hero's own shadowing
// is in its PRT transfer). No fog: the capture point is inside the scene.
// TEXTURED: a glTF metallic-roughness material — base colour (sRGB texture × factor, alpha
// mask), its diffuse share (1 − metallic), occlusion on the ambient term and emissive; the
// normal map is left out (a 64² face cannot resolve it).
#include "forward.glsl"
#include "color.glsl"
#ifdef TEXTURED
#include "material.glsl"
layout(location = 3) in vec2 uv0;
#endif

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv1;
layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 2) uniform sampler2D lightmap;

const float PI = 3.14159265358979;

void main() {
    vec3 n = normalize(world_normal);
#ifdef TEXTURED
    vec4 base = material.base_color * texture(base_color_map, material_uv(0, uv0, uv1));
    if (material.emissive.w > 0.0 && base.a < material.emissive.w) {
        discard;
    }
    float metallic = clamp(material.factors.x * texture(metallic_roughness_map, material_uv(1, uv0, uv1)).b, 0.0, 1.0);
    vec3 albedo = base.rgb * (1.0 - metallic);
    float occlusion = mix(1.0, texture(occlusion_map, material_uv(3, uv0, uv1)).r, material.factors.w);
    vec3 emitted = material.emissive.rgb * texture(emissive_map, material_uv(4, uv0, uv1)).rgb;
#else
    vec3 albedo = pc.material.rgb;
    const float occlusion = 1.0;
    const vec3 emitted = vec3(0.0);
#endif
    vec3 radiance = albedo * frame.ambient.rgb * (0.5 + 0.5 * n.y) * occlusion + pc.emission.rgb + emitted;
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
