#version 450
#extension GL_GOOGLE_include_directive : require
// ice_slab on rays against one box, for the test that holds it to slab_f64 (engine/tests/ice.rs).
#include "ice.glsl"
layout(local_size_x = 64) in;
struct Ray {
    vec4 o;  // xyz origin
    vec4 d;  // xyz direction
};
layout(std430, set = 0, binding = 0) readonly buffer In { Ray rays[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { vec4 result[]; };  // x hit, y near, z far
layout(push_constant) uniform Push {
    vec4 lo;
    vec4 hi;
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    vec2 range;
    bool hit = ice_slab(rays[i].o.xyz, rays[i].d.xyz, pc.lo.xyz, pc.hi.xyz, range);
    result[i] = vec4(hit ? 1.0 : 0.0, range, 0.0);
}
