#version 450
#extension GL_GOOGLE_include_directive : require
// The mountains: the generated normal map (full resolution whatever the chunk's level of
// detail), the slope snow/rock blend with the seed's vertex-colour overrides, the forward
// lights (the shadow light with PCF, the sky's sun) and fog. BACKGROUND: the cheaper shader of
// far chunks, without the detail normal and with a single shadow tap. MATERIAL: the rock is
// `[terrain] rock_material`'s glTF metallic-roughness material (material.glsl) tiled over world
// x, z every 1 / pc.emission.w metres — base colour, metallic and roughness, its normal map
// (in the ground's frame: t along +x, b = n × t; main shader only), occlusion on the sky term
// and emissive — where the procedural rock colour would be; snow stays procedural.
#include "forward.glsl"
#include "color.glsl"
#include "terrain_blend.glsl"
#include "snow.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec4 paint;
layout(location = 4) in vec3 world_tangent;
layout(location = 0) out vec4 out_color;

// The terrain's normals at every height sample, n·0.5 + 0.5.
layout(set = 0, binding = 3) uniform sampler2D terrain_normals;
#ifdef MATERIAL
#include "material.glsl"
#endif

#ifdef BACKGROUND
#define PCF_RADIUS 0
#endif
#include "forward_light.glsl"

// pc.lightmap: blend knobs (slope_snow, slope_rock, snow_line, snow_fade); pc.material: x the
// terrain's height, y its base (world y of height 0), z snow roughness, w rock roughness.
const vec3 SNOW = vec3(0.86, 0.88, 0.92);
const vec3 ROCK = vec3(0.32, 0.29, 0.27);

// A cheap procedural detail normal for bumpy snow and rock: ripples along the surface's
// tangent frame (t along +x, b = n × t).
vec3 detail(vec3 p, vec3 n, vec3 t) {
    vec2 d = vec2(sin(p.x * 2.3 + 1.7 * sin(p.z * 0.9)), cos(p.z * 2.1 + 1.3 * sin(p.x * 1.1)));
    t = normalize(t - n * dot(n, t));
    return (t * d.x + cross(n, t) * d.y) * 0.18;
}

void main() {
    vec3 n = normalize(texture(terrain_normals, uv).xyz * 2.0 - 1.0);
    float height = clamp((world_pos.y - pc.material.y) / max(pc.material.x, 1e-6), 0.0, 1.0);
    vec2 m = terrain_material(n.y, height, paint.rgb, pc.lightmap);
#ifndef BACKGROUND
    // The ripples fade out with distance before they alias (about 2 m per ripple).
    float near = 1.0 - smoothstep(20.0, 60.0, length(frame.eye.xyz - world_pos));
    n = normalize(n + near * m.y * detail(world_pos, n, world_tangent));
#endif
#ifdef MATERIAL
    vec2 tuv = world_pos.xz * pc.emission.w;
    vec4 rock_base = material.base_color * texture(base_color_map, material_uv(0, tuv, tuv));
    vec4 rock_mr = texture(metallic_roughness_map, material_uv(1, tuv, tuv));
    float rock_metallic = clamp(material.factors.x * rock_mr.b, 0.0, 1.0);
    float rock_roughness = clamp(material.factors.y * rock_mr.g, 0.0, 1.0);
    float rock_occlusion = mix(1.0, texture(occlusion_map, material_uv(3, tuv, tuv)).r, material.factors.w);
    vec3 rock_emitted = material.emissive.rgb * texture(emissive_map, material_uv(4, tuv, tuv)).rgb;
#ifndef BACKGROUND
    {
        vec3 tn = texture(normal_map, material_uv(2, tuv, tuv)).xyz * 2.0 - 1.0;
        tn.xy *= material.factors.z;
        vec3 t = world_tangent - n * dot(n, world_tangent);
        if (dot(t, t) > 1e-12) {
            t = normalize(t);
            vec3 w = t * tn.x + cross(n, t) * tn.y + n * tn.z;
            // The rock's share of the ground takes its normal map.
            w = mix(n, dot(w, w) > 0.0 ? normalize(w) : n, 1.0 - m.x);
            n = dot(w, w) > 0.0 ? normalize(w) : n;
        }
    }
#endif
#else
    const vec3 rock_base = ROCK;
    float rock_roughness = pc.material.w;
#endif
    // Accumulated snow lies over the material, smooth where it covers.
    float fresh = snow_cover(n.y, frame.fog.y);
    m.x = max(m.x, fresh);
    vec3 albedo = mix(rock_base.rgb, SNOW, m.x);
    float roughness = mix(rock_roughness, pc.material.z, m.x);
    vec3 v = normalize(frame.eye.xyz - world_pos);
#ifdef MATERIAL
    // The rock's metal, occlusion and emission in its share of the ground.
    float metallic = rock_metallic * (1.0 - m.x);
    vec3 radiance = albedo * (1.0 - metallic) * frame.ambient.rgb * (0.5 + 0.5 * n.y) * mix(rock_occlusion, 1.0, m.x);
    radiance += rock_emitted * (1.0 - m.x);
#else
    const float metallic = 0.0;
    vec3 radiance = albedo * frame.ambient.rgb * (0.5 + 0.5 * n.y);
#endif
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
