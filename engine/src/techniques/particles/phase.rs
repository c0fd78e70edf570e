//! Particle shading math, the f64 twins of `glsl/include/particle_shading.glsl`: the
//! Henyey–Greenstein phase function and its SH (zonal) ambient, the light's attenuation read
//! from the min/max-depth target, and the soft-particle fade.
//!
//! # Conventions
//!
//! * **Phase angle.** θ is the angle between the light's *propagation* direction (from the
//!   light toward the particle) and the direction *toward the viewer* (from the particle to the
//!   eye): cosθ = dot(ω_light_travel, ω_to_viewer). So g > 0 scatters forward and a backlit
//!   particle, seen looking into the light, gets the rim light. pbrt-v4 writes +2g·cosθ because
//!   its ω_o points the other way; mixing the two flips forward and back scattering
//!   (reference/techniques.md §A).
//! * **Ambient.** SH lighting c_i holds the radiance *arriving from* direction ω (ω points from
//!   the particle toward where the light comes from, as every SH light in `engine::sh`). Light
//!   from ω travels along −ω, so its phase angle toward the viewer has cosθ = −ω·ω_o, with ω_o
//!   the unit direction from the particle toward the viewer. Funk–Hecke with HG's Legendre
//!   coefficients g^l, p(t) = Σ_l (2l+1)/(4π) g^l P_l(t), gives
//!   ∫ L(ω) p(−ω·ω_o) dω = Σ_i g^{l(i)} c_i Y_i(−ω_o) ([`hg_ambient_f64`]; the test
//!   `hg_ambient_matches_quadrature` checks it, sign included, against brute-force quadrature).
//! * **Min/max-depth texel** (light space, depths in [0, 1]): R = min z (MIN blend), G =
//!   min(1 − z) (MIN blend; max z = 1 − G), A = accumulated density-opacity (ADD blend). Empty
//!   texels are cleared to R = G = 1, A = 0 (reference/techniques.md §A "Particle thickness").
//! * **Soft particles** compare linear view depths; the scene depth is a standard Vulkan [0, 1]
//!   depth with finite near and far planes (not reversed, not infinite).
use crate::sh::basis::{band_of, eval_basis, MAX_ORDER};
use std::f64::consts::PI;

/// |g| is clamped to this, as pbrt-v4 does (reference/techniques.md §A): the peak
/// (1 + g)/(4π(1 − g)²) grows without bound as g → 1. It is the f32 nearest 0.99, the value the
/// shader's literal `0.99` becomes, so the twin and the GPU clamp to the same lobe (at g = 0.99
/// the peak's sensitivity 2/(1 − g) would turn the 1e-8 gap into 2e-6, more than fp32's error).
pub const G_MAX: f64 = 0.99_f32 as f64;

/// Thickness at or below which a texel is taken to have no depth extent, so its average
/// density is 0 (not A / thickness). One fp16 ulp of depths in [0.5, 1) (2^-11): in an R16G16
/// min/max target a single layer of sprites, stored as R = fp16(z) and G = fp16(1 − z), can show
/// a phantom max − min of up to half an ulp from each channel, i.e. up to this. Below it the
/// thickness is quantisation, not a measured extent, and dividing A by it would make up a
/// density; every texel that holds one flat layer is then treated alike (transparent) instead
/// of flickering between transparent and exp(−A) with the rounding. An fp32 target would
/// resolve thinner volumes, but it is not required to blend (techniques.md §C), so the engine
/// keeps one ε for both.
pub const THICKNESS_EPSILON: f64 = 1.0 / 2048.0;

/// Attenuations below the smallest normal fp16 (2^-14 = 6.1e-5, reached at optical depth
/// 14·ln 2 ≈ 9.70, techniques.md §C "exp(−x)") are flushed to 0 explicitly: the result is then
/// a normal number (or 0) whether it stays fp32 or is stored in an fp16 target, and no value
/// depends on how a device treats subnormals. The absolute change is < 6.1e-5 of the light.
pub const ATTENUATION_FLUSH: f64 = 1.0 / 16384.0;

/// 1/(4π).
const INV_4PI: f64 = 1.0 / (4.0 * PI);

/// g clamped to [−G_MAX, G_MAX]; NaN becomes 0 (isotropic). Written with ordered comparisons
/// only, like the shader's.
pub fn clamp_g(g: f64) -> f64 {
    if g >= -G_MAX && g <= G_MAX {
        g
    } else if g > 0.0 {
        G_MAX
    } else if g < 0.0 {
        -G_MAX
    } else {
        0.0
    }
}

/// cosθ clamped to [−1, 1] (a dot product of normalised vectors can overshoot by an ulp);
/// NaN becomes −1.
pub fn clamp_cos(c: f64) -> f64 {
    if c > -1.0 {
        c.min(1.0)
    } else {
        -1.0
    }
}

/// The Henyey–Greenstein phase function p(cosθ) = (1 − g²)/(4π(1 + g² − 2g·cosθ)^{3/2}), with
/// θ as in the module's conventions and g clamped to ±[`G_MAX`], evaluated in the stable
/// denominator form (1 − |g|)² + 2|g|(1 − sign(g)·cosθ): both terms are ≥ 0, so nothing
/// cancels at the peak. For g ≥ 0 this is the issue's (1 − g)² + 2g(1 − cosθ); for g < 0 it
/// is the same form after p_g(c) = p_{−g}(−c), since for g < 0 the issue's form would subtract
/// at the back peak. 1 − g² is written (1 − g)(1 + g), which does not cancel either.
pub fn hg_f64(g: f64, cos_theta: f64) -> f64 {
    hg_stable_rounded(g, cos_theta, |x| x)
}

/// The textbook form (1 − g²)/(4π(1 + g² − 2g·cosθ)^{3/2}), g clamped alike: equal to
/// [`hg_f64`] in exact arithmetic, kept to show what its cancellation costs in low precision.
pub fn hg_textbook_f64(g: f64, cos_theta: f64) -> f64 {
    hg_textbook_rounded(g, cos_theta, |x| x)
}

/// [`hg_f64`]'s exact operation sequence with every intermediate rounded to IEEE half, as a
/// shader that computed HG in fp16 would (the shader itself uses fp32). Each step is evaluated
/// in f64 and then rounded once to f16; f64 carries more than 2·11 + 2 bits, so that double
/// rounding equals correct f16 rounding for +, −, ×, ÷ and √. g is clamped first and then
/// rounded, so it runs at f16(G_MAX) = 0.990234375, a little beyond G_MAX (peak 1661, finite).
pub fn hg_f16_emulated(g: f64, cos_theta: f64) -> f64 {
    hg_stable_rounded(g, cos_theta, round_f16)
}

/// [`hg_textbook_f64`] in emulated fp16: 1 + g² − 2g rounds to 0 at g = 0.99 (Inf) and loses
/// 10 % at the g = 0.9 peak (techniques.md §C).
pub fn hg_textbook_f16_emulated(g: f64, cos_theta: f64) -> f64 {
    hg_textbook_rounded(g, cos_theta, round_f16)
}

/// x rounded to the nearest IEEE half (ties to even; beyond 65504 → ±Inf), back as f64.
pub fn round_f16(x: f64) -> f64 {
    half::f16::from_f64(x).to_f64()
}

/// The stable form with `r` applied after every operation (identity for f64). The order of
/// operations is the shader's: p = (k / d) · d^{−1/2}, never d^{3/2}, which is subnormal in
/// fp16 at the g = 0.99 peak (d ≈ 1e-4, d^{3/2} ≈ 1e-6).
fn hg_stable_rounded(g: f64, cos_theta: f64, r: impl Fn(f64) -> f64) -> f64 {
    let g = r(clamp_g(g));
    let c = r(clamp_cos(cos_theta));
    let a = g.abs();
    // Fold g < 0 onto the forward lobe: p_g(c) = p_{−g}(−c).
    let s = if g < 0.0 { -c } else { c };
    let one_minus = r(1.0 - a);
    let d = r(r(one_minus * one_minus) + r(r(2.0 * a) * r(1.0 - s)));
    let k = r(r(r(1.0 - g) * r(1.0 + g)) * r(INV_4PI));
    r(r(k / d) * r(1.0 / d.sqrt()))
}

/// The textbook form with `r` after every operation, in the same (k / d)·d^{−1/2} order.
fn hg_textbook_rounded(g: f64, cos_theta: f64, r: impl Fn(f64) -> f64) -> f64 {
    let g = r(clamp_g(g));
    let c = r(clamp_cos(cos_theta));
    let g2 = r(g * g);
    let d = r(r(1.0 + g2) - r(r(2.0 * g) * c));
    let k = r(r(1.0 - g2) * r(INV_4PI));
    r(r(k / d) * r(1.0 / d.sqrt()))
}

/// In-scattered radiance toward the viewer from SH lighting `coeffs` (RGB, at most 16, index
/// l(l+1)+m, radiance arriving from each direction) through an HG particle of asymmetry `g`
/// (clamped like [`hg_f64`]): Σ_i g^{l(i)} c_i Y_i(−ω_o), ω_o = `toward_viewer` normalised
/// (module docs for the derivation and the sign). A zero or non-finite `toward_viewer` keeps
/// band 0 only, the direction average, as the shader does.
pub fn hg_ambient_f64(g: f64, coeffs: &[[f64; 3]], toward_viewer: [f64; 3]) -> [f64; 3] {
    assert!(coeffs.len() <= MAX_ORDER * MAX_ORDER, "{} SH coefficients > {}", coeffs.len(), MAX_ORDER * MAX_ORDER);
    let g = clamp_g(g);
    let len2 = toward_viewer.iter().map(|v| v * v).sum::<f64>();
    let n = if len2 > 1e-30 && len2 <= f32::MAX as f64 { coeffs.len() } else { coeffs.len().min(1) };
    let d = toward_viewer.map(|v| -v / len2.sqrt());
    let order = (n as f64).sqrt().ceil() as usize;
    let y = if n > 1 { eval_basis(order, d) } else { eval_basis(order, [0.0, 0.0, 1.0]) };
    let mut out = [0.0; 3];
    for (i, c) in coeffs[..n].iter().enumerate() {
        let w = g.powi(band_of(i) as i32) * y[i];
        for k in 0..3 {
            out[k] += w * c[k];
        }
    }
    out
}

/// One min/max-depth texel, decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thickness {
    /// The nearest particle depth from the light (R).
    pub min_z: f64,
    /// The farthest particle depth from the light (1 − G); below `min_z` in an empty texel.
    pub max_z: f64,
    /// Average density over the thickness, A / thickness, or 0 where the thickness is at most
    /// [`THICKNESS_EPSILON`] or A is not positive.
    pub density: f64,
}

impl Thickness {
    /// max − min, clamped ≥ 0: an empty texel's −1 (and NaN) give 0, so nothing brightens.
    pub fn thickness(&self) -> f64 {
        let t = self.max_z - self.min_z;
        if t > 0.0 {
            t
        } else {
            0.0
        }
    }

    /// How much of the volume light has crossed before reaching depth `z`:
    /// clamp(z − min_z, 0, thickness) (NaN → 0).
    pub fn depth_inside(&self, z: f64) -> f64 {
        let d = z - self.min_z;
        if !(d > 0.0) {
            0.0
        } else {
            d.min(self.thickness())
        }
    }
}

/// Decodes a texel (R, G, B unused, A).
pub fn decode_min_max(rgba: [f64; 4]) -> Thickness {
    let (min_z, max_z) = (rgba[0], 1.0 - rgba[1]);
    let mut t = Thickness { min_z, max_z, density: 0.0 };
    let thickness = t.thickness();
    if thickness > THICKNESS_EPSILON && rgba[3] > 0.0 {
        t.density = rgba[3] / thickness;
    }
    t
}

/// exp(−τ), exactly 1 where τ is 0, negative or NaN (no light is added, and a device's exp
/// need not return exactly 1 at 0), clamped ≤ 1 and flushed to 0 below [`ATTENUATION_FLUSH`].
pub fn transmittance_f64(tau: f64) -> f64 {
    if !(tau > 0.0) {
        return 1.0;
    }
    let a = (-tau).exp();
    if a >= ATTENUATION_FLUSH {
        a.min(1.0)
    } else {
        0.0
    }
}

/// The light reaching a particle inside the volume at light depth `particle_z`: it has crossed
/// only the part of the volume in front of it, d = clamp(z_p − min z, 0, thickness), so the
/// attenuation is exp(−d · density). A particle in front of the volume gets 1, one behind it
/// [`receiver_attenuation_f64`]'s value.
pub fn attenuation_f64(texel: [f64; 4], particle_z: f64) -> f64 {
    let t = decode_min_max(texel);
    transmittance_f64(t.depth_inside(particle_z) * t.density)
}

/// The light reaching a receiver behind the whole volume: exp(−thickness · density).
pub fn receiver_attenuation_f64(texel: [f64; 4]) -> f64 {
    let t = decode_min_max(texel);
    transmittance_f64(t.thickness() * t.density)
}

/// Whether the planes can be linearised: 0 < near ≤ far < ∞ (near = far allowed: every depth
/// is then at that distance).
pub fn depth_planes_valid(near: f64, far: f64) -> bool {
    near > 0.0 && far >= near && far <= f32::MAX as f64
}

/// The linear view depth of a standard Vulkan [0, 1] depth `d` (d clamped to [0, 1], NaN → 0),
/// z = n·f/(f − d(f − n)), evaluated as n/((1 − d) + d·(n/f)) (divide through by f): both
/// terms of the denominator are ≥ 0, so it neither cancels near d = 1 nor overflows n·f, and it
/// is ≥ n/f > 0. Invalid planes ([`depth_planes_valid`]) give 0.
pub fn linear_depth_f64(d: f64, near: f64, far: f64) -> f64 {
    if !depth_planes_valid(near, far) {
        return 0.0;
    }
    let d = if d > 0.0 { d.min(1.0) } else { 0.0 };
    near / ((1.0 - d) + d * (near / far))
}

/// The soft-particle alpha factor saturate(scale · (scene_z − particle_view_z)) with scene_z =
/// [`linear_depth_f64`] of the scene depth `scene_d`. Fade 1 (no soft fading) where nothing is
/// behind the particle (d ≥ 1: sky or far plane, before linearising, so no Inf − Inf with
/// any projection), where soft fading is off (scale ≤ 0, NaN or ±Inf), where the planes cannot
/// be linearised, and where the product is NaN. Never NaN.
pub fn soft_fade_f64(scene_d: f64, particle_view_z: f64, near: f64, far: f64, scale: f64) -> f64 {
    if !(scale > 0.0 && scale <= f32::MAX as f64) || !(scene_d < 1.0) || !depth_planes_valid(near, far) {
        return 1.0;
    }
    let x = scale * (linear_depth_f64(scene_d, near, far) - particle_view_z);
    if !(x < 1.0) {
        1.0
    } else if x > 0.0 {
        x
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::basis::{gauss_legendre, sphere_quadrature};

    /// f16 unit roundoff 2^-11.
    const U16: f64 = 1.0 / 2048.0;

    /// Composite Gauss–Legendre on [−1, 1], graded toward both ends, where HG peaks for
    /// g = ±0.99 (width (1 − |g|)²/(2|g|) ≈ 5e-5 in cosθ): panels [1 − 2^{−k+1}, 1 − 2^{−k}] for
    /// k = 1 … K and [1 − 2^{−K}, 1], mirrored. The pole of p at 1 + (1 − g)²/(2g) then lies
    /// at least 0.4 half-widths beyond the last panel, so 16 nodes per panel converge like
    /// 2.4^{−32} ≈ 1e-12, and every farther panel faster.
    fn graded_rule(levels: u32, nodes: usize) -> Vec<(f64, f64)> {
        let gl = gauss_legendre(nodes);
        let mut edges: Vec<f64> = (0..=levels).map(|k| 1.0 - 2f64.powi(-(k as i32))).collect();
        edges.push(1.0);
        let mut rule = Vec::new();
        for w in edges.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for &(x, wt) in &gl {
                rule.push((mid + half * x, half * wt));
                rule.push((-(mid + half * x), half * wt));
            }
        }
        rule
    }

    #[test]
    fn henyey_greenstein_integrates_to_one() {
        let rule = graded_rule(14, 16);
        for g in [-0.99, -0.5, 0.0, 0.5, 0.9, 0.99] {
            let integral = 2.0 * PI * rule.iter().map(|&(c, w)| w * hg_f64(g, c)).sum::<f64>();
            // Within the brief's 1e-4 and, tighter, within the rule's own convergence (above)
            // plus f64 rounding of ~500 terms: 1e-10.
            assert!((integral - 1.0).abs() < 1e-10, "g = {g}: ∫p = {integral}");
        }
        // The rule can fail: a mis-normalised HG (tectonics.js divides by 4 + π) does not
        // integrate to 1.
        let wrong = 2.0 * PI * rule.iter().map(|&(c, w)| w * hg_f64(0.5, c) * 4.0 * PI / (4.0 + PI)).sum::<f64>();
        assert!((wrong - 1.0).abs() > 1e-4);
    }

    #[test]
    fn henyey_greenstein_is_finite_at_g_099_in_fp16_and_fp32() {
        // Every half in [−1, 1].
        let cosines: Vec<f64> = (0..=u16::MAX).map(|b| half::f16::from_bits(b).to_f64()).filter(|c| (-1.0..=1.0).contains(c)).collect();
        // The stable form's fp16 error against f64 at the same (f16) g and cosθ, first order in
        // u = 2^-11: k = (1 − g)(1 + g)/(4π) 5 roundings, d 4 (its two terms are ≥ 0),
        // k / d 1 more, d^{−1/2} half of d's plus 1, the product 1: 5 + 4 + 1 + 2 + 1 + 1 = 14u.
        // The reference is HG at exactly the g the emulation used: f16(G_MAX) = 0.990234375 is
        // a little beyond G_MAX, so it must not be clamped again.
        let exact = |g: f64, c: f64| (1.0 - g) * (1.0 + g) * INV_4PI / (1.0 + g * g - 2.0 * g * c).powf(1.5);
        let bound = 14.0 * U16;
        for g in [0.99, -0.99, 0.9, -0.9, 0.5] {
            let g16 = round_f16(clamp_g(g));
            let mut worst = 0.0f64;
            for &c in &cosines {
                let (p16, p) = (hg_f16_emulated(g, c), exact(g16, c));
                assert!(p16.is_finite() && p16 > 0.0, "g = {g}, cosθ = {c}: fp16 stable p = {p16}");
                worst = worst.max((p16 / p - 1.0).abs());
            }
            eprintln!("g = {g}: fp16 stable form worst relative error {worst:e} (bound {bound:e})");
            assert!(worst <= bound, "g = {g}: fp16 stable form relative error {worst:e} > {bound:e}");
        }
        // The textbook form in fp16: 1 + g² − 2g·cosθ rounds to 0 at the g = 0.99 peak …
        assert!(hg_textbook_f16_emulated(0.99, 1.0).is_infinite());
        assert!(hg_textbook_f16_emulated(-0.99, -1.0).is_infinite());
        // … and loses about 10 % at the g = 0.9 peak (techniques.md §C); the stable form stays
        // within its bound there. A regression of hg_f64 to the textbook form would fail the
        // loop above, which runs hg_f64's own operation sequence in fp16.
        let g16 = round_f16(0.9);
        let textbook = hg_textbook_f16_emulated(0.9, 1.0) / exact(g16, 1.0) - 1.0;
        eprintln!("textbook fp16 at the g = 0.9 peak: {textbook:e}");
        assert!(textbook < -0.05, "textbook fp16 at the g = 0.9 peak: {textbook:e}");
        // Both forms are the same function in f64 (at g = 0.99, c = 1 the textbook's d ≈ 1e-4
        // carries g²'s rounding 1e-16: 1.5e-12 relative).
        for &c in cosines.iter().step_by(97) {
            let (a, b) = (hg_f64(0.99, c), hg_textbook_f64(0.99, c));
            assert!((a / b - 1.0).abs() < 1e-11, "cosθ = {c}: {a} vs {b}");
        }
        // fp32 (the shader's precision): the stable form in f32 arithmetic is finite everywhere.
        for &c in &cosines {
            let p = hg_stable_rounded(0.99, c, |x| x as f32 as f64);
            assert!(p.is_finite() && p > 0.0);
        }
        // |g| beyond G_MAX (the f32 0.99, which the shader's 0.99 is) is clamped: the same
        // lobe, exactly.
        for &c in cosines.iter().step_by(31) {
            assert_eq!(hg_f64(1.5, c), hg_f64(G_MAX, c));
            assert_eq!(hg_f64(-4.0, c), hg_f64(-G_MAX, c));
            assert!((hg_f64(1.5, c) / hg_f64(0.99, c) - 1.0).abs() < 1e-5, "G_MAX is 0.99 to f32 precision");
            assert_eq!(hg_f64(f64::NAN, c), hg_f64(0.0, c));
        }
        assert_eq!(hg_f64(0.0, 0.3), INV_4PI);
    }

    #[test]
    fn henyey_greenstein_positive_g_scatters_forward() {
        // θ between the light's travel and the direction toward the viewer: with g > 0 a
        // viewer looking into the light (cosθ = 1) sees more than one beside it.
        assert!(hg_f64(0.6, 1.0) > hg_f64(0.6, 0.0) && hg_f64(0.6, 0.0) > hg_f64(0.6, -1.0));
        assert!(hg_f64(-0.6, -1.0) > hg_f64(-0.6, 1.0));
        // p_g(c) = p_{−g}(−c), the fold the stable form uses.
        for c in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            assert!((hg_f64(-0.8, c) / hg_f64(0.8, -c) - 1.0).abs() < 1e-15);
        }
    }

    use crate::rng::XorShift64 as Rng;

    #[test]
    fn hg_ambient_matches_quadrature() {
        // A random band-limited L (16 RGB coefficients in [−1, 1]) against brute force:
        // ∫ L(ω) p(cosθ) dω with cosθ = −ω·ω_o (light from ω travels along −ω), on a
        // product quadrature in the world frame, not aligned with ω_o. It is exact for
        // degree < 320; L is degree 3 and HG's Legendre tail beyond l = 316 is
        // Σ (2l+1)/(4π)·0.9^l ≈ 1e-13 for |g| ≤ 0.9, far below the 1e-6 asserted.
        let mut rng = Rng(0x5ca7_7e12);
        let coeffs: Vec<[f64; 3]> = (0..16).map(|_| [rng.signed(), rng.signed(), rng.signed()]).collect();
        let quad = sphere_quadrature(160, 320);
        let radiance: Vec<[f64; 3]> = quad.iter().map(|(d, _)| crate::sh::basis::eval_rgb(&coeffs, *d)).collect();
        for g in [-0.9, -0.5, 0.0, 0.3, 0.7, 0.9] {
            for _ in 0..3 {
                let viewer = rng.unit();
                let mut brute = [0.0; 3];
                for ((d, w), l) in quad.iter().zip(&radiance) {
                    let cos_theta = -(d[0] * viewer[0] + d[1] * viewer[1] + d[2] * viewer[2]);
                    let p = hg_f64(g, cos_theta);
                    for k in 0..3 {
                        brute[k] += w * l[k] * p;
                    }
                }
                let got = hg_ambient_f64(g, &coeffs, viewer);
                for k in 0..3 {
                    assert!((got[k] - brute[k]).abs() < 1e-6, "g = {g}, ω_o = {viewer:?}: SH {got:?}, quadrature {brute:?}");
                }
                // The check can fail: the opposite sign (Y(+ω_o), pbrt's convention mixed in)
                // is far off wherever g ≠ 0 meets odd bands.
                if g.abs() >= 0.5 {
                    let flipped = hg_ambient_f64(g, &coeffs, viewer.map(|v| -v));
                    let off = (0..3).map(|k| (flipped[k] - brute[k]).abs()).fold(0.0, f64::max);
                    assert!(off > 1e-3, "g = {g}: flipped direction agrees ({off:e})");
                }
            }
        }
        // A degenerate direction keeps band 0 (the average over the sphere, g-independent).
        let avg = hg_ambient_f64(0.7, &coeffs, [0.0; 3]);
        for k in 0..3 {
            assert_eq!(avg[k], coeffs[0][k] * crate::sh::basis::Y00);
        }
    }

    fn texel(min_z: f64, max_z: f64, a: f64) -> [f64; 4] {
        [min_z, 1.0 - max_z, 0.0, a]
    }

    #[test]
    fn empty_min_max_texel_gives_attenuation_one() {
        let empty = [1.0, 1.0, 0.0, 0.0];
        let t = decode_min_max(empty);
        assert_eq!((t.min_z, t.max_z, t.thickness(), t.density), (1.0, 0.0, 0.0, 0.0), "max − min = −1 clamps to 0");
        for z in [0.0, 0.25, 0.5, 0.999, 1.0, 2.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(attenuation_f64(empty, z), 1.0, "z = {z}");
        }
        assert_eq!(receiver_attenuation_f64(empty), 1.0);
    }

    #[test]
    fn single_sprite_thickness_and_attenuation() {
        // One sprite spanning light depths [0.25, 0.5] with density 2: A = 2 · 0.25 = 0.5.
        let tx = texel(0.25, 0.5, 0.5);
        let t = decode_min_max(tx);
        assert_eq!((t.min_z, t.max_z, t.thickness(), t.density), (0.25, 0.5, 0.25, 2.0));
        assert_eq!(attenuation_f64(tx, 0.1), 1.0, "in front of the volume");
        assert_eq!(attenuation_f64(tx, 0.25), 1.0, "on its front face");
        assert_eq!(attenuation_f64(tx, 0.375), (-0.25f64).exp(), "halfway: d = 0.125, τ = 0.25");
        assert_eq!(attenuation_f64(tx, 0.5), (-0.5f64).exp(), "on its back face: τ = A");
        assert_eq!(attenuation_f64(tx, 0.9), (-0.5f64).exp(), "behind it");
        assert_eq!(receiver_attenuation_f64(tx), (-0.5f64).exp());
        // Thinner than ε: no extent, so no made-up density.
        let flat = texel(0.5, 0.5 + THICKNESS_EPSILON, 3.0);
        assert_eq!(decode_min_max(flat).density, 0.0);
        assert_eq!(receiver_attenuation_f64(flat), 1.0);
        let thin = texel(0.5, 0.5 + 2.0 * THICKNESS_EPSILON, 3.0);
        assert!((receiver_attenuation_f64(thin) - (-3.0f64).exp()).abs() < 1e-15);
    }

    /// Texels a blend could produce, and ones it should not but shading must survive.
    fn adversarial_texels() -> Vec<[f64; 4]> {
        vec![
            [0.5, 0.5, 0.0, 2.0],                 // A > 0, thickness 0
            [0.8, 0.5, 0.0, 2.0],                 // negative thickness (max 0.5 < min 0.8)
            [1.0, 1.0, 0.0, 5.0],                 // A > 0 in a cleared texel
            [0.5, 0.5 - 1e-7, 0.0, 1.0],          // thickness 1e-7 ≤ ε
            [0.1, 0.1, 0.0, 1e30],                // huge density
            [0.1, 0.1, 0.0, f32::MAX as f64],
            [0.1, 0.1, 0.0, f64::INFINITY],
            [0.1, 0.1, 0.0, -3.0],                // negative accumulation
            [0.1, 0.1, 0.0, f64::NAN],
            [f64::NAN, 0.1, 0.0, 1.0],
            [0.1, f64::NAN, 0.0, 1.0],
            [f64::NEG_INFINITY, 0.1, 0.0, 1.0],   // infinite thickness
            [0.0, 0.0, 0.0, 9.70],                // around the flush threshold
            [0.0, 0.0, 0.0, 9.71],
            [0.0, 0.0, 0.0, 87.5],                // fp32 exp subnormal
            [0.0, 0.0, 0.0, 110.0],               // fp32 exp 0
        ]
    }

    fn check_attenuation(a: f64, what: &str) {
        assert!((0.0..=1.0).contains(&a), "{what}: {a}");
        assert!(a == 0.0 || a >= ATTENUATION_FLUSH, "{what}: {a} not flushed");
    }

    #[test]
    fn attenuation_never_brightens_or_goes_subnormal() {
        let mut rng = Rng(0xa77e_2024);
        let mut texels = adversarial_texels();
        for _ in 0..2000 {
            let (z0, z1) = (rng.next_f64(), rng.next_f64());
            texels.push(texel(z0.min(z1), z0.max(z1), 40.0 * rng.next_f64()));
        }
        let zs = [-1.0, 0.0, 0.05, 0.3, 0.5, 0.7, 0.95, 1.0, 3.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for tx in &texels {
            let receiver = receiver_attenuation_f64(*tx);
            check_attenuation(receiver, &format!("receiver {tx:?}"));
            let mut previous = 1.0;
            for &z in &zs {
                let a = attenuation_f64(*tx, z);
                check_attenuation(a, &format!("{tx:?} at z = {z}"));
                assert!(a >= receiver, "{tx:?} at z = {z}: {a} < receiver {receiver}");
                // Deeper particles receive no more light (the finite z above are increasing).
                if z.is_finite() && z >= 0.0 {
                    assert!(a <= previous, "{tx:?}: brighter deeper at z = {z}");
                    previous = a;
                }
            }
        }
        // The flush: τ just below 14 ln 2 is kept, just above is 0.
        assert!(transmittance_f64(9.70) >= ATTENUATION_FLUSH);
        assert_eq!(transmittance_f64(9.71), 0.0);
        assert_eq!(transmittance_f64(0.0), 1.0);
        assert_eq!(transmittance_f64(-5.0), 1.0);
    }

    #[test]
    fn soft_particles_have_no_nan_at_sky_pixels_or_zero_scale() {
        let (n, f) = (0.1, 100.0);
        // Sky / far plane: fade 1 whatever the particle.
        for pz in [0.5, 50.0, 1e9, f64::INFINITY] {
            assert_eq!(soft_fade_f64(1.0, pz, n, f, 2.0), 1.0);
            assert_eq!(soft_fade_f64(1.5, pz, n, f, 2.0), 1.0);
            assert_eq!(soft_fade_f64(f64::NAN, pz, n, f, 2.0), 1.0);
        }
        // Just below the far plane: a finite depth that still fades.
        let below = 1.0 - f32::EPSILON as f64 / 2.0;
        let z = linear_depth_f64(below, n, f);
        assert!(z.is_finite() && z > 99.0 && z <= f, "{z}");
        assert!((soft_fade_f64(below, z - 0.25, n, f, 2.0) - 0.5).abs() < 1e-12);
        // Soft fading off: scale 0, negative, NaN, ±Inf.
        for scale in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(soft_fade_f64(0.5, 0.2, n, f, scale), 1.0, "scale {scale}");
        }
        // near = far: every depth is at that distance; invalid planes turn fading off.
        assert!((linear_depth_f64(0.3, 5.0, 5.0) - 5.0).abs() < 1e-14);
        assert!((soft_fade_f64(0.3, 4.5, 5.0, 5.0, 1.0) - 0.5).abs() < 1e-14);
        for (n, f) in [(0.0, 0.0), (0.0, 10.0), (-1.0, 10.0), (10.0, 1.0), (0.1, f64::INFINITY), (f64::NAN, 1.0), (0.1, f64::NAN)] {
            assert_eq!(soft_fade_f64(0.5, 0.2, n, f, 1.0), 1.0, "planes {n}, {f}");
            assert!(!linear_depth_f64(0.5, n, f).is_nan());
        }
        // NaN or infinite particle depths.
        assert_eq!(soft_fade_f64(0.5, f64::NAN, n, f, 1.0), 1.0);
        assert_eq!(soft_fade_f64(0.5, f64::INFINITY, n, f, 1.0), 0.0);
        assert_eq!(soft_fade_f64(0.5, f64::NEG_INFINITY, n, f, 1.0), 1.0);
        // An ordinary fade: the scene 10 units away, the particle 0.5 in front of it.
        let d10 = f * (1.0 - n / 10.0) / (f - n);
        assert!((soft_fade_f64(d10, 9.5, n, f, 1.0) - 0.5).abs() < 1e-12);
        assert_eq!(soft_fade_f64(d10, 10.5, n, f, 1.0), 0.0, "particle behind the scene");
        assert_eq!(soft_fade_f64(d10, 2.0, n, f, 1.0), 1.0, "well in front");
    }

    #[test]
    fn linear_depth_is_the_issue_formula() {
        // n/((1 − d) + d·n/f) is n·f/(f − d(f − n)) divided through by f.
        let mut rng = Rng(0x11ea_7de9);
        for _ in 0..1000 {
            let n = 0.01 + rng.next_f64();
            let f = n * (1.0 + 1000.0 * rng.next_f64());
            let d = rng.next_f64();
            let issue = n * f / (f - d * (f - n));
            let z = linear_depth_f64(d, n, f);
            assert!((z / issue - 1.0).abs() < 1e-12, "d {d}, n {n}, f {f}: {z} vs {issue}");
        }
        assert_eq!(linear_depth_f64(0.0, 0.1, 100.0), 0.1);
        assert!((linear_depth_f64(1.0, 0.1, 100.0) - 100.0).abs() < 1e-12);
    }
}
