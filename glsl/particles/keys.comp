#version 450
#extension GL_GOOGLE_include_directive : require
// particles_keys: the sort entries for back-to-front blending: key = the f32 bits of the
// particle's distance from the camera (positive floats order like their bits), value = its
// index. Padding up to the sort's power-of-two capacity gets key 0 and sorts last.
#include "particles.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer State { Particle p[]; } state;
layout(std430, set = 0, binding = 2) writeonly buffer Entries { uvec2 e[]; } entries;
layout(push_constant) uniform Push { uint capacity; } pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.capacity) {
        return;
    }
    if (i >= pf.counts.z) {
        entries.e[i] = uvec2(0u, i);
        return;
    }
    // Never 0 or NaN: at least the smallest normal float, so real particles sort before padding.
    float d = max(distance(state.p[i].pos_age.xyz, pf.eye.xyz), 1.17549435e-38);
    entries.e[i] = uvec2(floatBitsToUint(d), i);
}
