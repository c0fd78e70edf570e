#version 450
// The bitonic stages with j < 512 in one dispatch: each workgroup loads an aligned block of
// 512 entries into shared memory, runs consecutive stages there (a stage with j ≤ 256 only
// compares entries inside such a block) and writes the block back. Used for the opening stages
// (k = 2 … 512, every j) and for the tail of each larger merge (k, j = 256 … 1). Same
// compare-exchange and direction rule as bitonic.comp, so the result is identical.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer Entries { uvec2 entries[]; };

const uint BLOCK = 512u;
shared uvec2 block[BLOCK];

// The one push layout of both bitonic shaders (sort.rs: StagePush).
layout(push_constant) uniform Push {
    uint k;     // first merge size
    uint j;     // first distance for that k (≤ 256); later k start at k / 2
    uint k_end; // last merge size (inclusive), ≥ k
    uint pairs; // unused here: the array is a whole number of blocks
} pc;

void main() {
    uint t = gl_LocalInvocationID.x;
    uint base = gl_WorkGroupID.x * BLOCK;
    block[t] = entries[base + t];
    block[t + 256u] = entries[base + t + 256u];
    memoryBarrierShared();
    barrier();
    // k and j come from push constants, so every invocation runs the same loop trips and the
    // barriers stay in uniform control flow.
    uint j = pc.j;
    for (uint k = pc.k; k <= pc.k_end; k <<= 1u) {
        for (; j > 0u; j >>= 1u) {
            uint low = t & (j - 1u);
            uint i = ((t - low) << 1u) | low;
            uint p = i | j;
            // The direction depends on the global index: blocks of size k ≥ 512 span
            // workgroups.
            bool descending = ((base + i) & k) == 0u;
            uvec2 a = block[i];
            uvec2 b = block[p];
            if (descending ? a.x < b.x : a.x > b.x) {
                block[i] = b;
                block[p] = a;
            }
            memoryBarrierShared();
            barrier();
        }
        j = k; // the next merge (2k) starts at distance k
    }
    entries[base + t] = block[t];
    entries[base + t + 256u] = block[t + 256u];
}
