// Particle shading (engine::techniques::particles::phase, the f64 twins, has the derivations):
// Henyey–Greenstein phase and its SH ambient, the light's attenuation from the min/max-depth
// target, and the soft-particle fade. All fp32. NaN-free by construction: inputs are sanitised
// with ordered comparisons (false for NaN), never isnan(), which a device that assumes no NaN
// may fold away (reference/techniques.md §C); SPIR-V min/max/clamp are undefined for NaN, so
// they only ever see finite values here.
//
// Conventions (phase.rs):
// * HG: θ is the angle between the light's propagation direction and the direction from the
//   particle toward the viewer, so g > 0 scatters forward (rim light when backlit). pbrt writes
//   +2g·cosθ with the opposite ω_o: mixing the two flips forward and back.
// * SH ambient: c_i is radiance arriving from direction ω; toward_viewer points from the
//   particle to the eye; the in-scattered radiance is Σ g^l c_i Y_i(−toward_viewer).
// * Min/max texel: R = min z, G = min(1 − z), A = accumulated density (cleared R = G = 1, A = 0).
#ifndef PARTICLE_SHADING_GLSL
#define PARTICLE_SHADING_GLSL

#include "sh.glsl"

// The f32 nearest 0.99 (phase::G_MAX).
const float HG_G_MAX = 0.99;
const float HG_INV_4PI = 0.0795774715459476679;
// phase::THICKNESS_EPSILON: one fp16 ulp of depths in [0.5, 1), 2^-11.
const float PARTICLE_THICKNESS_EPSILON = 4.8828125e-4;
// phase::ATTENUATION_FLUSH: the smallest normal fp16, 2^-14.
const float PARTICLE_ATTENUATION_FLUSH = 6.103515625e-5;
const float PARTICLE_FLT_MAX = 3.40282347e38;

// g clamped to ±HG_G_MAX; NaN → 0 (isotropic).
float hg_clamp_g(float g) {
    return (g >= -HG_G_MAX && g <= HG_G_MAX) ? g : (g > 0.0 ? HG_G_MAX : (g < 0.0 ? -HG_G_MAX : 0.0));
}

// cosθ clamped to [−1, 1]; NaN → −1.
float hg_clamp_cos(float c) {
    return c > -1.0 ? min(c, 1.0) : -1.0;
}

// p(cosθ) = (1 − g²)/(4π(1 + g² − 2g·cosθ)^{3/2}) in the stable form: the denominator is
// (1 − |g|)² + 2|g|(1 − sign(g)·cosθ), both terms ≥ 0 (for g < 0 through p_g(c) = p_{−g}(−c)),
// and 1 − g² = (1 − g)(1 + g). Evaluated as (k / d)·inversesqrt(d): d ≥ 1e-4 after the clamp.
float hg_phase(float g, float cos_theta) {
    g = hg_clamp_g(g);
    float c = hg_clamp_cos(cos_theta);
    float a = abs(g);
    float s = g < 0.0 ? -c : c;
    float one_minus = 1.0 - a;
    float d = one_minus * one_minus + (2.0 * a) * (1.0 - s);
    float k = ((1.0 - g) * (1.0 + g)) * HG_INV_4PI;
    return (k / d) * inversesqrt(d);
}

// In-scattered radiance toward the viewer from SH lighting c[0 .. coeffs) (index l(l+1)+m,
// at most 16): Σ g^l c_i Y_i(−toward_viewer), toward_viewer normalised here. A zero or
// non-finite toward_viewer keeps band 0 only (the direction average).
vec3 hg_ambient(float g, vec3 toward_viewer, vec3 c[SH_MAX_COEFFS], int coeffs) {
    g = hg_clamp_g(g);
    int n = clamp(coeffs, 0, SH_MAX_COEFFS);
    float len2 = dot(toward_viewer, toward_viewer);
    bool usable = len2 > 1e-30 && len2 <= PARTICLE_FLT_MAX;
    if (!usable) {
        n = min(n, 1);
    }
    vec3 d = usable ? -toward_viewer * inversesqrt(len2) : vec3(0.0, 0.0, 1.0);
    float y[SH_MAX_COEFFS];
    sh_eval_basis(d, y);
    float g_band[4] = float[4](1.0, g, g * g, g * g * g);
    vec3 sum = vec3(0.0);
    // A fixed trip count with the unused terms weighted 0 (exactly: the terms are finite), so
    // that no loop bound comes from a uniform (lavapipe would re-specialize on it per frame).
    for (int i = 0; i < SH_MAX_COEFFS; ++i) {
        sum += (g_band[sh_band(uint(i))] * y[i]) * c[i] * float(i < n);
    }
    return sum;
}

// exp(−τ): exactly 1 for τ ≤ 0 or NaN (exp(0) need not be exactly 1 on a device), at most 1,
// and 0 below the smallest normal fp16.
float particle_transmittance(float tau) {
    if (!(tau > 0.0)) {
        return 1.0;
    }
    float a = exp(-tau);
    return a >= PARTICLE_ATTENUATION_FLUSH ? min(a, 1.0) : 0.0;
}

// max z − min z clamped ≥ 0 (an empty texel's −1, and NaN, give 0).
float particle_thickness(vec4 min_max) {
    float t = (1.0 - min_max.g) - min_max.r;
    return t > 0.0 ? t : 0.0;
}

// Average density A / thickness, or 0 where the thickness is at most ε or A is not positive.
float particle_density(vec4 min_max) {
    float t = particle_thickness(min_max);
    return (t > PARTICLE_THICKNESS_EPSILON && min_max.a > 0.0) ? min_max.a / t : 0.0;
}

// The light reaching a particle at light depth particle_z inside the volume: it has crossed
// d = clamp(particle_z − min z, 0, thickness) of it, so exp(−d · density). In front of the
// volume 1; behind it receiver_attenuation's value.
float particle_attenuation(vec4 min_max, float particle_z) {
    float d = particle_z - min_max.r;
    d = d > 0.0 ? min(d, particle_thickness(min_max)) : 0.0;
    return particle_transmittance(d * particle_density(min_max));
}

// The light reaching a receiver behind the whole volume: exp(−thickness · density).
float receiver_attenuation(vec4 min_max) {
    return particle_transmittance(particle_thickness(min_max) * particle_density(min_max));
}

// 0 < near ≤ far < ∞.
bool particle_depth_planes_valid(float near_z, float far_z) {
    return near_z > 0.0 && far_z >= near_z && far_z <= PARTICLE_FLT_MAX;
}

// Linear view depth of a standard Vulkan [0, 1] depth: n·f/(f − d(f − n)), evaluated as
// n/((1 − d) + d·(n/f)) (no cancellation near d = 1, no overflow of n·f). d is clamped to
// [0, 1] (NaN → 0); invalid planes give 0.
float linear_depth(float d, float near_z, float far_z) {
    if (!particle_depth_planes_valid(near_z, far_z)) {
        return 0.0;
    }
    float dd = d > 0.0 ? min(d, 1.0) : 0.0;
    return near_z / ((1.0 - dd) + dd * (near_z / far_z));
}

// saturate(scale · (linear scene depth − particle_view_z)). 1 (no fade) where the scene depth
// is ≥ 1 or NaN (sky, far plane: checked before linearising), where scale is ≤ 0, NaN or Inf
// (soft fading off), where the planes are invalid, and where the product is NaN.
float soft_fade(float scene_d, float particle_view_z, float near_z, float far_z, float scale) {
    if (!(scale > 0.0 && scale <= PARTICLE_FLT_MAX) || !(scene_d < 1.0) || !particle_depth_planes_valid(near_z, far_z)) {
        return 1.0;
    }
    float x = scale * (linear_depth(scene_d, near_z, far_z) - particle_view_z);
    return !(x < 1.0) ? 1.0 : (x > 0.0 ? x : 0.0);
}

#endif
