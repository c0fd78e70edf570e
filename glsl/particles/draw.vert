#version 450
#extension GL_GOOGLE_include_directive : require
// particles: each particle (back to front, from the sorted entries) as a camera-facing quad.
// Per vertex: the SH ambient through the Henyey–Greenstein phase (its zonal expansion g^l),
// the shadow light's phase-weighted irradiance and — by default — its shadow-map visibility at
// the quad corner (the seed: the ordinary shadow map sampled per vertex, not per pixel).
#include "particles.glsl"
#include "particle_shading.glsl"

layout(std430, set = 0, binding = 1) readonly buffer State { Particle p[]; } state;
layout(std430, set = 0, binding = 2) readonly buffer Entries { uvec2 e[]; } entries;
layout(std430, set = 0, binding = 4) readonly buffer Coeffs { vec4 c[]; } sh;
#ifndef SHADOW_PER_PIXEL
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_map;
#endif

layout(location = 0) out vec2 uv;
layout(location = 1) out vec3 ambient;
layout(location = 2) out vec3 direct;      // irradiance × phase (× shadow when per vertex)
layout(location = 3) out vec3 light_coord; // shadow-map uv and depth
layout(location = 4) out float light_z;    // linear light depth (min/max lookup)
layout(location = 5) out float view_z;     // distance along the camera axis
layout(location = 6) out vec4 albedo_opacity;

// The shadow map's visibility at `world`: one comparison (PCF is left to the per-pixel knob).
float shadow_at(vec3 coord) {
#ifndef SHADOW_PER_PIXEL
    if (coord.x < 0.0 || coord.x > 1.0 || coord.y < 0.0 || coord.y > 1.0 || coord.z > 1.0) {
        return 1.0;
    }
    return textureLod(shadow_map, coord, 0.0);
#else
    return 1.0;
#endif
}

void main() {
    uint i = entries.e[gl_InstanceIndex].y;
    EmitterGpu em = emitters.e[emitter_of(i)];
    vec3 centre = state.p[i].pos_age.xyz;
    uv = SPRITE_CORNERS[gl_VertexIndex];
    vec3 world = centre + em.shape.x * (uv.x * pf.camera_right.xyz + uv.y * pf.camera_up.xyz);
    vec3 toward_viewer = normalize(pf.eye.xyz - world);
    float g = em.shape.z;
    vec3 c[16];
    int n = int(min(pf.counts.y, 16u));
    for (int k = 0; k < 16; ++k) {
        // Arithmetic, not a select on the uniform count (see hg_ambient).
        c[k] = sh.c[min(k, max(n - 1, 0))].rgb * float(k < n);
    }
    ambient = hg_ambient(g, toward_viewer, c, n);
    // The light's propagation direction and irradiance here.
    // Directional or point light by a select, not a branch on the uniform: lavapipe
    // re-specializes a shader on uniforms its control flow reads, anew each frame.
    float directional = float(pf.light_towards.w < 0.5);
    vec3 d = world - pf.light_towards.xyz;
    float d2 = max(dot(d, d), 1e-8);
    vec3 propagation = mix(d * inversesqrt(d2), -pf.light_towards.xyz, directional);
    vec3 e = pf.light_radiance.rgb / mix(d2, 1.0, directional);
    direct = e * hg_phase(g, dot(propagation, toward_viewer));
    vec4 lc = pf.light_view_proj * vec4(world, 1.0);
    light_coord = vec3(lc.xy / lc.w * 0.5 + 0.5, lc.z / lc.w);
    direct *= shadow_at(light_coord);
    light_z = light_depth(world);
    view_z = dot(world - pf.eye.xyz, cross(pf.camera_up.xyz, pf.camera_right.xyz));
    albedo_opacity = em.albedo_opacity;
    gl_Position = pf.view_proj * vec4(world, 1.0);
}
