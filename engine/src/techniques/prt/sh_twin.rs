//! The f64 twin of `sh_project`, and what the GPU's fp32 may differ from it by.
//!
//! The GPU multiplies each texel by a table of Ω·Y built on the CPU (`sh::cube::projection_lut`:
//! CubeMapGen's area element for Ω, the polynomial table of `sh::basis` for Y). The twin shares
//! none of that, so that agreement is not automatic: its own texel → direction map (written from
//! the Vulkan spec's face-selection table), its own exact solid angle (Van Oosterom & Strackee's
//! formula for a triangle, two triangles a texel) and its own real spherical harmonics (the
//! associated Legendre recurrence, Condon–Shortley phase, √2·K·cos/sin(|m|φ)). Only the sun's
//! cone is `sh::light`'s: the GPU evaluates its cone in GLSL, its CPU side is a push constant.
use super::sh_project::SunCone;
use crate::scene::ShWeights;
use crate::sh::light::cone_light;
use crate::sh::ShRgb;
use std::f64::consts::PI;

/// Vulkan's "Cube Map Face Selection", face by face (+X, −X, +Y, −Y, +Z, −Z): the major axis and
/// its sign, and the axes (with signs) that give sc and tc, so that sc/|ma| = u and tc/|ma| = v.
const FACES: [(usize, f64, usize, f64, usize, f64); 6] = [
    (0, 1.0, 2, -1.0, 1, -1.0),  // +X: sc = −z, tc = −y
    (0, -1.0, 2, 1.0, 1, -1.0),  // −X: sc = +z, tc = −y
    (1, 1.0, 0, 1.0, 2, 1.0),    // +Y: sc = +x, tc = +z
    (1, -1.0, 0, 1.0, 2, -1.0),  // −Y: sc = +x, tc = −z
    (2, 1.0, 0, 1.0, 1, -1.0),   // +Z: sc = +x, tc = −y
    (2, -1.0, 0, -1.0, 1, -1.0), // −Z: sc = −x, tc = −y
];

/// The point of face `face`'s plane (|ma| = 1) at face coordinates (u, v) ∈ [−1, 1]².
fn on_face(face: usize, u: f64, v: f64) -> [f64; 3] {
    let (ma, ma_sign, sc, sc_sign, tc, tc_sign) = FACES[face];
    let mut p = [0.0; 3];
    p[ma] = ma_sign;
    p[sc] = sc_sign * u;
    p[tc] = tc_sign * v;
    p
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The solid angle of the spherical triangle over a, b, c (any lengths), by Van Oosterom &
/// Strackee (1983): tan(Ω/2) = |a·(b×c)| / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|). For a
/// texel's corners the triple product is (twice) a planar area and, for faces of n ≥ 2 texels,
/// every term of the denominator is positive, so nothing cancels (at n = 1 opposite corners
/// have a·c < 0; atan2 still gives the angle).
fn triangle_solid_angle(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let bxc = [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]];
    let (la, lb, lc) = (norm(a), norm(b), norm(c));
    let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    2.0 * dot(a, bxc).abs().atan2(den)
}

/// One atlas texel (row-major 6n × n, face f in columns [f·n, (f+1)·n)): its solid angle and the
/// unit direction through its centre.
fn texel(t: usize, n: usize) -> (f64, [f64; 3]) {
    let (row, col) = (t / (6 * n), t % (6 * n));
    let (face, i, j) = (col / n, col % n, row);
    let at = |k: usize| (2 * k) as f64 / n as f64 - 1.0;
    let (u0, u1, v0, v1) = (at(i), at(i + 1), at(j), at(j + 1));
    let corner = |u, v| on_face(face, u, v);
    let omega = triangle_solid_angle(corner(u0, v0), corner(u1, v0), corner(u1, v1))
        + triangle_solid_angle(corner(u0, v0), corner(u1, v1), corner(u0, v1));
    let c = on_face(face, 0.5 * (u0 + u1), 0.5 * (v0 + v1));
    let r = norm(c);
    (omega, c.map(|x| x / r))
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

/// The real spherical harmonics of bands 0 … order − 1 at unit direction d, index l(l+1) + m,
/// polar axis z: K_l^m·P_l^m(z) for m = 0 and √2·K_l^|m|·P_l^|m|(z)·(cos mφ | sin |m|φ) for m > 0 |
/// m < 0, with P_l^m carrying the Condon–Shortley phase (−1)^m and K_l^m =
/// √((2l+1)/(4π)·(l−m)!/(l+m)!).
pub fn real_sh(order: usize, d: [f64; 3]) -> Vec<f64> {
    let [x, y, z] = d;
    let (phi, sin_theta) = (y.atan2(x), (x * x + y * y).sqrt());
    let mut out = vec![0.0; order * order];
    for m in 0..order {
        // P_m^m = (−1)^m (2m − 1)!! sin^m θ, then up in l by the three-term recurrence.
        let double_factorial: f64 = (1..=m).map(|k| (2 * k - 1) as f64).product();
        let mut p = vec![0.0; order];
        p[m] = if m % 2 == 0 { 1.0 } else { -1.0 } * double_factorial * sin_theta.powi(m as i32);
        if m + 1 < order {
            p[m + 1] = z * (2 * m + 1) as f64 * p[m];
        }
        for l in m + 2..order {
            p[l] = (z * (2 * l - 1) as f64 * p[l - 1] - (l + m - 1) as f64 * p[l - 2]) / (l - m) as f64;
        }
        for (l, &plm) in p.iter().enumerate().skip(m) {
            let k = ((2 * l + 1) as f64 / (4.0 * PI) * factorial(l - m) / factorial(l + m)).sqrt();
            let centre = l * (l + 1);
            if m == 0 {
                out[centre] = k * plm;
            } else {
                out[centre + m] = 2f64.sqrt() * k * plm * (m as f64 * phi).cos();
                out[centre - m] = 2f64.sqrt() * k * plm * (m as f64 * phi).sin();
            }
        }
    }
    out
}

/// Ω_t·Y_i(ω_t) of atlas texel `t` of faces of `n` texels, i < order², in the twin's own
/// geometry (what the GPU's table holds for that texel, computed another way).
pub fn texel_weights(order: usize, n: usize, t: usize) -> Vec<f64> {
    let (omega, d) = texel(t, n);
    real_sh(order, d).into_iter().map(|y| omega * y).collect()
}

/// The largest |Y_lm| of band l anywhere: √((2l+1)/(4π)), from the addition theorem.
fn band_sup(l: usize) -> f64 {
    ((2 * l + 1) as f64 / (4.0 * PI)).sqrt()
}

/// Σ_t L_t·Ω_t·Y(ω_t) over a 6n × n atlas, and beside it what the error bound weighs.
struct Projection {
    sum: ShRgb,
    /// Σ_t |L_t·Ω_t·Y_i(ω_t)| per coefficient.
    abs: ShRgb,
    /// Σ_t |L_t| and Σ_t |L_t|·Ω_t.
    radiance: [f64; 3],
    radiance_omega: [f64; 3],
}

fn project(order: usize, n: usize, atlas: &[[f64; 3]]) -> Projection {
    let k = order * order;
    let mut p = Projection { sum: vec![[0.0; 3]; k], abs: vec![[0.0; 3]; k], radiance: [0.0; 3], radiance_omega: [0.0; 3] };
    for (t, l) in atlas.iter().enumerate() {
        let (omega, d) = texel(t, n);
        for (c, y) in real_sh(order, d).iter().enumerate() {
            for ch in 0..3 {
                p.sum[c][ch] += l[ch] * (omega * y);
                p.abs[c][ch] += (l[ch] * (omega * y)).abs();
            }
        }
        for ch in 0..3 {
            p.radiance[ch] += l[ch].abs();
            p.radiance_omega[ch] += l[ch].abs() * omega;
        }
    }
    p
}

/// `c` plus the sun's cone (none: `c` as it is).
pub fn with_sun(order: usize, mut c: ShRgb, sun: Option<&SunCone>) -> ShRgb {
    if let Some(s) = sun {
        for (ci, si) in c.iter_mut().zip(cone_light(order, s.direction, s.half_angle, s.radiance)) {
            for ch in 0..3 {
                ci[ch] += si[ch];
            }
        }
    }
    c
}

/// The f64 twin: the atlas (as the GPU stores it, 6·face × face) projected onto `order` bands,
/// plus the sun's cone.
pub fn sh_project_f64(order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<&SunCone>) -> ShRgb {
    with_sun(order, project(order, face, atlas).sum, sun)
}

/// What the GPU's coefficients may differ from [`sh_project_f64`] of the float16-stored atlas
/// by, per coefficient and channel:
/// - the f32 table (one rounding of each weight, u = 2⁻²⁴), each f32 product (u), and a tree of
///   depth ⌈log2 n⌉ over the products (γ ≈ depth·u; Higham, *Accuracy and Stability*, §4.2),
///   relative to Σ|L·Ω·Y|;
/// - the two f64 tables' disagreement (the GPU's weight against the twin's): each Ω within
///   10 ε₆₄ absolutely (the area element's four atans of at most π/6 and three subtractions
///   cancel, so relatively it can be thousands of ulps; the triangle formula has no
///   cancellation), each Y within 10 ulps of its band's supremum, so |Δ(Ω·Y)| ≤
///   32·ε₆₄·sup|Y_l| with Ω ≤ 4π/6; and the twin's own f64 sum (n·ε₆₄ relative) —
///   both far below f32's and kept for completeness;
/// - the sun cone's f32 evaluation: a few ulps of 2π·∫P_l·Y (≤ 16 operations), relative to its
///   own magnitude.
pub fn tree_error_bound(order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<&SunCone>) -> ShRgb {
    tree_error_bound_with(order, face, atlas, sun, ShWeights::Table)
}

/// The most any f32 `sh_eval_basis` (glsl/include/sh.glsl) can be off at a direction whose
/// components are each within 16u of the unit direction, per basis function and absolutely:
/// each Y_i is C_i·p_i(x, y, z), p_i of degree ≤ 3 whose coefficients' magnitudes sum to
/// S_i ≤ 8, with C_i·S_i ≤ 3 for every i < 16 (the largest: 0.3732·8 for z(5z² − 3)). A
/// component moved by 16u moves a monomial of degree ≤ 3 by ≤ 48u; the ≤ 5 products and sums
/// of the evaluation add γ₅ of S_i; the constant's rounding u: ≤ 64u·C_i·S_i ≤ 192u.
///
/// Where the 16u comes from: the texel centre's (u, v) = (2i + 1)/N − 1 takes a division
/// (Vulkan: 2.5 ULP, ≤ 5u of a quotient < 2) and a subtraction (≤ u); `normalize` is
/// v·inversesqrt(v·v) (a 3-term dot, inversesqrt's 2 ULP ≤ 4u, one product: ≤ 7u relative), and
/// the unit direction moves by at most the (u, v) error (|v| ≥ 1): 6u·√2 + 7u < 16u.
const ANALYTIC_BASIS_ERROR: f64 = 192.0;

/// [`tree_error_bound`] for `weights`: with [`ShWeights::Analytic`] the GPU reads each texel's
/// solid angle (rounded once, as the table is) and evaluates the basis itself, which adds
/// Σ_t |L_t|·Ω_t·`ANALYTIC_BASIS_ERROR`·u per coefficient, and one more product rounding (u of
/// Σ|L·Ω·Y|).
pub fn tree_error_bound_with(order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<&SunCone>, weights: ShWeights) -> ShRgb {
    let k = order * order;
    let texels = 6 * face * face;
    let depth = (texels as f64).log2().ceil() + 1.0;
    let (u, e64) = (f32::EPSILON as f64 / 2.0, f64::EPSILON);
    let Projection { abs, radiance, radiance_omega, .. } = project(order, face, atlas);
    let (extra_u, basis) = match weights {
        ShWeights::Table => (0.0, [0.0; 3]),
        ShWeights::Analytic => (1.0, radiance_omega.map(|r| r * ANALYTIC_BASIS_ERROR * u)),
    };
    let sun_terms = sun.map(|s| cone_light(order, s.direction, s.half_angle, s.radiance)).unwrap_or_else(|| vec![[0.0; 3]; k]);
    (0..k)
        .map(|c| {
            let band = (c as f64).sqrt() as usize;
            std::array::from_fn(|ch| {
                let (a, s) = (abs[c][ch], sun_terms[c][ch].abs());
                (depth + 2.0 + extra_u) * u * (a + s) + basis[ch] + 32.0 * e64 * band_sup(band) * radiance[ch] + texels as f64 * e64 * a + 32.0 * u * s
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_solid_angles_sum_to_four_pi_and_centres_are_unit() {
        for n in [1usize, 3, 16] {
            let total: f64 = (0..6 * n * n).map(|t| texel(t, n).0).sum();
            assert!((total - 4.0 * PI).abs() < 1e-12, "n = {n}: {total}");
            assert!((0..6 * n * n).all(|t| (norm(texel(t, n).1) - 1.0).abs() < 1e-15));
        }
        // One face of one texel is a sixth of the sphere; its centre is the face's axis.
        assert!((texel(0, 1).0 - 4.0 * PI / 6.0).abs() < 1e-15);
        assert_eq!(texel(0, 1).1, [1.0, 0.0, 0.0]);
        assert_eq!(texel(5, 1).1, [0.0, 0.0, -1.0]);
    }

    #[test]
    fn real_harmonics_are_orthonormal_over_the_sphere() {
        // A product of two harmonics of bands ≤ 3 is a polynomial of degree ≤ 6, which 8
        // Gauss–Legendre nodes in z × 16 in φ integrate exactly; what is left is rounding: 128
        // terms, each at most its weight × sup|Y|² ≤ w·7/(4π), summing to ≤ 7 with a few ulps
        // each, so 1e-12 is ~100× the worst case.
        let mut gram = [[0.0f64; 16]; 16];
        for (d, w) in crate::sh::basis::sphere_quadrature(8, 16) {
            let y = real_sh(4, d);
            for a in 0..16 {
                for b in 0..16 {
                    gram[a][b] += w * y[a] * y[b];
                }
            }
        }
        for (a, row) in gram.iter().enumerate() {
            for (b, g) in row.iter().enumerate() {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((g - want).abs() < 1e-12, "⟨Y{a}, Y{b}⟩ = {g}");
            }
        }
    }

    #[test]
    fn the_twin_s_harmonics_equal_the_engine_s_table() {
        // Two writings of one convention (DirectXSH's, conventions.md): the recurrence here and
        // the polynomials of sh::basis. Both are a few operations on values ≤ 1 times a
        // constant ≤ 3, so they agree to a few ulps of 3.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..500 {
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            };
            let v = [next(), next(), next()];
            let r = norm(v);
            if r < 1e-3 {
                continue;
            }
            let d = v.map(|x| x / r);
            let (ours, table) = (real_sh(4, d), crate::sh::basis::eval_basis(4, d));
            for (i, (a, b)) in ours.iter().zip(&table).enumerate() {
                assert!((a - b).abs() < 64.0 * f64::EPSILON, "Y{i}({d:?}): {a} against {b}");
            }
        }
    }

    #[test]
    fn the_twin_s_weights_equal_the_gpu_table_s_to_the_bound_it_claims() {
        // The table the GPU uploads (CubeMapGen's area element, sh::basis) and the twin's
        // (Van Oosterom–Strackee, the recurrence): tree_error_bound counts their difference as
        // at most 32·ε₆₄·sup|Y_l| a weight; a wrong face, texel order or sign is far above it.
        for n in [1usize, 3, 16] {
            let table = crate::sh::cube::projection_lut(n, 4);
            for t in 0..6 * n * n {
                for (c, w) in texel_weights(4, n, t).iter().enumerate() {
                    let bound = 32.0 * f64::EPSILON * band_sup((c as f64).sqrt() as usize);
                    assert!((w - table[t * 16 + c]).abs() <= bound, "n = {n}, texel {t}, c{c}: {w} against the table's {}", table[t * 16 + c]);
                }
            }
        }
    }

    #[test]
    fn the_twin_s_harmonics_have_directx_s_signs() {
        // Condon–Shortley phase, as conventions.md: Y_1^{−1} = −K·y, Y_1^0 = K·z, Y_1^1 = −K·x.
        let k = (3.0 / (4.0 * PI)).sqrt();
        let y = real_sh(2, [0.6, 0.0, 0.8]);
        assert!((y[1]).abs() < 1e-16 && (y[2] - 0.8 * k).abs() < 1e-15 && (y[3] + 0.6 * k).abs() < 1e-15, "{y:?}");
        let y = real_sh(2, [0.0, 1.0, 0.0]);
        assert!((y[1] + k).abs() < 1e-15, "{y:?}");
    }
}
