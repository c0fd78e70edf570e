// The per-pixel tone map (engine::techniques::tonemap): Ward's brightness map read from the
// adapted LUT, the artist's S-curve, saturation and vignette. CPU twin: tonemap_pixel_f64.
#ifndef WHITEOUT_TONEMAP_GLSL
#define WHITEOUT_TONEMAP_GLSL
#include "color.glsl"
#include "s_curve.glsl"

#define TONE_CURVE 0u
#define TONE_WARD 1u
#define TONE_WARD_CURVE 2u

// A channel is usable when it is a finite, non-negative number (comparisons, not isnan).
vec3 tone_clean(vec3 c) {
    return vec3(c.r >= 0.0 && c.r < 3.0e38 ? c.r : 0.0, c.g >= 0.0 && c.g < 3.0e38 ? c.g : 0.0, c.b >= 0.0 && c.b < 3.0e38 ? c.b : 0.0);
}

#endif
