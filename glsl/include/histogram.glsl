// The log-luminance bin layout of engine::techniques::tonemap::histogram (conventions.md,
// `whiteout tonemap --json`): bin 0 is underflow (luminance ≤ 2^log2_min, zero, negative,
// NaN or Inf); bin k ≥ 1 covers [edge[k−1], edge[k]); the last bin also takes everything above.
// The edges are f32 values computed on the CPU in f64: GPU log2 is not correctly rounded, so it
// only guesses the bin, and comparisons against the same edges decide it. Both GPU paths
// (scatter and compute) use this function, so they bin identically.
// CPU twin: BinLayout::bin_of_f64.
#ifndef WHITEOUT_HISTOGRAM_GLSL
#define WHITEOUT_HISTOGRAM_GLSL
#include "color.glsl"

// Non-finite or absurd channels, by comparisons (isnan may be optimised away, §C).
bool histogram_bad(vec3 c) {
    return !(abs(c.r) < 3.0e38) || !(abs(c.g) < 3.0e38) || !(abs(c.b) < 3.0e38);
}

// `edges` holds bins + 1 thresholds; `inv_width` is 1 / (log2 width of a bin).
uint histogram_bin(vec3 c, uint bins, float log2_min, float inv_width) {
    float lum = luminance(c);
    if (histogram_bad(c) || !(lum > HISTOGRAM_EDGE(0))) {
        return 0u;
    }
    int k = int(floor((log2(lum) - log2_min) * inv_width)) + 1;
    k = clamp(k, 1, int(bins));
    // log2 may be off by an ulp either way: at most one step each way fixes it; the loops
    // are bounded by the bin count in any case.
    for (int i = 0; i < 4 && k > 1 && lum < HISTOGRAM_EDGE(k - 1); ++i) {
        k -= 1;
    }
    for (int i = 0; i < 4 && k < int(bins) && lum >= HISTOGRAM_EDGE(k); ++i) {
        k += 1;
    }
    return uint(k);
}

#endif
