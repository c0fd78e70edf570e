#version 450
#extension GL_GOOGLE_include_directive : require
// histogram_compute: the same histogram with shared-memory and R32_UINT atomics, one
// invocation per pixel over a 2D dispatch (an 8K image needs 480 × 270 groups; one dimension
// would pass the 65,535-group limit). The counts buffer is cleared by the pass before.
#define MAX_BINS 2048
layout(local_size_x = 16, local_size_y = 16) in;
layout(set = 0, binding = 0) uniform sampler2D hdr;
layout(std430, set = 0, binding = 1) readonly buffer Edges { float edges[]; };
layout(std430, set = 0, binding = 2) buffer Counts { uint counts[]; };
#define HISTOGRAM_EDGE(i) edges[i]
#include "histogram.glsl"

layout(push_constant) uniform Push {
    uint width;
    uint height;
    uint bins;
    float log2_min;
    float inv_width;
} pc;

shared uint local_counts[MAX_BINS + 1];

void main() {
    uint lane = gl_LocalInvocationIndex;
    for (uint b = lane; b <= pc.bins; b += 256u) {
        local_counts[b] = 0u;
    }
    barrier();
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x < pc.width && p.y < pc.height) {
        uint bin = histogram_bin(texelFetch(hdr, ivec2(p), 0).rgb, pc.bins, pc.log2_min, pc.inv_width);
        atomicAdd(local_counts[bin], 1u);
    }
    barrier();
    for (uint b = lane; b <= pc.bins; b += 256u) {
        uint n = local_counts[b];
        if (n != 0u) {
            atomicAdd(counts[b], n);
        }
    }
}
