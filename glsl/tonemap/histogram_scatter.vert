#version 450
#extension GL_GOOGLE_include_directive : require
// histogram_scatter, vertex stage: one point per input pixel (the seed's real-time histogram).
// The pixel is read through gl_VertexIndex, binned by log2 luminance, and the bin becomes the
// point's x; the row (gl_VertexIndex % rows) picks one of `rows` sub-histograms, so that no
// R32F counter passes 2^24, where +1 stops being exact.
layout(set = 0, binding = 0) uniform sampler2D hdr;
layout(std430, set = 0, binding = 1) readonly buffer Edges { float edges[]; };
#define HISTOGRAM_EDGE(i) edges[i]
#include "histogram.glsl"

layout(push_constant) uniform Push {
    uint width;
    uint bins;
    uint rows;
    float log2_min;
    float inv_width;
} pc;

void main() {
    uint i = uint(gl_VertexIndex);
    ivec2 p = ivec2(i % pc.width, i / pc.width);
    uint bin = histogram_bin(texelFetch(hdr, p, 0).rgb, pc.bins, pc.log2_min, pc.inv_width);
    uint row = i % pc.rows;
    // Pixel centres: x = bin + 0.5 of bins + 1 columns, y = row + 0.5 of `rows`.
    vec2 ndc = (vec2(float(bin), float(row)) + 0.5) / vec2(float(pc.bins + 1u), float(pc.rows)) * 2.0 - 1.0;
    gl_Position = vec4(ndc, 0.0, 1.0);
    gl_PointSize = 1.0;
}
