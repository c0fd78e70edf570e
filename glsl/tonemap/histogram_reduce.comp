#version 450
// histogram_reduce: sums the scatter pass's sub-histogram rows into exact u32 counts. Each
// R32F counter holds an integer ≤ 2^24, so the conversion is exact, and the u32 sum of an
// image up to 2^32 − 1 pixels is too. The rows are read by texelFetch (a sampled image, not
// a storage one: the scatter pass renders into them).
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform sampler2D rows_image;
layout(std430, set = 0, binding = 1) writeonly buffer Counts { uint counts[]; };

layout(push_constant) uniform Push {
    uint bins;
    uint rows;
} pc;

void main() {
    uint bin = gl_GlobalInvocationID.x;
    if (bin > pc.bins) {
        return;
    }
    uint sum = 0u;
    for (uint r = 0u; r < pc.rows; ++r) {
        sum += uint(texelFetch(rows_image, ivec2(bin, r), 0).r);
    }
    counts[bin] = sum;
}
