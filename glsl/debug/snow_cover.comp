#version 450
#extension GL_GOOGLE_include_directive : require
// Evaluates snow_cover at sample points (up, amount), for the test that holds it to its f64
// twin (engine/tests/terrain.rs).
#include "snow.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer In { vec2 samples[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { float cover[]; };
layout(push_constant) uniform Push {
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.count) {
        cover[i] = snow_cover(samples[i].x, samples[i].y);
    }
}
