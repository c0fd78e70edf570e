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
layout(set = 0, binding = 6) uniform sampler2D atlas;

#ifdef NORMAL_MAP
// The hero's glTF normal texture on TEXCOORD_0 (the skinned vertices' uv slot). Its tangent
// frame comes from the screen derivatives of position and UV (a cotangent frame: skinning
// moves no tangents), as the cloth's does.
layout(set = 0, binding = 7) uniform sampler2D hero_normal_map;

// pc.lightmap.x: the normal texture's scale, on its tangent-space x and y (glTF).
vec3 mapped_normal(vec3 n) {
    vec3 tn = texture(hero_normal_map, uv1).xyz * 2.0 - 1.0;
    tn.xy *= pc.lightmap.x;
    return cotangent_normal(n, world_pos, uv1, dot(tn, tn) > 0.0 ? normalize(tn) : vec3(0.0, 0.0, 1.0));
}
#endif

#ifdef FILE_MATERIAL
// The hero's glTF metallic-roughness material (hero_textures.rs), when the scene leaves the
// material to the file: its factors here, its textures on TEXCOORD_0 below (base colour and
// emissive sRGB, decoded by the hardware; metallic in B and roughness in G; occlusion in R).
layout(set = 0, binding = 12) uniform HeroMaterial {
    vec4 base_color;
    vec4 factors;   // metallic, roughness, (unused), occlusion strength
    vec4 emissive;
} hero_material;
#endif
#ifdef BASE_COLOR
layout(set = 0, binding = 8) uniform sampler2D hero_base_color;
#endif
#ifdef METALLIC_ROUGHNESS
layout(set = 0, binding = 9) uniform sampler2D hero_metallic_roughness;
#endif
#ifdef OCCLUSION
layout(set = 0, binding = 10) uniform sampler2D hero_occlusion;
#endif
#ifdef EMISSIVE
layout(set = 0, binding = 11) uniform sampler2D hero_emissive;
#endif

#include "forward_light.glsl"

// pc.lightmap: x = the normal texture's scale; y = 1 for band 1 per pixel; z = the light index to skip (the sun), −1 none;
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
    vec3 base = hero_material.base_color.rgb;
    float metallic = hero_material.factors.x;
    float rough = hero_material.factors.y;
    vec3 emitted = hero_material.emissive.rgb;
    float occlusion = 1.0;
#else
    vec3 base = pc.material.rgb;
    float metallic = 0.0;
    float rough = pc.material.a;
    vec3 emitted = vec3(0.0);
    float occlusion = 1.0;
#endif
#ifdef BASE_COLOR
    base *= texture(hero_base_color, uv1).rgb;
#endif
#ifdef METALLIC_ROUGHNESS
    vec4 mr = texture(hero_metallic_roughness, uv1);
    metallic = clamp(metallic * mr.b, 0.0, 1.0);
    rough = clamp(rough * mr.g, 0.0, 1.0);
#endif
#ifdef OCCLUSION
    occlusion = mix(1.0, texture(hero_occlusion, uv1).r, hero_material.factors.w);
#endif
#ifdef EMISSIVE
    emitted *= texture(hero_emissive, uv1).rgb;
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
