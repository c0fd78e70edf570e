// Colour helpers shared by every pass. Luminance weights and the sRGB curve follow
// conventions.md (Rec. 709 primaries; IEC 61966-2-1 transfer function).
#ifndef WHITEOUT_COLOR_GLSL
#define WHITEOUT_COLOR_GLSL

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

// NaN becomes 0 so that no NaN ever reaches the screen or a capture; ±Inf is left for the
// clamp that follows every use.
vec3 sanitize(vec3 c) {
    return mix(c, vec3(0.0), isnan(c));
}

// The most a pass writes into the float16 scene colour: headroom below fp16's 65504 (values
// ≥ 65520 round to +Inf) for blending and the MSAA resolve. Reference page §C.
#define HDR_MAX 32000.0

// Scene colour as it may be stored: NaN, negative and −Inf become 0, +Inf and huge values
// HDR_MAX. Comparisons, not isnan (which drivers may optimise away), and before any averaging
// (one NaN sample would poison the MSAA box resolve).
float hdr_store(float x) {
    return x > 0.0 ? min(x, HDR_MAX) : 0.0;
}

vec3 hdr_store(vec3 c) {
    return vec3(hdr_store(c.r), hdr_store(c.g), hdr_store(c.b));
}

float srgb_encode(float x) {
    x = clamp(x, 0.0, 1.0);
    return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

vec3 srgb_encode(vec3 c) {
    return vec3(srgb_encode(c.r), srgb_encode(c.g), srgb_encode(c.b));
}

#endif
