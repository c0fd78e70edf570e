#version 450
#extension GL_GOOGLE_include_directive : require
// sh_project, level 0: each cube-atlas texel times its solid angle × basis weights (a LUT
// built in f64 on the CPU and rounded once to f32; with ANALYTIC_WEIGHTS a table of solid
// angles only, the basis evaluated here), tree-summed 256 texels per workgroup
// (sh_tree.glsl). The item order inside a group does not change the tree's depth.
#include "sh_tree.glsl"
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform sampler2D atlas;
layout(std430, set = 0, binding = 1) readonly buffer Lut { float lut[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Partials { vec4 partials[]; };

layout(push_constant) uniform Push {
    uint face;   // texels per face edge; the atlas is 6·face × face
    uint coeffs; // order²
} pc;

// Item t's terms for coefficients c0 … c0 + n − 1, into acc[0 … n − 1]. The terms go
// through arrays as they always did, so lavapipe fuses the same multiply-adds and the sums
// stay bit for bit what they were (docs/radeon.md, "Fixes").
#ifdef ANALYTIC_WEIGHTS
#include "cube.glsl"
// `lut` holds the solid angle of each face texel (row-major, face × face, the six faces
// share it); the basis is evaluated here at the texel centre's direction, in f32.
void term(uint t, uint texels, uint width, uint c0, uint n, inout vec3 acc[SH_TREE_BATCH]) {
    uint x = t % width, j = t / width;
    uint face = x / pc.face, i = x % pc.face;
    vec2 uv = vec2(float(2u * i + 1u), float(2u * j + 1u)) / float(pc.face) - 1.0;
    float y[SH_MAX_COEFFS];
    sh_eval_basis(cube_face_direction(face, uv), y);
    float omega = t < texels ? lut[j * pc.face + i] : 0.0;
    vec3 radiance = t < texels ? texelFetch(atlas, ivec2(x, j), 0).rgb : vec3(0.0);
    for (uint k = 0u; k < n; ++k) {
        acc[k] = radiance * (omega * y[c0 + k]);
    }
}
#else
void term(uint t, uint texels, uint width, uint c0, uint n, inout vec3 acc[SH_TREE_BATCH]) {
    vec3 radiance = t < texels ? texelFetch(atlas, ivec2(t % width, t / width), 0).rgb : vec3(0.0);
    for (uint k = 0u; k < n; ++k) {
        acc[k] = radiance * (t < texels ? lut[t * pc.coeffs + c0 + k] : 0.0);
    }
}
#endif

// This invocation's four items, (a + b) + (c + d) per coefficient, into its sh_tree slots.
void items(uint base, uint texels, uint width, uint c0, uint n) {
    uint lid = gl_LocalInvocationID.x;
    vec3 a[SH_TREE_BATCH], b[SH_TREE_BATCH], d[SH_TREE_BATCH];
    term(base, texels, width, c0, n, a);
    term(base + SH_TREE_THREADS, texels, width, c0, n, b);
    for (uint k = 0u; k < n; ++k) a[k] += b[k];
    term(base + 2u * SH_TREE_THREADS, texels, width, c0, n, b);
    term(base + 3u * SH_TREE_THREADS, texels, width, c0, n, d);
    for (uint k = 0u; k < n; ++k) sh_tree[k][lid] = a[k] + (b[k] + d[k]);
}

void main() {
    uint width = 6u * pc.face;
    uint texels = width * pc.face;
    uint lid = gl_LocalInvocationID.x;
    // Items base + lid + {0, 64, 128, 192}: neighbouring invocations read neighbouring texels.
    uint base = gl_WorkGroupID.x * (SH_TREE_THREADS * SH_TREE_ITEMS) + lid;
    for (uint c0 = 0u; c0 < pc.coeffs; c0 += SH_TREE_BATCH) {
        uint n = min(SH_TREE_BATCH, pc.coeffs - c0);
        items(base, texels, width, c0, n);
        sh_tree_sum(n);
        if (lid < n) {
            partials[gl_WorkGroupID.x * pc.coeffs + c0 + lid] = vec4(sh_tree[lid][0], 0.0);
        }
        sh_tree_done();
    }
}
