// Exponential height fog with sun in-scattering (engine::techniques::height_fog): the optical
// depth of σ(y) = a·exp(−b·(y − h0)) along a ray (closed form and midpoint march), the
// Henyey–Greenstein phase (1941), and one pixel's (L_in, T). The only copy of this math on the
// GPU: height_fog/height_fog.frag and debug/height_fog_probe.comp include it.
// f64 twin: height_fog::twin (optical_depth, optical_depth_march, hg_phase, fog_pixel). Its
// f32_bound follows these functions operation by operation and restates the constants below:
// change one side and the other together.
#ifndef WHITEOUT_HEIGHT_FOG_GLSL
#define WHITEOUT_HEIGHT_FOG_GLSL

// The HeightFog block's medium and lighting. medium: (a, b, h0, s0); albedo.w: g; sun_dir.w: 1
// with a sun; sun_irradiance.w: march steps N (0: closed form).
struct HeightFogParams {
    vec4 medium;
    vec4 albedo;
    vec4 sun_dir;
    vec4 sun_irradiance;
    vec4 ambient;
};

// Below this φ(x) = (1 − e^(−x))/x comes from its series: 1 − e^(−x) would cancel (an exp
// within (3 + 2x) ULP of a value near 1 leaves ~3u/x relative). At 0.25 the direct form loses
// at most ~25u and the series' first omitted term, x⁷/8!, is 1.5·10⁻⁹.
const float HEIGHT_FOG_SERIES = 0.25;
// τ = m·e^e is formed directly while e ≤ 64 and m ≤ 2³² (so it stays below 2.7·10³⁷), else as
// exp(min(log m + e, 8)). That clamp changes τ only where τ > e⁸ ≈ 2981, and there T = e^(−τ)
// is 0 in f32 and f64 alike (below 10⁻¹²⁹⁴): T and L_in are unchanged. Everything stays finite
// for finite inputs with a·L and b·|y − h0| finite.
const float HEIGHT_FOG_E_SPLIT = 64.0;
const float HEIGHT_FOG_M_SPLIT = 4294967296.0;
const float HEIGHT_FOG_LN_TAU_MAX = 8.0;
// e^(−τ) < 2⁻¹⁵⁰ from τ = 150·ln 2 ≈ 103.97: it rounds to 0 anyway, so return 0 exactly.
const float HEIGHT_FOG_TAU_ZERO = 104.0;
// The f32 next to ±1 (1 − 2⁻²⁴): every f32 g in (−1, 1) is within it, so the clamp only catches
// g = ±1 (0/0 otherwise). There the HG peak, (1 + |g|)/(4π(1 − |g|)²) = 4.4·10¹³, is finite.
const float HEIGHT_FOG_G_LIMIT = 0.99999994;
const float HEIGHT_FOG_FOUR_PI = 12.566370614359172;

// φ(x) for 0 ≤ x < HEIGHT_FOG_SERIES: Σ (−x)ⁿ/(n + 1)! to x⁶, by Horner.
float height_fog_phi_series(float x) {
    float p = 1.0 / 5040.0;
    p = -1.0 / 720.0 + x * p;
    p = 1.0 / 120.0 + x * p;
    p = -1.0 / 24.0 + x * p;
    p = 1.0 / 6.0 + x * p;
    p = -1.0 / 2.0 + x * p;
    return 1.0 + x * p;
}

// φ(x) = (1 − e^(−x))/x = −expm1(−x)/x for x ≥ 0 (φ(0) = 1); in (0, 1].
float height_fog_phi(float x) {
    return x < HEIGHT_FOG_SERIES ? height_fog_phi_series(x) : (1.0 - exp(-x)) / x;
}

// 1 − e^(−x) for x ≥ 0 without cancellation at small x (GLSL has no expm1).
float height_fog_one_minus_exp(float x) {
    return x < HEIGHT_FOG_SERIES ? x * height_fog_phi_series(x) : 1.0 - exp(-x);
}

// m·e^e, saturating (see HEIGHT_FOG_E_SPLIT); m > 0.
float height_fog_scale(float m, float e) {
    if (e <= HEIGHT_FOG_E_SPLIT && m <= HEIGHT_FOG_M_SPLIT) {
        return m * exp(e);
    }
    return exp(min(log(m) + e, HEIGHT_FOG_LN_TAU_MAX));
}

// The fogged part of the ray eye + t·dir, t from s0 = max(start, 0) to dist: false when empty.
// len = dist − s0; ax = |x| with x = b·d_y·len, the drop of the exponent along it; e = the
// exponent −b·(y − h0) at its denser end, max(e0, e0 − x). Factoring the denser end out keeps
// every other factor in (0, 1]: e0 + log φ(x) would overflow looking down (φ(x) ~ e^(−x)/|x|).
bool height_fog_segment(vec4 medium, vec3 eye, vec3 dir, float dist, out float len, out float ax, out float e) {
    float b = medium.y;
    float s0 = max(medium.w, 0.0);
    len = 0.0;
    ax = 0.0;
    e = 0.0;
    if (!(dist > s0) || !(medium.x > 0.0)) {
        return false;
    }
    len = dist - s0;
    float y0 = eye.y + s0 * dir.y;
    float x = b * dir.y * len;
    float e0 = b * (medium.z - y0);
    e = x < 0.0 ? e0 - x : e0;
    ax = abs(x);
    return true;
}

// τ = ∫ σ dt over the segment in closed form: a·L·e^(e0)·φ(x) = a·L·e^e·φ(|x|) (Wenzel 2006;
// Quilez, "better fog"). A grazing or level ray (d_y → 0, also exactly 0) takes φ's series.
float height_fog_optical_depth(vec4 medium, vec3 eye, vec3 dir, float dist) {
    float len, ax, e;
    if (!height_fog_segment(medium, eye, dir, dist, len, ax, e)) {
        return 0.0;
    }
    float m = medium.x * len * height_fog_phi(ax);
    return m > 0.0 ? height_fog_scale(m, e) : 0.0;
}

// τ by the midpoint rule with n > 0 equal steps (the accuracy knob). σ at the step centres,
// relative to the densest of them (half a step in from the denser end), is e^(−|x|·j/n), the
// same sum in the opposite order when the ray descends. Its first term is 1, so the sum cannot
// underflow however steep and coarse the march (relative to the end, one step of a steep ray
// would be e^(−|x|/2) alone: 0 in f32 beyond |x| ≈ 208, and τ = 0 under dense fog).
float height_fog_march(vec4 medium, vec3 eye, vec3 dir, float dist, uint n) {
    float len, ax, e;
    if (!height_fog_segment(medium, eye, dir, dist, len, ax, e)) {
        return 0.0;
    }
    float inv_n = 1.0 / float(n);
    float step = ax * inv_n;
    float s = 0.0;
    for (uint j = 0u; j < n; ++j) {
        s += exp(-step * float(j));
    }
    float m = medium.x * (len * inv_n) * s;
    return m > 0.0 ? height_fog_scale(m, e - 0.5 * step) : 0.0;
}

// HG from eta = 1 − sgn(g)·cosθ ∈ [0, 2]: the denominator 1 + g² − 2g·cosθ as
// (1 − |g|)² + 2|g|·eta, two non-negative terms, so it neither cancels nor goes negative as
// g → ±1 on either side (1 + g² − 2g cancels to 0 at g = 0.99 in fp16; reference page §C).
float height_fog_phase_eta(float g, float eta) {
    float ag = min(abs(g), HEIGHT_FOG_G_LIMIT);
    float w = 1.0 - ag;
    float d = w * w + 2.0 * ag * eta;
    return w * (1.0 + ag) / (HEIGHT_FOG_FOUR_PI * d) * inversesqrt(d);
}

// p(cosθ) per steradian; cosθ between the view ray and the direction towards the sun.
float height_fog_phase(float g, float cos_theta) {
    float sg = g < 0.0 ? -1.0 : 1.0;
    return height_fog_phase_eta(g, 1.0 - sg * clamp(cos_theta, -1.0, 1.0));
}

// τ of the pixel's ray: the closed form, or the march with sun_irradiance.w steps.
float height_fog_depth(HeightFogParams f, vec3 eye, vec3 dir, float dist) {
    uint n = uint(max(f.sun_irradiance.w, 0.0));
    return n == 0u ? height_fog_optical_depth(f.medium, eye, dir, dist) : height_fog_march(f.medium, eye, dir, dist, n);
}

// One ray (dir unit, dist from the eye): rgb = L_in = albedo ⊙ (E_sun·p + L_amb)·(1 − T),
// a = T = e^(−τ). Single scattering; the fog's shadowing towards the sun is ignored.
vec4 height_fog_pixel(HeightFogParams f, vec3 eye, vec3 dir, float dist) {
    float tau = height_fog_depth(f, eye, dir, dist);
    float t = tau < HEIGHT_FOG_TAU_ZERO ? exp(-tau) : 0.0;
    vec3 radiance = f.ambient.rgb;
    if (f.sun_dir.w > 0.0) {
        // 1 − sgn(g)·cosθ as |d − sgn(g)·s|²/2 (unit vectors): the HG peak at g → 1 is narrower
        // than the f32 spacing of cosθ near 1, which 1 − dot(d, s) would quantise.
        float g = f.albedo.w;
        vec3 v = dir - (g < 0.0 ? -1.0 : 1.0) * f.sun_dir.xyz;
        radiance += f.sun_irradiance.rgb * height_fog_phase_eta(g, 0.5 * dot(v, v));
    }
    return vec4(f.albedo.rgb * radiance * height_fog_one_minus_exp(tau), t);
}

#endif
