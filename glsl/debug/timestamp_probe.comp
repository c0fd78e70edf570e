#version 450
#extension GL_GOOGLE_include_directive : require
// The compute twin of timestamp_probe.frag: the same arithmetic per invocation, so twice the
// workgroups is twice the work (timestamp_check.rs). Every invocation stores its result (the
// workgroup's invocations share 64 floats; which one lands does not matter), so no compiler can
// drop the work: a store behind a condition it can prove false (x > 2 for a fract) can.
#include "timestamp_probe.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) writeonly buffer Out { float values[]; };

void main() {
    uvec3 id = gl_GlobalInvocationID;
    float x = probe_work(float(id.x) + 0.37 * float(id.y));
    values[gl_LocalInvocationIndex] = x;
}
