#version 450
// One stage (k, j) of a bitonic sorting network over `uvec2(key, value)` entries, DESCENDING by
// key overall (far particles first for back-to-front blending). Each invocation owns one
// compare-exchange pair (i, i + j), so a stage is `pairs` = n / 2 invocations and never races:
// the pairs of a stage are disjoint. The sequence of stages (and the shared-memory variant that
// does the stages with j < 512 in one dispatch) is chosen by engine::techniques::particles::sort.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer Entries { uvec2 entries[]; };

// The one push layout of both bitonic shaders (sort.rs: StagePush).
layout(push_constant) uniform Push {
    uint k;     // size of the bitonic sequences being merged (a power of two)
    uint j;     // distance between the two entries compared (a power of two < k)
    uint k_end; // unused here (bitonic_local.comp)
    uint pairs; // n / 2: invocations beyond it exist only to round up to whole workgroups
} pc;

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= pc.pairs) return;
    // Insert a 0 bit at position log2(j): i has bit j clear, its partner is i | j.
    uint low = t & (pc.j - 1u);
    uint i = ((t - low) << 1u) | low;
    uint p = i | pc.j;
    // The blocks of size k alternate direction; block 0 (and, at k = n, the whole array) is
    // descending, which makes the final merge descending.
    bool descending = (i & pc.k) == 0u;
    uvec2 a = entries[i];
    uvec2 b = entries[p];
    // Strict comparisons: equal keys never move, and the network is data-oblivious, so the
    // result is a pure function of the input (deterministic).
    if (descending ? a.x < b.x : a.x > b.x) {
        entries[i] = b;
        entries[p] = a;
    }
}
