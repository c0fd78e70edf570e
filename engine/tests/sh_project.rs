//! `sh_project` on the GPU against its f64 twin, under validation (synchronization validation
//! included): a constant environment, a band-limited one, the fp32 tree sum of a sky with a sun
//! 10⁵ times brighter (against f64, and against the naive fp32 sum), and the analytic sun cone.
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::sh::basis::{coefficient_count, eval_basis};
use whiteout_engine::sh::cube::{atlas_texel, projection_lut, texel_direction};
use whiteout_engine::sh::light::disk_radiance;
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas, ShRunner};
use whiteout_engine::techniques::prt::sh_project::{sh_project_f64, tree_error_bound, SunCone};

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

fn assert_clean(ctx: &Context) {
    let c = ctx.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "validation messages: {:?}", ctx.validation_messages());
}

fn atlas_of(face: usize, f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<[f64; 3]> {
    (0..6 * face * face)
        .map(|t| {
            let (fc, i, j) = atlas_texel(t, face);
            f(texel_direction(fc, i, j, face))
        })
        .collect()
}

/// Projects `atlas` on the GPU (stored as float16) and returns (gpu, f64 twin of the stored
/// atlas, the twin's error bound).
fn project(ctx: &Context, order: usize, face: usize, atlas: &[[f64; 3]], sun: Option<SunCone>) -> (Vec<[f32; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let image = upload_atlas(ctx, face as u32, atlas).unwrap();
    let mut runner = ShRunner::new(ctx, order, face as u32, sun, false).unwrap();
    let run = runner.run(ctx, &image).unwrap();
    runner.destroy(ctx);
    image.destroy(ctx);
    let stored = stored_atlas(atlas);
    let twin = sh_project_f64(order, face, &stored, sun.as_ref());
    let bound = tree_error_bound(order, face, &stored, sun.as_ref());
    (run.coeffs, twin, bound)
}

#[test]
fn constant_environment_gives_c0_only_on_the_gpu() {
    let ctx = ctx();
    // 0.75 and its multiples are exact in float16, so the stored atlas is the constant itself.
    let l = [0.75, 1.5, 3.0];
    let (gpu, _, bound) = project(&ctx, 4, 64, &atlas_of(64, |_| l), None);
    for ch in 0..3 {
        let c0 = (4.0 * std::f64::consts::PI).sqrt() * l[ch];
        let err0 = (gpu[0][ch] as f64 - c0).abs();
        assert!(err0 <= bound[0][ch], "c0 error {err0} > derived bound {}", bound[0][ch]);
        assert!(err0 < 1e-6 * c0, "c0 = {} vs √(4π)·L = {c0}", gpu[0][ch]);
        for (i, c) in gpu.iter().enumerate().skip(1) {
            assert!((c[ch] as f64).abs() < 1e-6 * c0, "c{i} = {} (c0 {c0})", c[ch]);
        }
    }
    assert_clean(&ctx);
}

#[test]
fn band_limited_environment_is_recovered_by_the_gpu_path() {
    let ctx = ctx();
    let (order, face) = (4usize, 32usize);
    let k = coefficient_count(order);
    // Degree ≤ 3, positive everywhere (c0 dominates: |Σ_{i>0} a_i Y_i| ≤ Σ|a_i|·0.75 < c0·Y00).
    let a: Vec<f64> = (0..k).map(|i| if i == 0 { 12.0 } else { 0.4 * (((i * 5) % 7) as f64 - 3.0) / 3.0 }).collect();
    let f = |d: [f64; 3]| {
        let v: f64 = a.iter().zip(eval_basis(order, d)).map(|(a, y)| a * y).sum();
        [v, 0.5 * v, 0.25 * v]
    };
    let atlas = atlas_of(face, f);
    assert!(atlas.iter().all(|p| p[2] > 0.0));
    let (gpu, _, bound) = project(&ctx, order, face, &atlas, None);
    // Tolerance: the quadrature's own error (its Gram matrix's deviation from I times a, in f64),
    // the float16 storage (≤ 2⁻¹¹ relative per texel, weighted by |Ω·Y|), and the fp32 sum bound.
    let lut = projection_lut(face, order);
    let n = 6 * face * face;
    for i in 0..k {
        let mut quad = 0.0;
        let mut storage = 0.0;
        for t in 0..n {
            let (fc, ti, tj) = atlas_texel(t, face);
            let y = eval_basis(order, texel_direction(fc, ti, tj, face));
            let v: f64 = a.iter().zip(&y).map(|(a, y)| a * y).sum();
            quad += lut[t * k + i] * v;
            storage += (lut[t * k + i] * v).abs() * 2f64.powi(-11);
        }
        let quad_err = (quad - a[i]).abs();
        for (ch, scale) in [1.0, 0.5, 0.25].iter().enumerate() {
            let tol = scale * (quad_err + storage) + bound[i][ch];
            let err = (gpu[i][ch] as f64 - scale * a[i]).abs();
            assert!(err <= tol, "c{i}[{ch}] = {} vs {} (tolerance {tol})", gpu[i][ch], scale * a[i]);
        }
    }
    assert_clean(&ctx);
}

/// A sky of 0.2 with a 3-texel-wide sun of 20000 (10⁵×) near +Y.
fn sky_with_sun(face: usize) -> Vec<[f64; 3]> {
    atlas_of(face, |d| if d[1] > 0.9995 { [20000.0, 19000.0, 18000.0] } else { [0.2, 0.25, 0.3 + 0.1 * d[1]] })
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
    assert_clean(&ctx);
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
    assert_clean(&ctx);
}
