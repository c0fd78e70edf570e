#version 450
#extension GL_GOOGLE_include_directive : require
// Directional, point and spot lights through a simple physically based BRDF (Lambert diffuse
// plus GGX / Smith-Schlick / Schlick-Fresnel specular, as in Karis 2013, "Real Shading in
// Unreal Engine 4"), a sky hemisphere term and the baked light map, in linear HDR radiance,
// with exponential distance fog beyond the shot's fog start.
#include "forward.glsl"
#include "color.glsl"
#include "snow.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv1;
layout(location = 0) out vec4 out_color;

#include "forward_light.glsl"

void main() {
    vec3 n = normalize(world_normal);
    vec3 v = normalize(frame.eye.xyz - world_pos);
    // Accumulated snow on what faces up (the tops of props, the hero's shoulders).
    float snow = snow_cover(n.y, frame.fog.y);
    vec3 albedo = mix(pc.material.rgb, SNOW_ALBEDO, snow);
    float roughness = mix(pc.material.a, 0.8, snow);
    // Lambert under a uniform sky of radiance L gives albedo · L; the hemisphere weight fades
    // it towards the ground.
    vec3 radiance = albedo * frame.ambient.rgb * (0.5 + 0.5 * n.y);
    if (pc.lightmap.x > 0.5) {
        // The light map holds irradiance: Lambert turns it into albedo / π · E.
        radiance += albedo / PI * texture(lightmap, uv1).rgb;
    }
    radiance += pc.emission.rgb;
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
