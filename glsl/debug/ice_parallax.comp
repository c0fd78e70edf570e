#version 450
#extension GL_GOOGLE_include_directive : require
// ice_parallax_offset for many eye directions, for the test against parallax_offset_f64 and
// the grazing bound (engine/tests/ice.rs).
#include "ice.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer In { vec4 eyes[]; };  // xyz to_eye, w thickness
layout(std430, set = 0, binding = 1) writeonly buffer Out { vec2 offsets[]; };
layout(push_constant) uniform Push {
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.count) {
        offsets[i] = ice_parallax_offset(eyes[i].xyz, eyes[i].w);
    }
}
