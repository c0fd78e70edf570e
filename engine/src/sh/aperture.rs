//! The visibility aperture: a cone recovered from bands 0–1 of visibility-only SH, and the
//! specular occlusion it implies (reference/techniques.md §A "Visibility cone from bands 0–1").
//! The f64 reference; `glsl/include/sh_aperture.glsl` is its fp32 twin (same algorithm, same
//! epsilons), checked by `engine/tests/sh_rotate.rs`.
//!
//! A cap of half-angle α about unit axis a projects (conventions.md: c_i = ∫ V Y_i dω) to
//! v0 = √π(1 − cosα) and band 1 = (√(3π)/2)·sin²α·(−a_y, a_z, −a_x) (DirectXSH's
//! Condon–Shortley signs). So the axis is normalize(−v₃, −v₁, v₂), and
//! |v1|/v0 = (√3/2)(1 + cosα) gives the scale-free cosα = 2|v1|/(√3·v0) − 1.
//!
//! Specular occlusion is the fraction of the specular lobe's cone (half-angle β about the
//! reflection direction) that lies inside the aperture, after Oat & Sander, "Ambient aperture
//! lighting" (I3D 2007). They approximate the cap–cap overlap with a smoothstep; here it is
//! exact. By Gauss–Bonnet, the lens two caps share has area
//!   Ω = 2·(π − ψ − φ_A·cosα − φ_B·cosβ),
//! where, in the spherical triangle (centre A, centre B, a boundary crossing P) with sides
//! α (AP), β (BP) and γ (AB), ψ is the angle at P (the exterior angle of the lens at each
//! corner) and φ_A, φ_B are the angles at A and B (each boundary arc spans 2φ with geodesic
//! curvature cot of its radius). The same result is in Tovchigrechko & Vakser, "How common is
//! the funnel-like energy landscape in protein–protein interactions?", Protein Sci. 10 (2001).
//!
//! The triangle's angles come from the half-angle formulas of spherical trigonometry,
//! tan(ψ/2) = √(sin(s−α)·sin(s−β) / (sin s·sin(s−γ))), s = (α+β+γ)/2, and likewise at A and B.
//! The four sines are built from the sines and cosines of α/2, β/2, γ/2 with angle-sum
//! identities, and those come from the inputs without any inverse cosine:
//! sin(γ/2) = |b − r|/2 and cos(γ/2) = |b + r|/2 for unit b, r, and
//! sin²(α/2) = (1 − cosα)/2. An acos near ±1 would turn one rounding error ε into √ε of angle
//! (3.5e-4 rad in fp32); these forms stay within a few ulp, and the four sines are exactly
//! the quantities whose signs separate the cases (disjoint, nested, partial, covering).
use std::f64::consts::PI;

/// The cone of directions from which a point sees the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibilityCone {
    /// Unit axis (the "bent normal").
    pub bent_normal: [f64; 3],
    /// Cosine of the half-angle α, in [−1, 1]: 1 is an empty aperture, −1 the whole sphere.
    pub cos_alpha: f64,
}

/// Below this v0 the point counts as fully occluded: v0 is the visible solid angle times
/// Y00 = 1/(2√π), so 1e-6 is 3.5e-6 sr (a cap of 0.06°), and v0 is 1e-6 of its hemisphere
/// value √π, where fp32 projection sums (relative error ~1e-7 of the full-sphere 2√π,
/// reference §C) leave the ratio |v1|/v0 without meaning.
pub const MIN_V0: f64 = 1e-6;

/// Band 1 has no usable direction when |v1| ≤ `MIN_V1_FRACTION`·v0: at 1e-6 of v0 it is at the
/// level of fp32 rounding of the projected coefficients, and the aperture it implies is within
/// 1.2e-6 of the whole sphere anyway (cosα = 2|v1|/(√3 v0) − 1).
pub const MIN_V1_FRACTION: f64 = 1e-6;

/// A lobe with 1 − cosβ ≤ `MIN_LOBE` (β < 0.08°) is treated as a ray: specular occlusion is 1
/// when the reflection direction is inside the aperture and 0 outside. An fp32 cosβ that close
/// to 1 carries ≥ 6 % error in 1 − cosβ (half an ulp of 1 is 6e-8), so the lobe's solid angle
/// is not known better than that and the ratio would be noise.
pub const MIN_LOBE: f64 = 1e-6;

/// The aperture of visibility-only SH bands 0–1 `v` (v0, v1,−1, v1,0, v1,1), with `normal`
/// (unit) as the fallback axis:
/// * v0 ≤ `MIN_V0` (or NaN): fully occluded, an empty aperture about the normal (cosα = 1,
///   so specular occlusion is 0 — nothing is visible);
/// * |v1| ≤ `MIN_V1_FRACTION`·v0 (or NaN): visibility with no preferred direction, such as an
///   unoccluded point (v = (2√π, 0, 0, 0)): the whole sphere about the normal (cosα = −1, the
///   formula's limit as |v1|/v0 → 0).
///
/// Apply this to visibility, not cosine-weighted transfer (whose band 1 is biased toward the
/// normal).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)` takes the fallback for NaN too.
pub fn visibility_cone(v: &[f64; 4], normal: [f64; 3]) -> VisibilityCone {
    let v0 = v[0];
    if !(v0 > MIN_V0) {
        return VisibilityCone { bent_normal: normal, cos_alpha: 1.0 };
    }
    // The axis, undoing the Condon–Shortley signs of (−y, z, −x).
    let axis = [-v[3], -v[1], v[2]];
    let len = dot(axis, axis).sqrt();
    if !(len > MIN_V1_FRACTION * v0) {
        return VisibilityCone { bent_normal: normal, cos_alpha: -1.0 };
    }
    let cos_alpha = (2.0 * len / (3f64.sqrt() * v0) - 1.0).clamp(-1.0, 1.0);
    VisibilityCone { bent_normal: axis.map(|x| x / len), cos_alpha }
}

/// sin and cos of half an angle in [0, π] (both ≥ 0): the form the cap–cap formula works in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfAngle {
    pub sin: f64,
    pub cos: f64,
}

impl HalfAngle {
    /// From the angle itself (radians, [0, π]).
    pub fn of_angle(x: f64) -> Self {
        let (sin, cos) = (0.5 * x).sin_cos();
        HalfAngle { sin, cos }
    }

    /// From the angle's cosine: sin²(x/2) = (1 − cos x)/2, cos²(x/2) = (1 + cos x)/2.
    pub fn of_cos(c: f64) -> Self {
        HalfAngle { sin: (0.5 * (1.0 - c)).max(0.0).sqrt(), cos: (0.5 * (1.0 + c)).max(0.0).sqrt() }
    }

    /// Half the angle between unit vectors a and b: |a − b| = 2 sin(γ/2), |a + b| = 2 cos(γ/2).
    pub fn between(a: [f64; 3], b: [f64; 3]) -> Self {
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let s = [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        HalfAngle { sin: 0.5 * dot(d, d).sqrt(), cos: 0.5 * dot(s, s).sqrt() }
    }

    /// The full angle, 2·atan2(sin, cos), in [0, π].
    pub fn angle(self) -> f64 {
        2.0 * atan2_nonneg(self.sin, self.cos)
    }
}

/// atan2 for y, x ≥ 0, with 0 where both are 0 (GLSL leaves atan(0, 0) undefined; the twin
/// does the same here).
fn atan2_nonneg(y: f64, x: f64) -> f64 {
    if x > 0.0 || y > 0.0 {
        y.atan2(x)
    } else {
        0.0
    }
}

/// Solid angle of a cap of half-angle x from sin(x/2): 2π(1 − cos x) = 4π sin²(x/2).
pub fn cap_solid_angle(h: HalfAngle) -> f64 {
    4.0 * PI * h.sin * h.sin
}

/// The solid angle shared by two spherical caps of half-angles α and β whose centres are γ
/// apart (radians, each in [0, π]). Exact; see the module doc.
pub fn cap_intersection_solid_angle(alpha: f64, beta: f64, gamma: f64) -> f64 {
    cap_intersection_half(HalfAngle::of_angle(alpha), HalfAngle::of_angle(beta), HalfAngle::of_angle(gamma))
}

/// `cap_intersection_solid_angle` from the half-angles' sines and cosines.
pub fn cap_intersection_half(a: HalfAngle, b: HalfAngle, g: HalfAngle) -> f64 {
    let (alpha, beta, gamma) = (a.angle(), b.angle(), g.angle());
    let (omega_a, omega_b) = (cap_solid_angle(a), cap_solid_angle(b));
    if gamma >= alpha + beta {
        return 0.0; // disjoint (or touching)
    }
    if gamma <= (alpha - beta).abs() {
        return omega_a.min(omega_b); // the smaller cap lies inside the larger
    }
    if alpha + beta + gamma >= 2.0 * PI {
        // The complements (caps of π − α and π − β about the antipodes) are disjoint, so the
        // caps together cover the sphere: |A ∩ B| = |A| + |B| − 4π.
        return (omega_a + omega_b - 4.0 * PI).max(0.0);
    }
    let f = triangle_sines(a, b, g);
    let psi = 2.0 * atan2_nonneg((f.a * f.b).sqrt(), (f.s * f.g).sqrt());
    let phi_a = 2.0 * atan2_nonneg((f.a * f.g).sqrt(), (f.s * f.b).sqrt());
    let phi_b = 2.0 * atan2_nonneg((f.b * f.g).sqrt(), (f.s * f.a).sqrt());
    let (cos_alpha, cos_beta) = (a.cos * a.cos - a.sin * a.sin, b.cos * b.cos - b.sin * b.sin);
    let omega = 2.0 * (PI - psi - phi_a * cos_alpha - phi_b * cos_beta);
    omega.clamp(0.0, omega_a.min(omega_b))
}

/// sin s, sin(s − α), sin(s − β), sin(s − γ) with s = (α + β + γ)/2, each clamped at 0 (they
/// are all positive exactly when the caps partly overlap).
struct TriangleSines {
    s: f64,
    a: f64,
    b: f64,
    g: f64,
}

fn triangle_sines(a: HalfAngle, b: HalfAngle, g: HalfAngle) -> TriangleSines {
    // With A = α/2, B = β/2, G = γ/2: s = A + B + G, s − γ = A + B − G, s − α = G + (B − A),
    // s − β = G − (B − A).
    let sin_ab = a.sin * b.cos + a.cos * b.sin;
    let cos_ab = a.cos * b.cos - a.sin * b.sin;
    let sin_ba = b.sin * a.cos - b.cos * a.sin;
    let cos_ba = b.cos * a.cos + b.sin * a.sin;
    TriangleSines {
        s: (sin_ab * g.cos + cos_ab * g.sin).max(0.0),
        g: (sin_ab * g.cos - cos_ab * g.sin).max(0.0),
        a: (g.sin * cos_ba + g.cos * sin_ba).max(0.0),
        b: (g.sin * cos_ba - g.cos * sin_ba).max(0.0),
    }
}

/// The fraction of a specular lobe — the cone of cosine `lobe_cos` about `reflection_dir` —
/// that lies inside the visibility cone, in [0, 1]. 1 when the lobe is inside the aperture, 0
/// when they are disjoint. A lobe narrower than `MIN_LOBE` is a ray (1 inside, 0 outside); a
/// zero or NaN reflection direction gives 1 (nothing known to occlude).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)` takes the fallback for NaN too.
pub fn specular_occlusion(cone: &VisibilityCone, reflection_dir: [f64; 3], lobe_cos: f64) -> f64 {
    let len2 = dot(reflection_dir, reflection_dir);
    if !(len2 > 0.0) {
        return 1.0;
    }
    let r = reflection_dir.map(|x| x / len2.sqrt());
    let a = HalfAngle::of_cos(cone.cos_alpha);
    let b = HalfAngle::of_cos(lobe_cos);
    let g = HalfAngle::between(cone.bent_normal, r);
    if !(2.0 * b.sin * b.sin > MIN_LOBE) {
        return if g.angle() <= a.angle() { 1.0 } else { 0.0 };
    }
    (cap_intersection_half(a, b, g) / cap_solid_angle(b)).clamp(0.0, 1.0)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::basis::{eval_basis, gauss_legendre, sphere_quadrature};

    use crate::rng::XorShift64 as Rng;

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    }

    fn normalize(v: [f64; 3]) -> [f64; 3] {
        v.map(|x| x / dot(v, v).sqrt())
    }

    /// Two unit vectors completing `a` to a right-handed frame.
    fn frame(a: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let helper = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let t1 = normalize(cross(helper, a));
        (t1, cross(a, t1))
    }

    /// Bands 0–1 of the indicator of the cap (axis, α), by `sphere_quadrature` mapped onto the
    /// cap: z ∈ [−1, 1] ↦ cosα + (1 − cosα)(z + 1)/2 about the axis (Jacobian (1 − cosα)/2),
    /// φ kept. The integrands are polynomials of degree ≤ 1 in the cap's z and cosφ, sinφ, so
    /// the rule is exact to rounding, with no discontinuity inside the domain.
    fn project_cap(axis: [f64; 3], alpha: f64) -> [f64; 4] {
        let (t1, t2) = frame(axis);
        let ca = alpha.cos();
        let mut v = [0.0; 4];
        for (d, w) in sphere_quadrature(16, 32) {
            let z = ca + (1.0 - ca) * (d[2] + 1.0) / 2.0;
            let rho = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let (cphi, sphi) = (d[0] / rho, d[1] / rho);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let dir: [f64; 3] = std::array::from_fn(|k| z * axis[k] + r * (cphi * t1[k] + sphi * t2[k]));
            let y = eval_basis(2, dir);
            for k in 0..4 {
                v[k] += w * (1.0 - ca) / 2.0 * y[k];
            }
        }
        v
    }

    /// Cap–cap overlap by direct integration over cap B in polar coordinates about B's centre:
    /// the ring at angle θ lies inside cap A over the arc cosφ ≥ (cosα − cosθ cosγ)/(sinθ sinγ),
    /// of length 2·acos(clamped), integrated against sinθ dθ by Gauss–Legendre on the pieces
    /// between the θ at which the ring touches A's boundary (|γ − α|, γ + α, 2π − γ − α), where
    /// the integrand has square-root kinks. Independent of the Gauss–Bonnet formula.
    fn overlap_by_integration(alpha: f64, beta: f64, gamma: f64) -> f64 {
        let mut cuts = vec![0.0, beta];
        for t in [(gamma - alpha).abs(), gamma + alpha, 2.0 * PI - gamma - alpha] {
            if t > 0.0 && t < beta {
                cuts.push(t);
            }
        }
        cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let nodes = gauss_legendre(400);
        let arc = |theta: f64| {
            let den = theta.sin() * gamma.sin();
            if den.abs() < 1e-300 {
                return if theta.cos() * gamma.cos() >= alpha.cos() { 2.0 * PI } else { 0.0 };
            }
            2.0 * ((alpha.cos() - theta.cos() * gamma.cos()) / den).clamp(-1.0, 1.0).acos()
        };
        let mut total = 0.0;
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            for &(x, wt) in &nodes {
                let theta = 0.5 * (lo + hi) + 0.5 * (hi - lo) * x;
                total += 0.5 * (hi - lo) * wt * theta.sin() * arc(theta);
            }
        }
        total
    }

    #[test]
    fn visibility_cone_matches_closed_form_cap_integrals() {
        let mut rng = Rng(0xa9e7);
        for alpha in [0.05, 0.3, 0.8, 1.2, std::f64::consts::FRAC_PI_2, 2.0, 2.6, 3.0] {
            let axis = rng.unit();
            let v = project_cap(axis, alpha);
            let v1 = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
            let want_v0 = PI.sqrt() * (1.0 - alpha.cos());
            let want_v1 = (3.0 * PI).sqrt() / 2.0 * alpha.sin().powi(2);
            assert!((v[0] - want_v0).abs() < 1e-13, "α={alpha}: v0 {} vs {want_v0}", v[0]);
            assert!((v1 - want_v1).abs() < 1e-13, "α={alpha}: |v1| {v1} vs {want_v1}");
            let cone = visibility_cone(&v, [0.0, 0.0, 1.0]);
            let axis_error = (0..3).map(|k| (cone.bent_normal[k] - axis[k]).abs()).fold(0.0, f64::max);
            // The axis is v1's direction: its error is rounding over |v1| (≥ 0.0075 here).
            assert!(axis_error < 1e-12, "α={alpha}: bent normal {:?} vs axis {axis:?}", cone.bent_normal);
            assert!((cone.cos_alpha - alpha.cos()).abs() < 1e-12, "α={alpha}: cosα {} vs {}", cone.cos_alpha, alpha.cos());
        }
        // A hemisphere about the normal, the usual unoccluded surface point: cosα = 0.
        let n = normalize([0.2, -0.5, 0.8]);
        let cone = visibility_cone(&project_cap(n, std::f64::consts::FRAC_PI_2), [0.0, 1.0, 0.0]);
        assert!(cone.cos_alpha.abs() < 1e-13 && (dot(cone.bent_normal, n) - 1.0).abs() < 1e-13);
    }

    #[test]
    fn degenerate_visibility_falls_back_to_the_normal() {
        let n = normalize([0.3, 0.9, -0.1]);
        let full_sphere = [2.0 * PI.sqrt(), 0.0, 0.0, 0.0];
        let cases: [(&str, [f64; 4], f64); 8] = [
            ("exact zero", [0.0; 4], 1.0),
            ("v0 → 0", [1e-9, 1e-10, -1e-10, 1e-10], 1.0),
            ("negative v0 (ringing)", [-0.1, 0.05, 0.0, 0.0], 1.0),
            ("NaN v0", [f64::NAN, 0.1, 0.1, 0.1], 1.0),
            ("unoccluded sphere, |v1| = 0", full_sphere, -1.0),
            ("|v1| → 0", [1.0, 1e-9, 0.0, -1e-9], -1.0),
            ("NaN band 1", [1.0, f64::NAN, 0.0, 0.0], -1.0),
            ("band 1 exactly 0 at small v0", [2e-6, 0.0, 0.0, 0.0], -1.0),
        ];
        for (name, v, cos_alpha) in cases {
            let cone = visibility_cone(&v, n);
            assert_eq!(cone.bent_normal, n, "{name}");
            assert_eq!(cone.cos_alpha, cos_alpha, "{name}");
            for lobe_cos in [1.0, 0.99, 0.5, -1.0] {
                let so = specular_occlusion(&cone, [0.0, 1.0, 0.0], lobe_cos);
                assert!((0.0..=1.0).contains(&so), "{name}: specular occlusion {so}");
            }
        }
        // Just above both thresholds the formula takes over, continuously: band 1 at 2e-6 of
        // v0 along +z gives that axis and an aperture within 1.2e-6·(1 + …) of the whole sphere.
        let cone = visibility_cone(&[1.0, 0.0, 2e-6, 0.0], n);
        assert_eq!(cone.bent_normal, [0.0, 0.0, 1.0]);
        assert!((cone.cos_alpha + 1.0).abs() < 3e-6);
    }

    #[test]
    fn cap_intersection_matches_direct_integration() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        // (α, β, γ): partial overlaps, nested both ways, disjoint, touching, hemispheres, and
        // large caps that together cover the sphere.
        let cases = [
            (0.5, 0.3, 0.6),
            (1.0, 1.0, 1.2),
            (half_pi, half_pi, half_pi),
            (0.2, 1.5, 1.4),
            (1.2, 0.3, 1.45),
            (2.5, 0.4, 2.6),
            (2.8, 2.6, 0.5),
            (2.0, 2.0, 2.5),
            (3.0, 1.0, 2.9),
            (1.0, 0.2, 0.5),
            (0.2, 1.0, 0.5),
            (1.0, 1.0, 0.0),
            (0.3, 0.4, 0.8),
            (0.3, 0.4, PI),
            (0.3, 0.4, 0.7),
            (0.5, 0.2, 0.3),
        ];
        for (alpha, beta, gamma) in cases {
            let got = cap_intersection_solid_angle(alpha, beta, gamma);
            let want = overlap_by_integration(alpha, beta, gamma);
            // The reference's error: 400-node Gauss–Legendre on pieces with square-root
            // endpoint behaviour converges as n^−3, 400^−3 ≈ 1.6e-8 times the integrand's
            // scale 2π: 1e-7 (observed ≤ 2.4e-9).
            assert!((got - want).abs() < 1e-7, "({alpha}, {beta}, {gamma}): formula {got}, integration {want}");
        }
        // Two hemispheres γ apart share a lune of angle π − γ: area 2(π − γ).
        for gamma in [0.1, 1.0, 2.0, 3.0] {
            let got = cap_intersection_solid_angle(half_pi, half_pi, gamma);
            assert!((got - 2.0 * (PI - gamma)).abs() < 1e-12, "hemispheres at {gamma}: {got}");
        }
        // Symmetric in the two caps.
        let mut rng = Rng(3);
        for _ in 0..200 {
            let (a, b, g) = (PI * rng.next_f64(), PI * rng.next_f64(), PI * rng.next_f64());
            let (ab, ba) = (cap_intersection_solid_angle(a, b, g), cap_intersection_solid_angle(b, a, g));
            assert!((ab - ba).abs() < 1e-12 && ab >= 0.0, "({a}, {b}, {g}): {ab} vs {ba}");
        }
    }

    #[test]
    fn specular_occlusion_is_a_fraction_and_is_one_inside_the_aperture() {
        let mut rng = Rng(0x5bec);
        for _ in 0..2000 {
            let cone = VisibilityCone { bent_normal: rng.unit(), cos_alpha: 2.0 * rng.next_f64() - 1.0 };
            let r = rng.unit();
            let lobe_cos = 2.0 * rng.next_f64() - 1.0;
            let so = specular_occlusion(&cone, r, lobe_cos);
            assert!((0.0..=1.0).contains(&so), "{so}");
            // It is the cap overlap over the lobe's solid angle. This reference goes through
            // acos, whose f64 error near ±1 is √ε ≈ 1.5e-8 rad: 1e-7 (observed ≤ 5e-15).
            let gamma = dot(cone.bent_normal, r).clamp(-1.0, 1.0).acos();
            let want = cap_intersection_solid_angle(cone.cos_alpha.acos(), lobe_cos.acos(), gamma) / (2.0 * PI * (1.0 - lobe_cos));
            assert!((so - want.clamp(0.0, 1.0)).abs() < 1e-7, "{so} vs {want}");
        }
        // A lobe well inside the aperture: exactly 1. Outside, disjoint: 0.
        let axis = normalize([0.1, 0.2, 0.9]);
        let (t1, _) = frame(axis);
        let aperture = VisibilityCone { bent_normal: axis, cos_alpha: 0.8f64.cos() };
        let tilt = |angle: f64| std::array::from_fn(|k| angle.cos() * axis[k] + angle.sin() * t1[k]);
        assert_eq!(specular_occlusion(&aperture, tilt(0.3), 0.4f64.cos()), 1.0);
        assert_eq!(specular_occlusion(&aperture, axis, 0.8f64.cos()), 1.0);
        assert_eq!(specular_occlusion(&aperture, tilt(1.5), 0.3f64.cos()), 0.0);
        // Half in, half out: a lobe centred on the aperture's edge, both hemispheres → ½.
        let hemi = VisibilityCone { bent_normal: axis, cos_alpha: 0.0 };
        let so = specular_occlusion(&hemi, tilt(std::f64::consts::FRAC_PI_2), 0.0);
        assert!((so - 0.5).abs() < 1e-12, "{so}");
        // A ray-like lobe: inside or outside, no NaN from 0/0.
        assert_eq!(specular_occlusion(&aperture, tilt(0.7), 1.0), 1.0);
        assert_eq!(specular_occlusion(&aperture, tilt(0.9), 1.0), 0.0);
        assert_eq!(specular_occlusion(&aperture, [0.0; 3], 0.5), 1.0);
    }
}
