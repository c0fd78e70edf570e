#version 450
#extension GL_GOOGLE_include_directive : require
// glTF metallic-roughness materials under the forward lights: base colour (sRGB texture ×
// factor), metallic and roughness (B and G of their texture × factors), the tangent-space
// normal map (scaled in xy), occlusion on the ambient term (R, by its strength) and emissive
// (sRGB texture × factor), through forward_light.glsl's metallic-roughness BRDF. The same lights, shadow, snow and fog as forward/lit.frag.
// DEFORMED: a skinned part drawn from the skinning pass's output (forward/lit.vert, the plain
// layout): its uv slot carries TEXCOORD_0, the only set, and its normal map is applied in a
// cotangent frame (skinning moves no tangents).
#include "forward.glsl"
#include "color.glsl"
#include "snow.glsl"
#include "material.glsl"
#include "cotangent.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv1;
#ifndef DEFORMED
layout(location = 3) in vec4 world_tangent;
layout(location = 4) in vec2 uv0;
#endif
layout(location = 0) out vec4 out_color;

#include "forward_light.glsl"

void main() {
#ifdef DEFORMED
    vec2 uv0 = uv1;
    // The cotangent frame takes derivatives: before any discard, in uniform control flow.
    vec3 n = normalize(world_normal);
    vec2 normal_uv = material_uv(2, uv0, uv1);
    vec3 tn = texture(normal_map, normal_uv).xyz * 2.0 - 1.0;
    tn.xy *= material.factors.z;
    n = cotangent_normal(n, world_pos, normal_uv, dot(tn, tn) > 0.0 ? normalize(tn) : vec3(0.0, 0.0, 1.0));
#endif
    vec4 base = material.base_color * texture(base_color_map, material_uv(0, uv0, uv1));
    if (material.emissive.w > 0.0 && base.a < material.emissive.w) {
        discard;
    }
    vec4 mr = texture(metallic_roughness_map, material_uv(1, uv0, uv1));
    float metallic = clamp(material.factors.x * mr.b, 0.0, 1.0);
    float roughness = clamp(material.factors.y * mr.g, 0.0, 1.0);
#ifndef DEFORMED
    vec3 n = normalize(world_normal);
    vec3 t = world_tangent.xyz - n * dot(n, world_tangent.xyz);
    if (dot(t, t) > 1e-12) {
        t = normalize(t);
        vec3 b = cross(n, t) * (world_tangent.w < 0.0 ? -1.0 : 1.0);
        vec3 tn = texture(normal_map, material_uv(2, uv0, uv1)).xyz * 2.0 - 1.0;
        tn.xy *= material.factors.z;
        vec3 m = t * tn.x + b * tn.y + n * tn.z;
        n = dot(m, m) > 0.0 ? normalize(m) : n;
    }
#endif
    float occlusion = mix(1.0, texture(occlusion_map, material_uv(3, uv0, uv1)).r, material.factors.w);
    vec3 emitted = material.emissive.rgb * texture(emissive_map, material_uv(4, uv0, uv1)).rgb;
    vec3 v = normalize(frame.eye.xyz - world_pos);
    float snow = snow_cover(n.y, frame.fog.y);
    vec3 albedo = mix(base.rgb, SNOW_ALBEDO, snow);
    metallic *= 1.0 - snow;
    roughness = mix(roughness, 0.8, snow);
    vec3 radiance = albedo * (1.0 - metallic) * frame.ambient.rgb * (0.5 + 0.5 * n.y) * occlusion;
    radiance += emitted + pc.emission.rgb;
#ifdef SHADOW
    vec3 facet = facet_normal(world_pos);
#endif
    int count = min(int(frame.ambient.w), MAX_LIGHTS);
    for (int i = 0; i < count; ++i) {
        vec3 l;
        vec3 e = incoming(i, l);
#ifdef SHADOW
        if (i == int(frame.shadow.z)) {
            e *= visibility(world_pos, facet, l);
        }
#endif
        radiance += e * brdf_metal_cos(n, l, v, albedo, metallic, roughness);
    }
    float dist = max(length(frame.eye.xyz - world_pos) - frame.fog.x, 0.0);
    float transmittance = exp(-frame.fog_color.w * dist);
    out_color = vec4(hdr_store(mix(frame.fog_color.rgb, radiance, transmittance)), 1.0);
}
