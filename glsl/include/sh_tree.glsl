// The fp32 pairwise tree of sh_project and sh_reduce: a workgroup of 64 invocations sums 256
// items per coefficient. Each invocation adds its 4 items pairwise, (a + b) + (c + d), then the
// workgroup halves its 64 partial sums six times, all coefficients at once, so a level costs 6
// barriers instead of 8 per coefficient. The whole sum is a balanced tree of depth log2(n):
// error ≈ log2(n)·u instead of the naive sum's n·u (Higham §4.2; techniques.md §C).
#ifndef SH_TREE_GLSL
#define SH_TREE_GLSL
#include "sh.glsl"

#define SH_TREE_THREADS 64u
#define SH_TREE_ITEMS 4u

shared vec3 sh_tree[SH_MAX_COEFFS][SH_TREE_THREADS];

// Sums `v` (this invocation's pairwise sum of its 4 items) over the workgroup; the totals are in
// sh_tree[c][0] afterwards, for c < coeffs.
void sh_tree_reduce(vec3 v[SH_MAX_COEFFS], uint coeffs) {
    uint lid = gl_LocalInvocationID.x;
    for (uint c = 0u; c < coeffs; ++c) {
        sh_tree[c][lid] = v[c];
    }
    barrier();
    for (uint s = SH_TREE_THREADS / 2u; s > 0u; s >>= 1u) {
        if (lid < s) {
            for (uint c = 0u; c < coeffs; ++c) {
                sh_tree[c][lid] += sh_tree[c][lid + s];
            }
        }
        barrier();
    }
}

#endif
