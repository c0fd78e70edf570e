#version 450
#extension GL_GOOGLE_include_directive : require
// The hero, PRT-lit: albedo × the transfer-weighted SH lighting (clamped at 0), with band 1
// rotated per pixel to the normal map's (NORMAL_MAP) or else the bumped normal when asked (the
// seed's normal-mapped PRT), plus the
// scene's direct lights except the sun (it is in the SH, added by sh_project as a cone, and in
// the transfer's self-shadowing), plus the capture's reflection masked by specular occlusion
// from the visibility aperture of bands 0–1.
#include "forward.glsl"
#include "color.glsl"
#include "snow.glsl"
#include "sh_aperture.glsl"
#include "prt_shading.glsl"
#include "cotangent.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv1;
layout(location = 3) in vec3 prt_rest;
layout(location = 4) in vec3 prt_l1;
layout(location = 5) in vec4 visibility_bands;
layout(location = 0) out vec4 out_color;

layout(location = 6) flat in vec3 sh_l1[3];
layout(set = 0, binding = 13) uniform sampler2D atlas;

#if defined(NORMAL_MAP) || defined(FILE_MATERIAL)
// The hero's glTF material (engine::geometry::hero_material), one of the scene's: its block
// (binding 6) and five textures (7–11), sampled on TEXCOORD_0 (the skinned vertices' uv slot,
// `uv1` here) through each slot's KHR_texture_transform.
#include "material.glsl"
#endif

#ifdef NORMAL_MAP
// Its normal texture; the tangent frame comes from the screen derivatives of position and UV
// (a cotangent frame: skinning moves no tangents), as the cloth's does. material.factors.z:
// the texture's scale, on its tangent-space x and y (glTF).
vec3 mapped_normal(vec3 n) {
    vec2 uv = material_uv(2, uv1, uv1);
    vec3 tn = texture(normal_map, uv).xyz * 2.0 - 1.0;
    tn.xy *= material.factors.z;
    return cotangent_normal(n, world_pos, uv, dot(tn, tn) > 0.0 ? normalize(tn) : vec3(0.0, 0.0, 1.0));
}
#endif

#include "forward_light.glsl"

// pc.lightmap: x unused; y = 1 for band 1 per pixel; z = the light index to skip (the sun), −1 none;
// w = bump strength. pc.emission.a: the capture's face size.
void main() {
    vec3 nv = normalize(world_normal);
#ifdef NORMAL_MAP
    // The hero's own normal map; the procedural bump is for heroes without one.
    vec3 n = mapped_normal(nv);
#else
    vec3 n = bumped_normal(nv, world_pos, pc.lightmap.w);
#endif
    vec3 v = normalize(frame.eye.xyz - world_pos);
    // Accumulated snow on the hero's up-facing parts (shoulders, head).
    float snow = snow_cover(n.y, frame.fog.y);
#ifdef FILE_MATERIAL
    // The file's material, when the scene leaves it to the file: factors × textures (a slot
    // without one samples white, which multiplies by exactly 1); metallic in B and roughness
    // in G; occlusion in R, by its strength.
    vec3 base = material.base_color.rgb * texture(base_color_map, material_uv(0, uv1, uv1)).rgb;
    vec4 mr = texture(metallic_roughness_map, material_uv(1, uv1, uv1));
    float metallic = clamp(material.factors.x * mr.b, 0.0, 1.0);
    float rough = clamp(material.factors.y * mr.g, 0.0, 1.0);
    float occlusion = mix(1.0, texture(occlusion_map, material_uv(3, uv1, uv1)).r, material.factors.w);
    vec3 emitted = material.emissive.rgb * texture(emissive_map, material_uv(4, uv1, uv1)).rgb;
#else
    vec3 base = pc.material.rgb;
    float metallic = 0.0;
    float rough = pc.material.a;
    vec3 emitted = vec3(0.0);
    float occlusion = 1.0;
#endif
    vec3 albedo = mix(base, SNOW_ALBEDO, snow);
    metallic *= 1.0 - snow;
    float roughness = mix(rough, 0.8, snow);
    vec3 prt = prt_rest;
    if (pc.lightmap.y > 0.5) {
        vec3 t1 = rotate_band1(rotation_between(nv, n), prt_l1);
        prt += t1.x * sh_l1[0] + t1.y * sh_l1[1] + t1.z * sh_l1[2];
    }
    // Occlusion darkens the light the PRT and the capture bring (glTF: indirect light), not
    // the direct lights; the metal's share of the albedo reflects instead of diffusing.
    vec3 radiance = albedo * (1.0 - metallic) * max(prt, vec3(0.0)) * occlusion + emitted + pc.emission.rgb;
#ifdef SHADOW
    vec3 facet = facet_normal(world_pos);
#endif
    int count = min(int(frame.ambient.w), MAX_LIGHTS);
    for (int i = 0; i < count; ++i) {
        if (i == int(pc.lightmap.z)) {
            continue;
        }
        vec3 l;
        vec3 e = incoming(i, l);
#ifdef SHADOW
        if (i == int(frame.shadow.z)) {
            e *= visibility(world_pos, facet, l);
        }
#endif
        radiance += e * brdf_metal_cos(n, l, v, albedo, metallic, roughness);
    }
    // The reflection of the capture, masked where the vertex's own geometry hides it. The
    // lobe's half-angle grows with roughness (a heuristic: π/2 at roughness 1).
    vec3 r = reflect(-v, n);
    float lobe_cos = cos(clamp(rough, 0.02, 1.0) * 1.5707963);
    float hidden = specular_occlusion(visibility_cone(visibility_bands, nv), r, lobe_cos);
    vec3 f0 = mix(vec3(0.04), albedo, metallic);
    vec3 fresnel = f0 + (1.0 - f0) * pow(1.0 - max(dot(n, v), 0.0), 5.0);
    radiance += fresnel * (hidden * occlusion) * sample_atlas(atlas, r, pc.emission.a);
    float dist = max(length(frame.eye.xyz - world_pos) - frame.fog.x, 0.0);
    float transmittance = exp(-frame.fog_color.w * dist);
    out_color = vec4(hdr_store(mix(frame.fog_color.rgb, radiance, transmittance)), 1.0);
}
