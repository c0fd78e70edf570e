#version 450
#extension GL_GOOGLE_include_directive : require
// Test-only: runs particle_shading.glsl on records from a storage buffer, for
// engine/tests/particles_phase.rs to compare with the f64 twins
// (engine::techniques::particles::phase). Every record evaluates every function.
#include "particle_shading.glsl"

layout(local_size_x = 64) in;

struct Record {
    vec4 hg;          // x: g, y: cos θ
    vec4 min_max;     // the min/max-depth texel
    vec4 depth;       // x: particle light depth, y: scene depth d, z: particle view depth, w: soft scale
    vec4 planes;      // x: near, y: far
    vec4 viewer;      // xyz: toward the viewer
    ivec4 misc;       // x: SH coefficient count
    vec4 sh[16];      // xyz: RGB coefficients
};

struct Result {
    vec4 scalars;     // hg_phase, particle_attenuation, receiver_attenuation, soft_fade
    vec4 depth;       // x: linear_depth(scene depth)
    vec4 ambient;     // xyz: hg_ambient
};

layout(std430, set = 0, binding = 0) readonly buffer Records { Record r[]; } records;
layout(std430, set = 0, binding = 1) writeonly buffer Results { Result r[]; } results;
layout(push_constant) uniform Push { uint count; } pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Record rec = records.r[i];
    vec3 c[SH_MAX_COEFFS];
    for (int k = 0; k < SH_MAX_COEFFS; ++k) {
        c[k] = rec.sh[k].xyz;
    }
    results.r[i].scalars = vec4(
        hg_phase(rec.hg.x, rec.hg.y),
        particle_attenuation(rec.min_max, rec.depth.x),
        receiver_attenuation(rec.min_max),
        soft_fade(rec.depth.y, rec.depth.z, rec.planes.x, rec.planes.y, rec.depth.w));
    results.r[i].depth = vec4(linear_depth(rec.depth.y, rec.planes.x, rec.planes.y), 0.0, 0.0, 0.0);
    results.r[i].ambient = vec4(hg_ambient(rec.hg.x, rec.viewer.xyz, c, rec.misc.x), 0.0);
}
