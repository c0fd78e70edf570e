#version 450
#extension GL_GOOGLE_include_directive : require
// The garment: the forward lights (shadow light with PCF, the sky's sun), snow, fog, with the
// wrinkle normal map blended in by the wrinkle weight. The map's tangent frame comes from the
// screen derivatives of position and UV (a cotangent frame: skinning moves no tangents).
#include "forward.glsl"
#include "color.glsl"
#include "snow.glsl"
#include "cotangent.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in float wrinkle;
layout(location = 0) out vec4 out_color;

layout(set = 0, binding = 5) uniform sampler2D wrinkle_map;

#include "forward_light.glsl"

// The wrinkle map's normal in world space around n.
vec3 wrinkled(vec3 n, vec2 st) {
    return cotangent_normal(n, world_pos, st, texture(wrinkle_map, st).xyz * 2.0 - 1.0);
}

void main() {
    vec3 n0 = normalize(world_normal);
    // pc.lightmap.z: how often the map repeats over the UV square.
    vec3 nw = wrinkled(n0, uv * pc.lightmap.z);
    vec3 n = normalize(mix(n0, nw, wrinkle));
    vec3 v = normalize(frame.eye.xyz - world_pos);
    float snow = snow_cover(n.y, frame.fog.y);
    vec3 albedo = mix(pc.material.rgb, SNOW_ALBEDO, snow);
    float roughness = mix(pc.material.a, 0.8, snow);
    vec3 radiance = albedo * frame.ambient.rgb * (0.5 + 0.5 * n.y);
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
        radiance += e * brdf_cos(n, l, v, albedo, roughness);
    }
    float dist = max(length(frame.eye.xyz - world_pos) - frame.fog.x, 0.0);
    float transmittance = exp(-frame.fog_color.w * dist);
    out_color = vec4(hdr_store(mix(frame.fog_color.rgb, radiance, transmittance)), 1.0);
}
