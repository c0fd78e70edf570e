// The fp32 pairwise tree of sh_project and sh_reduce: a workgroup of 64 invocations sums 256
// items per coefficient. Each invocation adds its 4 items pairwise, (a + b) + (c + d), then the
// workgroup halves its 64 partial sums six times. The whole sum is a balanced tree of depth
// log2(n): error ≈ log2(n)·u instead of the naive sum's n·u (Higham §4.2; techniques.md §C).
//
// Coefficients go through the tree SH_TREE_BATCH at a time (6 barriers a batch). Holding all
// 16 at once cost 16 vec3 arrays in registers (152 VGPRs, and spills on RDNA3) and 12 KiB of
// LDS a workgroup, which left 3 waves per SIMD on RDNA2 and RDNA3; a batch of 4 needs 3 KiB
// (docs/radeon.md, "Fixes"). Each coefficient's tree is the same, so the sums are bit for bit
// those of one batch.
#ifndef SH_TREE_GLSL
#define SH_TREE_GLSL
#include "sh.glsl"

#define SH_TREE_THREADS 64u
#define SH_TREE_ITEMS 4u
#define SH_TREE_BATCH 4u

shared vec3 sh_tree[SH_TREE_BATCH][SH_TREE_THREADS];

// Sums the workgroup's 64 slots sh_tree[k][lid], k < n ≤ SH_TREE_BATCH (each invocation's
// pairwise sum of its 4 items, written there by the caller); the totals are in sh_tree[k][0]
// afterwards. The caller reads them, then calls sh_tree_done before writing the next batch.
void sh_tree_sum(uint n) {
    uint lid = gl_LocalInvocationID.x;
    barrier();
    for (uint s = SH_TREE_THREADS / 2u; s > 0u; s >>= 1u) {
        if (lid < s) {
            for (uint k = 0u; k < n; ++k) {
                sh_tree[k][lid] += sh_tree[k][lid + s];
            }
        }
        barrier();
    }
}

// Every invocation has read this batch's totals: the slots may be written again.
void sh_tree_done() {
    barrier();
}

#endif
