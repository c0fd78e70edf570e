#version 450
#extension GL_GOOGLE_include_directive : require
// overlay: the artists' view of the tone map, drawn into the bottom-left of the display image.
// x runs over the regular bins (log2 luminance, left to right) for the histogram bars (grey),
// Ward's final ceilings (red), the adapted brightness map (yellow) and the log-average
// exposure marker (green); the S-curve (white) is drawn over x ∈ [0, 1] of its own input.
#include "s_curve.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 0) readonly buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 1) readonly buffer State {
    float exposure;
    uint iterations;
    uint fallback;
    float log2_average;
    float frame_exposure;
    uint valid;
    uint pad_a;
    uint pad_b;
    float data[];
} st;
layout(set = 0, binding = 2, rgba16f) uniform image2D display;

layout(push_constant) uniform Push {
    uvec2 origin;
    uvec2 size;
    uint bins;
    float log2_min;
    float inv_width;
    uint has_counts;
    vec2 points[6];
} pc;

// Whether the value v (in [0, 1] of the panel's height) passes through this pixel row.
bool on_line(float v, float row, float height) {
    return abs(clamp(v, 0.0, 1.0) * height - row) < 1.0;
}

void main() {
    uvec2 q = gl_GlobalInvocationID.xy;
    if (q.x >= pc.size.x || q.y >= pc.size.y) {
        return;
    }
    ivec2 p = ivec2(pc.origin + q);
    float h = float(pc.size.y);
    float row = h - 1.0 - float(q.y); // 0 at the bottom
    float fx = (float(q.x) + 0.5) / float(pc.size.x);
    uint k = 1u + min(uint(fx * float(pc.bins)), pc.bins - 1u);
    vec3 c = imageLoad(display, p).rgb * 0.25;
    if (pc.has_counts != 0u) {
        uint peak = 1u;
        for (uint b = 1u; b <= pc.bins; ++b) {
            peak = max(peak, counts[b]);
        }
        if (row < float(counts[k]) / float(peak) * h) {
            c = vec3(0.55);
        }
        if (st.fallback == 0u && on_line(st.data[pc.bins + k - 1u] / float(peak), row, h)) {
            c = vec3(0.9, 0.15, 0.1);
        }
    }
    if (on_line(st.data[k - 1u], row, h)) {
        c = vec3(0.95, 0.85, 0.1);
    }
    if (on_line(s_curve(pc.points, fx), row, h)) {
        c = vec3(1.0);
    }
    float marker = (st.log2_average - pc.log2_min) * pc.inv_width / float(pc.bins);
    if (abs(marker * float(pc.size.x) - (float(q.x) + 0.5)) < 1.0) {
        c = vec3(0.1, 0.9, 0.2);
    }
    imageStore(display, p, vec4(c, 1.0));
}
