// The particle passes' shared interface: the per-frame block (written by the host,
// engine::techniques::particles::draw::ParticleFrame) and the emitter table.
#ifndef PARTICLES_GLSL
#define PARTICLES_GLSL
#include "particle_sim.glsl"

layout(set = 0, binding = 0) uniform ParticleFrame {
    mat4 light_view_proj;
    vec4 light_eye;      // xyz: the shadow light's eye; w: near
    vec4 light_forward;  // xyz: its unit viewing axis; w: far
    vec4 light_right;    // xyz: its image's right axis (world)
    vec4 light_up;       // xyz: its image's up axis (world)
    vec4 light_towards;  // xyz: unit vector towards the light (directional) or its position; w: 0 directional, 1 spot
    vec4 light_radiance; // rgb: irradiance (directional) or intensity (spot); w: cos of the spot's half-angle
    mat4 view_proj;
    vec4 eye;            // xyz: camera; w: near
    vec4 camera_right;   // xyz; w: far
    vec4 camera_up;      // xyz; w: soft-particle scale (1/m)
    uvec4 counts;        // x: emitters; y: SH coefficients; z: particles
} pf;

struct EmitterGpu {
    vec4 albedo_opacity;
    vec4 shape;   // x: sprite radius (m); y: density (1/m); z: HG g
    uvec4 range;  // x: first particle; y: count
};

layout(std430, set = 0, binding = 3) readonly buffer Emitters { EmitterGpu e[]; } emitters;

// The emitter particle i belongs to (few emitters: a linear scan). The count is the table's
// own length, not the frame block's: lavapipe re-specializes a shader on uniforms that bound
// its loops, anew each frame.
uint emitter_of(uint i) {
    uint n = uint(emitters.e.length());
    for (uint k = 0u; k + 1u < n; ++k) {
        if (i < emitters.e[k].range.x + emitters.e[k].range.y) {
            return k;
        }
    }
    return n - 1u;
}

// Linear depth in [0, 1] over the shadow light's range, along its axis.
float light_depth(vec3 world) {
    return (dot(world - pf.light_eye.xyz, pf.light_forward.xyz) - pf.light_eye.w) / (pf.light_forward.w - pf.light_eye.w);
}

const vec2 SPRITE_CORNERS[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1), vec2(-1, 1));

#endif
