//! `sh_project` on the GPU against its f64 twin, under validation (synchronization validation
//! included): a constant environment, a band-limited one against its exact coefficients (with a
//! tolerance derived from the cube's geometry, not from the table under test), the fp32 tree sum
//! of a sky with a sun 10⁵ times brighter (against f64, and against the naive fp32 sum), and the
//! analytic sun cone. And, on the CPU, the lookup table itself against the integrals of the basis
//! over the sphere.
//!
//! The cube's geometry (Vulkan's face table, the atlas layout, the exact texel solid angle) is
//! written out again here, so that no tolerance reads the engine's table or its helpers.
mod support;
use std::f64::consts::PI;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::sh::basis::{coefficient_count, eval_basis, MAX_ORDER};
use whiteout_engine::sh::cube::projection_lut;
use whiteout_engine::sh::light::disk_radiance;
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas, ShRunner};
use whiteout_engine::techniques::prt::sh_project::{level_counts, sh_project_f64, tree_error_bound, SunCone};

/// f32's unit roundoff, 2⁻²⁴.
const U32: f64 = f32::EPSILON as f64 / 2.0;
/// f64's machine epsilon, 2⁻⁵² (an upper bound on one rounding or one ulp of a value below 1).
const E64: f64 = f64::EPSILON;

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

// ---------------------------------------------------------------------------------------------
// The cube's geometry, from the Vulkan specification ("Cube Map Face Selection") and the atlas
// layout documented in `sh::cube`.

/// The unit direction through face coordinates (u, v) ∈ [−1, 1]² of face `face` (+X, −X, +Y, −Y,
/// +Z, −Z): the inverse of Vulkan's table, (sc, tc, ma) = (−z, −y, x) on +X, (z, −y, −x) on −X,
/// (x, z, y) on +Y, (x, −z, −y) on −Y, (x, −y, z) on +Z, (−x, −y, −z) on −Z, u = sc/|ma|,
/// v = tc/|ma|.
fn cube_direction(face: usize, u: f64, v: f64) -> [f64; 3] {
    let d = match face {
        0 => [1.0, -v, -u],
        1 => [-1.0, -v, u],
        2 => [u, 1.0, v],
        3 => [u, -1.0, -v],
        4 => [u, -v, 1.0],
        5 => [-u, -v, -1.0],
        _ => unreachable!(),
    };
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    d.map(|c| c / r)
}

/// Atlas texel `t` of the 6n × n atlas (row-major; face f in columns [f·n, (f+1)·n), face row j
/// in atlas row j): (face, column i, row j).
fn texel_of(t: usize, n: usize) -> (usize, usize, usize) {
    let (j, x) = (t / (6 * n), t % (6 * n));
    (x / n, x % n, j)
}

/// The direction through the centre of atlas texel `t`.
fn centre(t: usize, n: usize) -> [f64; 3] {
    let (face, i, j) = texel_of(t, n);
    cube_direction(face, 2.0 * (i as f64 + 0.5) / n as f64 - 1.0, 2.0 * (j as f64 + 0.5) / n as f64 - 1.0)
}

/// The exact solid angle of texel (i, j) of an n × n face: ∫∫ (1 + u² + v²)^(−3/2) du dv over
/// the texel, whose antiderivative is atan(uv / √(1 + u² + v²)).
fn solid_angle(i: usize, j: usize, n: usize) -> f64 {
    let h = 2.0 / n as f64;
    let a = |u: f64, v: f64| (u * v).atan2((1.0 + u * u + v * v).sqrt());
    let (u0, v0) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
    let (u1, v1) = (u0 + h, v0 + h);
    a(u1, v1) - a(u0, v1) - a(u1, v0) + a(u0, v0)
}

// ---------------------------------------------------------------------------------------------
// How far the texel-centre rule Q(g) = Σ_t Ω_t·g(ω_t) (Ω_t the exact solid angle of texel t,
// ω_t the direction through its centre) is from ∫g dΩ, from the geometry alone.
//
// Exactness by symmetry. The texels, their centres and their solid angles are carried onto each
// other by the 48 symmetries of the cube (O_h), so Q(g∘R) = Q(g) for each of them, and Q(g) =
// Q(ḡ) for the group average ḡ. Averaging over O_h leaves no harmonic of degree 1, 2 or 3 (the
// first invariant harmonic is of degree 4, from x⁴ + y⁴ + z⁴), and a constant is integrated
// exactly (Σ Ω_t = 4π), so Q(Y_lm) = ∫Y_lm dΩ = √(4π)·δ_l0 exactly for every l ≤ 3: the rule's
// error on the table's own basis is zero, and whatever the engine's table sums to beyond that is
// rounding (or a bug).
//
// Second-order bound, for the rest. On a face, p = (u, v) ∈ [−1, 1]², ω(p) = F·(u, v, 1)/r with F
// a signed permutation, r = √(1 + ρ²), ρ = |p|, and dΩ = J dp with J = r⁻³. A texel is the square
// Q = c + [−η, η]², η = 1/N, and the rule's error on it is E_Q = ∫_Q (G(p) − G(c))·J(p) dp with
// G = g∘ω. Writing δ = p − c, G(p) − G(c) = ∇G(c)·δ + ½δᵀ∇²G(ξ)δ, and since ∫_Q δ dp = 0 the
// first-order part is ∇G(c)·∫_Q δ (J(p) − J(c)) dp: only the variation of J across the texel
// leaves a first-order term, and it is of the same order as the curvature term. With
// ∫_Q |δ|² dp = 8η⁴/3,
//     |E_Q| ≤ (8η⁴/3)·(max_Q |∇G|·max_Q |∇J| + ½·max_Q ‖∇²G‖·max_Q J).
// The chain rule to the sphere, with ∇_S, ∇²_S the tangential gradient and covariant Hessian:
// ∇G = Dωᵀ∇_S g and ∇²G(s, t) = ∇²_S g(Dω s, Dω t) + ⟨∇_S g, P_T ∂²ω(s, t)⟩. From ∂_a ω = T_a/r
// and P_T ∂_a∂_b ω = −(T_a p_b + T_b p_a)/r³ (T_a the tangential part of the face's a-th axis,
// |T_a| ≤ 1): ‖Dω‖ ≤ 1/r, |P_T ∂²ω(s, t)| ≤ 2ρ|s||t|/r³; and |∇J| = 3ρ/r⁵. So with
// A ≥ max |∇_S g| and B ≥ max ‖∇²_S g‖ on the sphere,
//     |E_Q| ≤ (8η⁴/3)·(A·4ρ/r⁶ + B/(2r⁵)),  ρ at Q's farthest point, r at its nearest,
// and the sphere's error is at most A·S_A + B·S_B, S_A and S_B summing those factors over the 6N²
// texels (`centre_rule_constants`): 11.5/N² to 13.3/N² and 3.0/N² to 3.2/N² for N = 256 down to
// 32. A bound of first order (|g(ω) − g(ω_t)| ≤ A × the texel's angular radius) would only be
// O(1/N), about 0.4·A at N = 32: no use.
//
// A and B come from the known coefficients (`sup_bounds`): per band l, Cauchy–Schwarz with the
// addition theorem Σ_m Y_lm² = (2l+1)/(4π) gives |h_l| ≤ |c_l|·√((2l+1)/(4π)); on a great circle a
// harmonic of degree l is a trigonometric polynomial of degree l, so by Bernstein's inequality its
// first and second derivatives along the circle, which are |∇_S h·t| and ∇²_S h(t, t), are at most
// l and l² times its maximum. Products by the Leibniz rule (`product_bounds`).

/// (S_A, S_B) for faces of `n` texels: |Q(g) − ∫g dΩ| ≤ A·S_A + B·S_B.
fn centre_rule_constants(n: usize) -> (f64, f64) {
    let h = 2.0 / n as f64;
    let (mut sa, mut sb) = (0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            let (u0, v0) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
            let (u1, v1) = (u0 + h, v0 + h);
            let far = |a: f64, b: f64| (a * a).max(b * b);
            let near = |a: f64, b: f64| if a <= 0.0 && b >= 0.0 { 0.0 } else { (a * a).min(b * b) };
            let rho = (far(u0, u1) + far(v0, v1)).sqrt();
            let r = (1.0 + near(u0, u1) + near(v0, v1)).sqrt();
            sa += 4.0 * rho / r.powi(6);
            sb += 0.5 / r.powi(5);
        }
    }
    // 6 faces, each texel weighted by 8η⁴/3; a few roundings of margin on the f64 sum.
    let w = 6.0 * 8.0 / (3.0 * (n as f64).powi(4)) * (1.0 + 1e-9);
    (sa * w, sb * w)
}

/// √((2l+1)/(4π)): the largest |Y_lm| can be, for any m (addition theorem).
fn band_sup(l: usize) -> f64 {
    ((2 * l + 1) as f64 / (4.0 * PI)).sqrt()
}

fn band_of(i: usize) -> usize {
    (0..).find(|l| (l + 1) * (l + 1) > i).unwrap()
}

/// [‖h‖, ‖∇_S h‖, ‖∇²_S h‖] bounds on the unit sphere for h = Σ c_i Y_i (see above).
fn sup_bounds(c: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    let mut l = 0;
    while l * l < c.len() {
        let norm = c[l * l..((l + 1) * (l + 1)).min(c.len())].iter().map(|x| x * x).sum::<f64>().sqrt();
        let s = norm * band_sup(l);
        out[0] += s;
        out[1] += l as f64 * s;
        out[2] += (l * l) as f64 * s;
        l += 1;
    }
    out
}

/// The bounds of a product, by the Leibniz rule: ∇(fg) = f∇g + g∇f and ∇²(fg) = f∇²g + 2∇f⊙∇g
/// + g∇²f.
fn product_bounds(f: [f64; 3], g: [f64; 3]) -> [f64; 3] {
    [f[0] * g[0], f[0] * g[1] + f[1] * g[0], f[0] * g[2] + 2.0 * f[1] * g[1] + f[2] * g[0]]
}

/// The bounds of basis function i alone.
fn basis_bounds(i: usize) -> [f64; 3] {
    let mut e = vec![0.0; i + 1];
    e[i] = 1.0;
    sup_bounds(&e)
}

// ---------------------------------------------------------------------------------------------

fn atlas_of(face: usize, f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<[f64; 3]> {
    (0..6 * face * face).map(|t| f(centre(t, face))).collect()
}

/// Projects `atlas` on the GPU (stored as float16) and returns its coefficients.
fn gpu_project(ctx: &Context, order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<SunCone>) -> Vec<[f32; 3]> {
    let image = upload_atlas(ctx, face as u32, atlas).unwrap();
    let mut runner = ShRunner::new(ctx, order, face as u32, sun, false).unwrap();
    let run = runner.run(ctx, &image).unwrap();
    runner.destroy(ctx);
    image.destroy(ctx);
    run.coeffs
}

/// Projects `atlas` on the GPU and returns (gpu, f64 twin of the stored atlas, the fp32 sum's
/// error bound against that twin).
fn project(ctx: &Context, order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<SunCone>) -> (Vec<[f32; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let gpu = gpu_project(ctx, order, face, atlas, sun);
    let stored = stored_atlas(atlas);
    let twin = sh_project_f64(order, face, &stored, sun.as_ref());
    let bound = tree_error_bound(order, face, &stored, sun.as_ref());
    (gpu, twin, bound)
}

#[test]
fn constant_environment_gives_c0_only_on_the_gpu() {
    let ctx = ctx();
    // 0.75 and its multiples are exact in float16, so the stored atlas is the constant itself.
    let l = [0.75, 1.5, 3.0];
    let (gpu, _, bound) = project(&ctx, 4, 64, &atlas_of(64, |_| l), None);
    for ch in 0..3 {
        let c0 = (4.0 * PI).sqrt() * l[ch];
        let err0 = (gpu[0][ch] as f64 - c0).abs();
        assert!(err0 <= bound[0][ch], "c0 error {err0} > derived bound {}", bound[0][ch]);
        assert!(err0 < 1e-6 * c0, "c0 = {} vs √(4π)·L = {c0}", gpu[0][ch]);
        for (i, c) in gpu.iter().enumerate().skip(1) {
            assert!((c[ch] as f64).abs() < 1e-6 * c0, "c{i} = {} (c0 {c0})", c[ch]);
        }
    }
    support::finish_clean(ctx);
}

#[test]
fn band_limited_environment_is_recovered_by_the_gpu_path() {
    let ctx = ctx();
    let (order, face) = (4usize, 128usize);
    let k = coefficient_count(order);
    // Degree ≤ 3, positive everywhere (c0 dominates: |Σ_{i>0} a_i Y_i| ≤ Σ|a_i|·0.75 < c0·Y00).
    let a: Vec<f64> = (0..k).map(|i| if i == 0 { 12.0 } else { 0.4 * (((i * 5) % 7) as f64 - 3.0) / 3.0 }).collect();
    let f = |d: [f64; 3]| {
        let v: f64 = a.iter().zip(eval_basis(order, d)).map(|(a, y)| a * y).sum();
        [v, 0.5 * v, 0.25 * v]
    };
    let atlas = atlas_of(face, f);
    assert!(atlas.iter().all(|p| p[2] > 0.0));
    let gpu = gpu_project(&ctx, order, face, &atlas, None);
    // The GPU computes Σ_t w̃_t,i·s_t with s_t the float16-stored texel and w̃ the f32 table;
    // with f the environment, a_i = ∫f·Y_i, and every quantity below from the geometry:
    //  - quadrature: Q(f·Y_i) − a_i. The constant part a_0·Y00 contributes a_0·Y00·(Q(Y_i) −
    //    ∫Y_i) = 0 (exact by symmetry, above), so only f' = f − a_0·Y00 counts: the second-order
    //    bound with A, B those of f'·Y_i;
    //  - storage: |Σ_t w_t (s_t − f(ω_t))| ≤ max|Y_i|·Σ_t Ω_t |s_t − f(ω_t)|, the rounding known
    //    texel by texel, Ω_t the exact solid angle. For c0 the weights are Ω_t·Y00, geometry
    //    alone, so its shift Y00·Σ_t Ω_t (s_t − f(ω_t)) is added to the reference instead (left:
    //    that f64 sum's own rounding, ≤ nε of Σ Ω|s − f|);
    //  - the fp32 arithmetic: the table's rounding, the product's, and at most 8 additions per
    //    tree level (a level sums 256 = 2⁸ items pairwise, sh_tree.glsl) on each term's way, so
    //    ≤ γ_k·Σ_t |w_t s_t| with k = 8·levels + 3 (one more for |w̃| ≤ (1 + u)|w|) and
    //    Σ_t |w_t s_t| ≤ max|Y_i|·Σ_t Ω_t|s_t| (Higham, Accuracy and Stability, §4.2);
    //  - the table's own f64 evaluation, ≤ 9ε per entry (4 atan2 below π/4 and 3 subtractions in
    //    Ω, the basis's few operations) times max|Y_i|.
    let n = 6 * face * face;
    let (s_a, s_b) = centre_rule_constants(face);
    let mut varying = a.clone();
    varying[0] = 0.0;
    let fb = sup_bounds(&varying);
    let omega: Vec<f64> = (0..n).map(|t| { let (_, i, j) = texel_of(t, face); solid_angle(i, j, face) }).collect();
    let stored: Vec<[f64; 3]> = atlas.iter().map(|p| p.map(|v| half::f16::from_f64(v).to_f64())).collect();
    let depth = (8 * level_counts(face as u32).len() + 3) as f64;
    let gamma = depth * U32 / (1.0 - depth * U32);
    let mut worst = (0.0f64, 0usize, 0usize, 0.0f64, 0.0f64);
    for (ch, scale) in [1.0, 0.5, 0.25].into_iter().enumerate() {
        let storage: f64 = (0..n).map(|t| omega[t] * (stored[t][ch] - atlas[t][ch]).abs()).sum::<f64>() * (1.0 + 1e-9);
        let c0_shift: f64 = basis_bounds(0)[0] * (0..n).map(|t| omega[t] * (stored[t][ch] - atlas[t][ch])).sum::<f64>();
        let magnitude: f64 = (0..n).map(|t| omega[t] * stored[t][ch].abs()).sum::<f64>() * (1.0 + 1e-9);
        let largest = stored.iter().map(|p| p[ch].abs()).fold(0.0, f64::max);
        for i in 0..k {
            let yb = basis_bounds(i);
            let g = product_bounds(fb, yb);
            let quad = scale * (g[1] * s_a + g[2] * s_b);
            let (want, storage) = if i == 0 { (scale * a[0] + c0_shift, 2.0 * n as f64 * E64 * storage) } else { (scale * a[i], storage) };
            let tol = quad + yb[0] * (storage + gamma * magnitude + 9.0 * E64 * n as f64 * largest);
            let err = (gpu[i][ch] as f64 - want).abs();
            assert!(err <= tol, "c{i}[{ch}] = {} vs {want} (error {err:e}, derived tolerance {tol:e}: quadrature {quad:e})", gpu[i][ch]);
            if err / tol > worst.0 {
                worst = (err / tol, i, ch, err, tol);
            }
        }
    }
    eprintln!("worst error / tolerance: {:.3} at c{}[{}] ({:e} of {:e})", worst.0, worst.1, worst.2, worst.3, worst.4);
    support::finish_clean(ctx);
}

/// A sky of about 0.2 with a 3-texel-wide sun of 20000 (10⁵×) near +Y. The sky varies along
/// every axis and the sun sits off the axis, so that no reflection of the cube maps the
/// environment onto itself: a texel given the wrong direction or solid angle by the GPU's table
/// or by the twin shows.
fn sky_with_sun(face: usize) -> Vec<[f64; 3]> {
    let s = [0.02f64, 0.9997, 0.015];
    let r = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    atlas_of(face, |d| {
        if (d[0] * s[0] + d[1] * s[1] + d[2] * s[2]) / r > 0.9995 {
            [20000.0, 19000.0, 18000.0]
        } else {
            [0.2 + 0.05 * d[0], 0.25 + 0.04 * d[2], 0.3 + 0.1 * d[1] + 0.03 * d[0] * d[2]]
        }
    })
}

#[test]
fn sh_projection_tree_sum_matches_f64() {
    let ctx = ctx();
    let (order, face) = (4usize, 64usize);
    let atlas = sky_with_sun(face);
    let (gpu, twin, bound) = project(&ctx, order, face, &atlas, None);
    let k = coefficient_count(order);
    // The naive fp32 sum of the same fp32 products, texel after texel.
    let stored = stored_atlas(&atlas);
    let lut: Vec<f32> = projection_lut(face, order).iter().map(|&w| w as f32).collect();
    let mut naive = vec![[0f32; 3]; k];
    for (t, p) in stored.iter().enumerate() {
        for c in 0..k {
            for ch in 0..3 {
                naive[c][ch] += p[ch] as f32 * lut[t * k + c];
            }
        }
    }
    let (mut tree_err, mut naive_err) = (0f64, 0f64);
    for c in 0..k {
        for ch in 0..3 {
            let e = (gpu[c][ch] as f64 - twin[c][ch]).abs();
            assert!(e <= bound[c][ch], "c{c}[{ch}]: error {e} > bound {}", bound[c][ch]);
            tree_err = tree_err.max(e / twin[0][ch]);
            naive_err = naive_err.max((naive[c][ch] as f64 - twin[c][ch]).abs() / twin[0][ch]);
        }
    }
    // techniques.md §C: naive fp32 ~1e-5 of c0, pairwise ~2e-7.
    eprintln!("relative to c0: tree {tree_err:e}, naive fp32 {naive_err:e}");
    assert!(tree_err * 4.0 < naive_err, "tree error {tree_err:e} is not measurably below the naive sum's {naive_err:e}");
    support::finish_clean(ctx);
}

#[test]
fn sun_cone_is_added_analytically_on_the_gpu() {
    let ctx = ctx();
    let (order, face) = (4usize, 16usize);
    let d = [0.3f64, 0.9, -0.2];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let half_angle = 0.267f64.to_radians();
    let sun = SunCone { direction: d.map(|v| v / n), half_angle, radiance: disk_radiance([80.0, 70.0, 60.0], half_angle) };
    let atlas = atlas_of(face, |_| [0.0; 3]);
    let (gpu, twin, bound) = project(&ctx, order, face, &atlas, Some(sun));
    for c in 0..coefficient_count(order) {
        for ch in 0..3 {
            let e = (gpu[c][ch] as f64 - twin[c][ch]).abs();
            assert!(e <= bound[c][ch], "c{c}[{ch}] = {} vs {} (bound {})", gpu[c][ch], twin[c][ch], bound[c][ch]);
        }
    }
    // The cone's c0 is 2π·L·(1 − cosα)·Y00 = E/(π sin²α)·2π(1−cosα)·Y00 ≈ E·Y00·(1 + α²/4).
    assert!((twin[0][0] / (80.0 * 0.282094791773878143) - 1.0).abs() < 1e-4);
    support::finish_clean(ctx);
}

// ---------------------------------------------------------------------------------------------
// The lookup table on the CPU (what `ShProject::new` uploads: `projection_lut` rounded to f32),
// against the integrals of the basis. Entry (t, i) should be Ω_t·Y_i(ω_t).

/// The table as the GPU gets it.
fn lut_f32(n: usize, order: usize) -> Vec<f32> {
    let lut: Vec<f32> = projection_lut(n, order).iter().map(|&w| w as f32).collect();
    assert_eq!(lut.len(), 6 * n * n * coefficient_count(order), "n = {n}: table size");
    lut
}

/// The rounding part of the tolerance of Σ_t w̃_t,i·h_t, where |h_t| ≤ h_max is computed by the
/// test with absolute error ≤ h_err and Σ_t |w_t,i·h_t| ≤ weight (exact w = Ω·Y_i; weight = 4π·
/// max|Y_i|·h_max in general): the f32 rounding of each entry (≤ u·|w|), the table's f64
/// evaluation (≤ 9ε per entry, see the GPU test), h's error, the product's rounding and the
/// recursive f64 sum over the n texels (≤ (n − 1)ε of the sum of magnitudes).
fn rounding_tolerance(n: usize, y_max: f64, h_max: f64, h_err: f64, weight: f64) -> f64 {
    let n = n as f64;
    (1.0 + 1e-6) * (weight * (U32 + (n + 1.0) * E64) + 9.0 * E64 * n * h_max + 4.0 * PI * y_max * h_err)
}

#[test]
fn projection_lut_sums_to_the_integral_of_each_basis_function() {
    // Σ_t w_t,i = Q(Y_i) = ∫Y_i dΩ = √(4π)·δ_i0 exactly (symmetry, above): what is left is
    // rounding, at most u·Σ|w| ≤ u·4π·max|Y_i| for the f32 table, ≈ 1e-7.
    let order = MAX_ORDER;
    let k = coefficient_count(order);
    for n in [1, 16, 64, 256] {
        let lut = lut_f32(n, order);
        let texels = 6 * n * n;
        let mut worst = 0.0f64;
        for i in 0..k {
            let sum: f64 = (0..texels).map(|t| lut[t * k + i] as f64).sum();
            let want = if i == 0 { (4.0 * PI).sqrt() } else { 0.0 };
            let y = band_sup(band_of(i));
            let tol = rounding_tolerance(texels, y, 1.0, 0.0, 4.0 * PI * y);
            let err = (sum - want).abs();
            assert!(err <= tol, "n = {n}: Σ_t LUT[t][{i}] = {sum:e}, ∫Y_{i} dΩ = {want} (error {err:e} > derived tolerance {tol:e})");
            worst = worst.max(err / tol);
        }
        eprintln!("n = {n}: worst |Σ LUT − ∫Y| / tolerance = {worst:.3e}");
    }
}

#[test]
fn projection_lut_integrates_the_square_of_each_basis_function() {
    // Σ_t w_t,i·Y_i(ω_t) = Q(Y_i²) against ∫Y_i² dΩ = 1, with Y_i at the centres of Vulkan's
    // texels computed here (so a table built for other directions, or with other constants,
    // fails):
    //  - per band, Σ_m Y_lm² = (2l+1)/(4π) is constant, which the rule integrates exactly:
    //    Σ_m Q(Y_lm²) = 2l + 1 up to rounding;
    //  - per coefficient, Q(Y_i²) − 1 is within the second-order bound, Y_i² being of degree 2l
    //    with A = 2l·s², B = 4l²·s² (s = max|Y_i|).
    let order = MAX_ORDER;
    let k = coefficient_count(order);
    for n in [64, 256] {
        let lut = lut_f32(n, order);
        let texels = 6 * n * n;
        let mut gram = vec![0.0f64; k];
        for t in 0..texels {
            let y = eval_basis(order, centre(t, n));
            for i in 0..k {
                gram[i] += lut[t * k + i] as f64 * y[i];
            }
        }
        let (s_a, s_b) = centre_rule_constants(n);
        let (mut worst_band, mut worst_quad, mut largest) = (0.0f64, 0.0f64, 0.0f64);
        for l in 0..order {
            let s = band_sup(l);
            // Y's error: the centre's direction (≤ 4ε a component) through |∇Y| ≤ l·s ≤ 3s, and
            // its own few operations (≤ 8ε·s).
            let y_err = 32.0 * E64 * s;
            let count = 2 * l + 1;
            let band: f64 = gram[l * l..(l + 1) * (l + 1)].iter().sum();
            // Σ_m Σ_t |w_t,m·Y_m| = Σ_t Ω_t·(2l+1)/(4π) = 2l + 1.
            let tol = count as f64 * rounding_tolerance(texels, s, s, y_err, 1.0);
            let err = (band - count as f64).abs();
            assert!(err <= tol, "n = {n}: band {l}: Σ_m Σ_t LUT·Y_lm = {band} vs {count} (error {err:e} > derived tolerance {tol:e})");
            worst_band = worst_band.max(err / tol);
            for (i, g) in gram.iter().enumerate().take((l + 1) * (l + 1)).skip(l * l) {
                let quad = 2.0 * l as f64 * s * s * s_a + 4.0 * (l * l) as f64 * s * s * s_b;
                let tol = quad + rounding_tolerance(texels, s, s, y_err, 4.0 * PI * s * s);
                let err = (g - 1.0).abs();
                assert!(err <= tol, "n = {n}: Σ_t LUT[t][{i}]·Y_{i}(ω_t) = {g} vs ∫Y_{i}² = 1 (error {err:e} > derived tolerance {tol:e})");
                worst_quad = worst_quad.max(err / tol);
                largest = largest.max(err);
            }
        }
        eprintln!("n = {n}: band sums, worst error / tolerance {worst_band:.3e}; Q(Y_i²) − 1 up to {largest:.3e}, worst error / tolerance {worst_quad:.3e}");
    }
}

/// `[prt] sh_weights = "analytic"`: a table of solid angles per face texel and the basis in the
/// shader, on the sky of the tree-sum test (every axis varies, so a wrong face or texel order
/// shows), within the bound that adds the f32 basis evaluation (`tree_error_bound_with`).
#[test]
fn analytic_weights_match_the_f64_twin_within_their_bound() {
    use whiteout_engine::scene::ShWeights;
    use whiteout_engine::techniques::prt::sh_project::tree_error_bound_with;
    let ctx = ctx();
    let (order, face) = (4usize, 64usize);
    let atlas = sky_with_sun(face);
    let image = upload_atlas(&ctx, face as u32, &atlas).unwrap();
    let mut runner = ShRunner::with_weights(&ctx, order, face as u32, ShWeights::Analytic, None, false).unwrap();
    let run = runner.run(&ctx, &image).unwrap();
    runner.destroy(&ctx);
    image.destroy(&ctx);
    let stored = stored_atlas(&atlas);
    let twin = sh_project_f64(order, face, &stored, None);
    let bound = tree_error_bound_with(order, face, &stored, None, ShWeights::Analytic);
    let table_bound = tree_error_bound(order, face, &stored, None);
    let mut worst = 0.0f64;
    for c in 0..coefficient_count(order) {
        for ch in 0..3 {
            let e = (run.coeffs[c][ch] as f64 - twin[c][ch]).abs();
            assert!(e <= bound[c][ch], "c{c}[{ch}]: error {e} > bound {}", bound[c][ch]);
            assert!(bound[c][ch] > table_bound[c][ch], "the analytic bound adds to the table's");
            worst = worst.max(e / twin[0][ch]);
        }
    }
    eprintln!("analytic weights: worst error {worst:e} of c0");
    support::finish_clean(ctx);
}
