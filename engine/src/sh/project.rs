//! Projection onto SH in f64: of a function (by exact-solid-angle cube quadrature), and of an
//! equirectangular image resampled to a cube (the step in front of both `whiteout sh` paths).
//! The twin of the `sh_project` GPU pass is `techniques::prt::sh_twin`.
use super::basis::{coefficient_count, eval_basis};
use super::cube::{atlas_texel, texel_direction};
use super::ShRgb;
use crate::lighting::equirect::EquirectImage;

/// c_i = ∫ f(ω) Y_i(ω) dω by an n × n-per-face cube quadrature with exact texel solid angles,
/// f sampled at texel centres. Streams texel by texel (no table), so n = 1024 — the bench's
/// reference — fits in memory.
pub fn project_fn(order: usize, n: usize, f: impl Fn([f64; 3]) -> [f64; 3]) -> ShRgb {
    let k = coefficient_count(order);
    let mut out = vec![[0.0; 3]; k];
    for t in 0..6 * n * n {
        let (face, i, j) = atlas_texel(t, n);
        let d = texel_direction(face, i, j, n);
        let omega = super::cube::texel_solid_angle(i, j, n);
        let rgb = f(d);
        for (c, y) in eval_basis(order, d).iter().enumerate() {
            for ch in 0..3 {
                out[c][ch] += omega * y * rgb[ch];
            }
        }
    }
    out
}

/// The HDR store rule every float16 target obeys (engine::techniques::hdr): NaN and negative
/// to 0, large values to 32000, so a cube texel is never Inf in float16.
fn store(x: f64) -> f64 {
    if x > 0.0 { x.min(32000.0) } else { 0.0 }
}

/// Resamples an equirectangular image to a 6n × n cube atlas: each cube texel is the mean of
/// k × k sub-texel directions, each looked up in the equirect texel that contains it, with k
/// chosen so that sub-samples are no further apart than the equirect's texels. This is the
/// CPU step in front of both `whiteout sh` paths; the GPU path then stores the atlas in
/// float16 and projects it with `sh_project`, the `--cpu` path projects it in f64.
pub fn equirect_to_atlas(img: &EquirectImage, n: usize) -> Vec<[f64; 3]> {
    let k = (img.height as f64 / n as f64).ceil().clamp(1.0, 16.0) as usize;
    (0..6 * n * n)
        .map(|t| {
            let (face, i, j) = atlas_texel(t, n);
            let mut sum = [0.0; 3];
            for sj in 0..k {
                for si in 0..k {
                    let u = 2.0 * (i as f64 + (si as f64 + 0.5) / k as f64) / n as f64 - 1.0;
                    let v = 2.0 * (j as f64 + (sj as f64 + 0.5) / k as f64) / n as f64 - 1.0;
                    let d = super::cube::face_direction(face, u, v);
                    let (x, y) = img.direction_to_texel(d);
                    let p = img.texel(x, y);
                    for ch in 0..3 {
                        sum[ch] += store(p[ch] as f64);
                    }
                }
            }
            sum.map(|s| s / (k * k) as f64)
        })
        .collect()
}

/// Irradiance E(n) = Σ Â_l c_lm Y_lm(n) from radiance coefficients (Ramamoorthi & Hanrahan
/// 2001), clamped at 0 because a truncated series rings below zero (techniques.md §C).
pub fn irradiance(coeffs: &[[f64; 3]], n: [f64; 3]) -> [f64; 3] {
    let order = (coeffs.len() as f64).sqrt() as usize;
    let y = eval_basis(order, n);
    let mut e = [0.0; 3];
    for (i, (c, yi)) in coeffs.iter().zip(&y).enumerate() {
        let a = super::light::cosine_convolution(super::basis::band_of(i));
        for ch in 0..3 {
            e[ch] += a * c[ch] * yi;
        }
    }
    e.map(|v| v.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn constant_environment_projects_to_c0_only() {
        // c0 = ∫ L·Y00 dω = 4π·L·(1/(2√π)) = √(4π)·L; the cube's exact solid angles sum to 4π.
        let l = 0.7;
        let c = project_fn(4, 32, |_| [l, 2.0 * l, 3.0 * l]);
        for ch in 0..3 {
            let want = (4.0 * PI).sqrt() * l * (ch + 1) as f64;
            assert!((c[0][ch] - want).abs() < 1e-6 * want, "c0 = {}", c[0][ch]);
            for (i, ci) in c.iter().enumerate().skip(1) {
                assert!(ci[ch].abs() < 1e-6 * want, "c{i} = {}", ci[ch]);
            }
        }
    }

    #[test]
    fn band_limited_function_is_recovered_by_cube_quadrature() {
        // f = Σ a_i Y_i with degree ≤ 3: the cube quadrature's error is its Gram matrix's
        // deviation from I, 1.5e-4 at 64² (techniques.md §C), falling as 1/n².
        let a: Vec<f64> = (0..16).map(|i| ((i * 7 % 5) as f64 - 2.0) * 0.3 + if i == 0 { 2.0 } else { 0.0 }).collect();
        let f = |d: [f64; 3]| {
            let y = eval_basis(4, d);
            let v: f64 = a.iter().zip(&y).map(|(a, y)| a * y).sum();
            [v, v, v]
        };
        let err = |n: usize| project_fn(4, n, f).iter().zip(&a).map(|(c, a)| (c[0] - a).abs()).fold(0.0, f64::max);
        let (e32, e64) = (err(32), err(64));
        assert!(e64 < 2e-4 * 3.0, "err at 64² = {e64}");
        assert!(e32 / e64 > 3.0, "quadrature error does not fall ~1/n²: {e32} → {e64}");
    }
}
