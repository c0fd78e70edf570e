#version 450
#extension GL_GOOGLE_include_directive : require
// s_curve_lut: bakes the shot's S-curve into `size` entries at x = i / (size − 1), each frame.
// CPU twin: CurveControls::bake_lut.
#include "s_curve.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) writeonly buffer CurveLut { float curve_lut[]; };

layout(push_constant) uniform Push {
    uint size;
    uint pad0;
    vec2 points[6];
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.size) {
        curve_lut[i] = s_curve(pc.points, float(i) / float(pc.size - 1u));
    }
}
