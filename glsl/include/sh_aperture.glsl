// The visibility aperture from SH bands 0–1 and the specular occlusion it implies, in fp32:
// the twin of engine/src/sh/aperture.rs (same algorithm and epsilons; the derivation, the
// Gauss–Bonnet cap–cap formula and the reasons for each epsilon are documented there),
// checked by engine/tests/sh_rotate.rs. NaN-free for every input the Rust tests call
// degenerate (zero or negative v0, zero band 1, a ray-thin lobe, a zero reflection vector).
#ifndef SH_APERTURE_GLSL
#define SH_APERTURE_GLSL

#define SH_APERTURE_PI 3.14159265358979
// aperture.rs: MIN_V0, MIN_V1_FRACTION, MIN_LOBE.
#define SH_APERTURE_MIN_V0 1e-6
#define SH_APERTURE_MIN_V1_FRACTION 1e-6
#define SH_APERTURE_MIN_LOBE 1e-6

// Unit axis and cosine of the half-angle: 1 is an empty aperture, −1 the whole sphere.
struct VisibilityCone {
    vec3 bent_normal;
    float cos_alpha;
};

// The cone of visibility-only SH bands 0–1 v = (v0, v1,−1, v1,0, v1,1): axis
// normalize(−v1,1, −v1,−1, v1,0) (Condon–Shortley signs), cosα = 2|v1|/(√3·v0) − 1.
// v0 ≤ MIN_V0 (fully occluded): the normal with cosα = 1. |v1| ≤ MIN_V1_FRACTION·v0 (no
// direction): the normal with cosα = −1.
VisibilityCone visibility_cone(vec4 v, vec3 normal) {
    float v0 = v.x;
    if (!(v0 > SH_APERTURE_MIN_V0)) {
        return VisibilityCone(normal, 1.0);
    }
    vec3 axis = vec3(-v.w, -v.y, v.z);
    float len = sqrt(dot(axis, axis));
    if (!(len > SH_APERTURE_MIN_V1_FRACTION * v0)) {
        return VisibilityCone(normal, -1.0);
    }
    float cos_alpha = clamp(2.0 * len / (sqrt(3.0) * v0) - 1.0, -1.0, 1.0);
    return VisibilityCone(axis / len, cos_alpha);
}

// Half-angles are vec2(sin(x/2), cos(x/2)), x in [0, π].
vec2 sh_half_of_cos(float c) {
    return vec2(sqrt(max(0.5 * (1.0 - c), 0.0)), sqrt(max(0.5 * (1.0 + c), 0.0)));
}

// Half the angle between unit vectors: |a − b| = 2 sin(γ/2), |a + b| = 2 cos(γ/2).
vec2 sh_half_between(vec3 a, vec3 b) {
    vec3 d = a - b;
    vec3 s = a + b;
    return vec2(0.5 * sqrt(dot(d, d)), 0.5 * sqrt(dot(s, s)));
}

// atan(y, x) for y, x ≥ 0, 0 where both are 0 (GLSL leaves atan(0, 0) undefined).
float sh_atan2_nonneg(float y, float x) {
    return (x > 0.0 || y > 0.0) ? atan(y, x) : 0.0;
}

float sh_half_to_angle(vec2 h) {
    return 2.0 * sh_atan2_nonneg(h.x, h.y);
}

// 2π(1 − cos x) = 4π sin²(x/2).
float sh_cap_solid_angle(vec2 h) {
    return 4.0 * SH_APERTURE_PI * h.x * h.x;
}

// The solid angle shared by two caps of half-angles α, β whose centres are γ apart, from the
// half-angles' (sin, cos). Exact (Gauss–Bonnet on the lens; aperture.rs).
float sh_cap_intersection(vec2 a, vec2 b, vec2 g) {
    float alpha = sh_half_to_angle(a);
    float beta = sh_half_to_angle(b);
    float gamma = sh_half_to_angle(g);
    float omega_a = sh_cap_solid_angle(a);
    float omega_b = sh_cap_solid_angle(b);
    if (gamma >= alpha + beta) {
        return 0.0;
    }
    if (gamma <= abs(alpha - beta)) {
        return min(omega_a, omega_b);
    }
    if (alpha + beta + gamma >= 2.0 * SH_APERTURE_PI) {
        return max(omega_a + omega_b - 4.0 * SH_APERTURE_PI, 0.0);
    }
    // sin s, sin(s − α), sin(s − β), sin(s − γ), s = (α+β+γ)/2, by angle sums of the halves.
    float sin_ab = a.x * b.y + a.y * b.x;
    float cos_ab = a.y * b.y - a.x * b.x;
    float sin_ba = b.x * a.y - b.y * a.x;
    float cos_ba = b.y * a.y + b.x * a.x;
    float fs = max(sin_ab * g.y + cos_ab * g.x, 0.0);
    float fg = max(sin_ab * g.y - cos_ab * g.x, 0.0);
    float fa = max(g.x * cos_ba + g.y * sin_ba, 0.0);
    float fb = max(g.x * cos_ba - g.y * sin_ba, 0.0);
    float psi = 2.0 * sh_atan2_nonneg(sqrt(fa * fb), sqrt(fs * fg));
    float phi_a = 2.0 * sh_atan2_nonneg(sqrt(fa * fg), sqrt(fs * fb));
    float phi_b = 2.0 * sh_atan2_nonneg(sqrt(fb * fg), sqrt(fs * fa));
    float cos_alpha = a.y * a.y - a.x * a.x;
    float cos_beta = b.y * b.y - b.x * b.x;
    float omega = 2.0 * (SH_APERTURE_PI - psi - phi_a * cos_alpha - phi_b * cos_beta);
    return clamp(omega, 0.0, min(omega_a, omega_b));
}

// The fraction of the specular lobe (cone of cosine lobe_cos about reflection_dir) inside the
// aperture, in [0, 1]. A lobe with 1 − cosβ ≤ MIN_LOBE is a ray (1 inside, 0 outside); a
// zero reflection vector gives 1.
float specular_occlusion(VisibilityCone cone, vec3 reflection_dir, float lobe_cos) {
    float len2 = dot(reflection_dir, reflection_dir);
    if (!(len2 > 0.0)) {
        return 1.0;
    }
    vec3 r = reflection_dir / sqrt(len2);
    vec2 a = sh_half_of_cos(cone.cos_alpha);
    vec2 b = sh_half_of_cos(lobe_cos);
    vec2 g = sh_half_between(cone.bent_normal, r);
    if (!(2.0 * b.x * b.x > SH_APERTURE_MIN_LOBE)) {
        return sh_half_to_angle(g) <= sh_half_to_angle(a) ? 1.0 : 0.0;
    }
    return clamp(sh_cap_intersection(a, b, g) / sh_cap_solid_angle(b), 0.0, 1.0);
}

#endif
