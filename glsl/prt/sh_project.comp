#version 450
// sh_project, level 0: each invocation multiplies one cube-atlas texel by its solid angle ×
// basis weights (a LUT built in f64 on the CPU and rounded once to f32) and each workgroup
// tree-sums its 256 products in fp32, one coefficient at a time. Pairwise summation keeps the
// error near log2(n)·u instead of the naive sum's n·u (reference/techniques.md §C).
layout(local_size_x = 256) in;
layout(set = 0, binding = 0) uniform sampler2D atlas;
layout(std430, set = 0, binding = 1) readonly buffer Lut { float lut[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Partials { vec4 partials[]; };

layout(push_constant) uniform Push {
    uint face;   // texels per face edge; the atlas is 6·face × face
    uint coeffs; // order²
} pc;

shared vec3 sums[256];

void main() {
    uint t = gl_GlobalInvocationID.x;
    uint width = 6u * pc.face;
    uint texels = width * pc.face;
    vec3 radiance = t < texels ? texelFetch(atlas, ivec2(t % width, t / width), 0).rgb : vec3(0.0);
    uint lid = gl_LocalInvocationID.x;
    for (uint c = 0u; c < pc.coeffs; ++c) {
        float w = t < texels ? lut[t * pc.coeffs + c] : 0.0;
        sums[lid] = radiance * w;
        barrier();
        for (uint s = 128u; s > 0u; s >>= 1u) {
            if (lid < s) {
                sums[lid] += sums[lid + s];
            }
            barrier();
        }
        if (lid == 0u) {
            partials[gl_WorkGroupID.x * pc.coeffs + c] = vec4(sums[0], 0.0);
        }
        barrier();
    }
}
