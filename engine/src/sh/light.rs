//! Lights in SH: the convolution constants of the clamped cosine, and the sun as a zonal cone
//! (DirectXSH `XMSHEvalConeLight`), added analytically because a 2° disk point-sampled by a
//! 64² capture gives coefficient errors that jump with the face size (techniques.md §C).
use super::basis::{coefficient_count, eval_basis, legendre};
use std::f64::consts::PI;

/// Â_l: the clamped cosine's convolution constant (R&H 2001; Filament `computeTruncatedCosSh`
/// for the even-l closed form): π, 2π/3, π/4, 0, −π/24.
pub fn cosine_convolution(l: usize) -> f64 {
    match l {
        0 => PI,
        1 => 2.0 * PI / 3.0,
        _ if l % 2 == 1 => 0.0,
        _ => {
            let h = l / 2;
            let fact = |n: usize| (1..=n).map(|k| k as f64).product::<f64>();
            let sign = if (h - 1) % 2 == 0 { 1.0 } else { -1.0 };
            2.0 * PI * sign / ((l + 2) as f64 * (l as f64 - 1.0)) * fact(l) / (2f64.powi(l as i32) * fact(h) * fact(h))
        }
    }
}

/// ∫_{cosα}^{1} P_l(t) dt for l ≤ 3, written in e = 1 − cosα = 2sin²(α/2) and
/// s = 1 − cos²α = e(2 − e), so a small disk does not cancel: the sun's e is ~1e-5, which
/// fp32's cosα (spacing 6e-8) would carry to 0.5 % only.
/// l = 0: e; l = 1: s/2; l = 2: cosα·s/2; l = 3: (5cos²α − 1)·s/8.
pub fn legendre_cap_integral(l: usize, half_angle: f64) -> f64 {
    let e = 2.0 * (0.5 * half_angle).sin().powi(2);
    let x = 1.0 - e;
    let s = e * (2.0 - e);
    match l {
        0 => e,
        1 => 0.5 * s,
        2 => 0.5 * x * s,
        3 => (5.0 * x * x - 1.0) * s / 8.0,
        _ => (legendre(l - 1, x) - legendre(l + 1, x)) / (2 * l + 1) as f64,
    }
}

/// The SH coefficients of a disk of uniform radiance `radiance` and half-angle α about unit
/// direction `dir`. Its zonal coefficients are z_l = 2π·L·√((2l+1)/(4π))·∫_{cosα}^1 P_l, and a
/// zonal function rotated to `dir` has f_lm = √(4π/(2l+1))·z_l·Y_lm(dir) (DirectXSH
/// `fExtraNormFac`), so f_lm = 2π·L·∫P_l·Y_lm(dir).
pub fn cone_light(order: usize, dir: [f64; 3], half_angle: f64, radiance: [f64; 3]) -> Vec<[f64; 3]> {
    let y = eval_basis(order, dir);
    (0..coefficient_count(order))
        .map(|i| {
            let s = 2.0 * PI * legendre_cap_integral(super::basis::band_of(i), half_angle) * y[i];
            radiance.map(|l| l * s)
        })
        .collect()
}

/// The radiance of a uniform disk of half-angle α that gives irradiance `e` at normal
/// incidence: E = ∫_cap L cosθ dω = π·L·sin²α.
pub fn disk_radiance(e: [f64; 3], half_angle: f64) -> [f64; 3] {
    let sin2 = half_angle.sin().powi(2).max(1e-300);
    e.map(|v| v / (PI * sin2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::project::{irradiance, project_fn};

    #[test]
    fn cosine_convolution_constants_match_ramamoorthi_hanrahan() {
        let want = [PI, 2.0 * PI / 3.0, PI / 4.0, 0.0, -PI / 24.0, 0.0, PI / 64.0];
        for (l, w) in want.iter().enumerate() {
            assert!((cosine_convolution(l) - w).abs() < 1e-15, "Â_{l} = {}", cosine_convolution(l));
        }
    }

    #[test]
    fn cone_light_matches_projecting_the_disk() {
        // A 20° cap sampled by a fine cube: its projection converges to the closed form.
        let dir = [0.3, 0.8, -0.52];
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] as f64).sqrt();
        let dir = dir.map(|v| v / n);
        let alpha = 20f64.to_radians();
        let cos_a = alpha.cos();
        let closed = cone_light(4, dir, alpha, [1.0; 3]);
        let inside = |d: [f64; 3]| if d[0] * dir[0] + d[1] * dir[1] + d[2] * dir[2] >= cos_a { [1.0; 3] } else { [0.0; 3] };
        let sampled = project_fn(4, 256, inside);
        for (i, (a, b)) in closed.iter().zip(&sampled).enumerate() {
            // The cap's edge cuts texels: error ≈ perimeter × texel width / 2 × |Y| ≤ 2e-3.
            assert!((a[0] - b[0]).abs() < 2e-3, "c{i}: closed {} sampled {}", a[0], b[0]);
        }
    }

    #[test]
    fn cap_integrals_match_the_legendre_recurrence() {
        for alpha in [1e-3f64, 0.1, 0.7, 1.5, 2.5] {
            let x = alpha.cos();
            for l in 0..4 {
                let rec = if l == 0 { 1.0 - x } else { (legendre(l - 1, x) - legendre(l + 1, x)) / (2 * l + 1) as f64 };
                let got = legendre_cap_integral(l, alpha);
                assert!((got - rec).abs() < 1e-12, "l = {l}, α = {alpha}: {got} vs {rec}");
            }
        }
    }

    #[test]
    fn disk_irradiance_at_normal_incidence_is_the_sun_irradiance() {
        // The cone's order-3 irradiance toward its axis: close to E for a small disk (Â_3 = 0,
        // so order 3 and 4 agree; what is left is the l ≥ 4 truncation, ~E·(1−P_4 terms)).
        let alpha = 0.5f64.to_radians();
        let e = [3.0, 2.0, 1.0];
        let c = cone_light(3, [0.0, 1.0, 0.0], alpha, disk_radiance(e, alpha));
        let got = irradiance(&c, [0.0, 1.0, 0.0]);
        // Truncated clamped-cosine series at θ = 0: Σ_{l≤2} Â_l(2l+1)/(4π) = 1/4+1/2+5/16 = 1.0625.
        for ch in 0..3 {
            assert!((got[ch] / e[ch] - 1.0625).abs() < 1e-3, "{}", got[ch] / e[ch]);
        }
    }
}
