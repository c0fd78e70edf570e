#version 450
#extension GL_GOOGLE_include_directive : require
// ice_hit_fraction for many shading points, for the test against hit_fraction_f64 and a
// Monte-Carlo reference (engine/tests/ice.rs).
#include "ice.glsl"
layout(local_size_x = 64) in;
struct Query {
    vec4 o;     // xyz origin
    vec4 axis;  // xyz unit reflection vector, w cos(half-angle)
};
layout(std430, set = 0, binding = 0) readonly buffer In { Query queries[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { float fraction[]; };
layout(push_constant) uniform Push {
    vec4 centre;
    vec4 axis_x;
    vec4 axis_y;
    vec4 axis_z;
    vec4 half_extent;
    uint count;
    uint rays;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    mat3 axes = mat3(pc.axis_x.xyz, pc.axis_y.xyz, pc.axis_z.xyz);
    Query q = queries[i];
    fraction[i] = ice_hit_fraction(q.o.xyz, q.axis.xyz, q.axis.w, pc.rays, pc.centre.xyz, axes, pc.half_extent.xyz);
}
