#version 450
#extension GL_GOOGLE_include_directive : require
// tonemap: HDR scene colour → display-linear colour in [0, 1].
//   curve:      y = S(L · 2^exposure)
//   ward:       y = W(L), Ward's adapted brightness map (display luminance / Ld_max)
//   ward+curve: y = S(W(L) · 2^exposure)
// then colour = c · y / L (hue kept), saturation, vignette, clamp to [0, 1].
// W interpolates the LUT linearly between bin centres in log2 L; below the first centre it
// falls linearly to 0 with L. S is evaluated per pixel, or from the LUT baked this frame.
// CPU twin: engine::techniques::tonemap::tonemap_pixel_f64.
#include "tonemap.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D hdr;
layout(std430, set = 0, binding = 1) readonly buffer State {
    float exposure;
    uint iterations;
    uint fallback;
    float log2_average;
    float frame_exposure;
    uint valid;
    uint pad_a;
    uint pad_b;
    float data[];
} st;
layout(std430, set = 0, binding = 2) readonly buffer CurveLut { float curve_lut[]; };
layout(set = 0, binding = 3, rgba16f) uniform writeonly image2D display;

layout(push_constant) uniform Push {
    uint mode;
    uint bins;
    float log2_min;
    float inv_width;
    float exposure_scale;
    uint lut_size;
    float saturation;
    float vignette;
    vec2 points[6];
} pc;

float ward_map(float lum) {
    float u = (log2(lum) - pc.log2_min) * pc.inv_width - 0.5;
    if (!(u > 0.0)) {
        // Below the first bin centre: linear in L towards black.
        float centre = exp2(pc.log2_min + 0.5 / pc.inv_width);
        return st.data[0] * min(lum / centre, 1.0);
    }
    float last = float(pc.bins - 1u);
    if (u >= last) {
        return st.data[pc.bins - 1u];
    }
    uint i = uint(u);
    return mix(st.data[i], st.data[i + 1u], u - float(i));
}

float curve(float x) {
    if (pc.lut_size == 0u) {
        return s_curve(pc.points, x);
    }
    float f = clamp(x, 0.0, 1.0) * float(pc.lut_size - 1u);
    uint i = min(uint(f), pc.lut_size - 2u);
    return mix(curve_lut[i], curve_lut[i + 1u], f - float(i));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(display);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec3 c = tone_clean(texelFetch(hdr, p, 0).rgb);
    float lum = luminance(c);
    vec3 outc = vec3(0.0);
    if (lum > 1.0e-30) {
        float y;
        if (pc.mode == TONE_CURVE) {
            y = curve(lum * pc.exposure_scale);
        } else if (pc.mode == TONE_WARD) {
            y = ward_map(lum);
        } else {
            y = curve(ward_map(lum) * pc.exposure_scale);
        }
        outc = c * (y / lum);
    }
    outc = mix(vec3(luminance(outc)), outc, pc.saturation);
    vec2 d = (vec2(p) + 0.5) / vec2(size) - 0.5;
    outc *= 1.0 - pc.vignette * 2.0 * dot(d, d);
    imageStore(display, p, vec4(clamp(tone_clean(outc), 0.0, 1.0), 1.0));
}
