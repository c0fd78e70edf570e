//! `whiteout bench`'s SH rows: SH order 2/3/4 × cube face 16…256 through the GPU's
//! `sh_project`, against an f64 projection of the same environment at 1024² per face. Two
//! errors per configuration — the coefficients (relative to c0) and the irradiance they give
//! (relative to the reference's peak) — beside the median GPU time of the projection, and the
//! projection's time as a ratio to a same-run copy of the cube's bytes.
use super::common::{render_scene, require_passes, target_verdict, timed, wall, Group, Knob, Output, Row, Setup, Timing};
use whiteout_engine::scene::defaults::{PRT_FACE_SIZE, PRT_ORDER};
use anyhow::{Context as _, Result};
use whiteout_engine::memory::Image;
use whiteout_engine::context::Context;
use whiteout_engine::sh::cube::{atlas_texel, texel_direction};
use whiteout_engine::sh::window::RingingWindow;
use whiteout_engine::sh::light::disk_radiance;
use whiteout_engine::sh::project::{irradiance, project_fn};
use whiteout_engine::scene::ShWeights;
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas, ShRunner};
use whiteout_engine::techniques::prt::sh_project::{ShProject, SunCone};
use whiteout_engine::techniques::prt::sh_twin::with_sun;

pub(super) const SH_PROJECT: Group = Group {
    name: "sh_project",
    words: &["sh_project", "sh_weights"],
    knobs: &[twin("sh_project_coeffs"), twin("sh_project_irradiance"), twin("sh_weights")],
    run: sh_project_rows,
};
pub(super) const PRT: Group = Group {
    name: "prt",
    words: &["prt"],
    knobs: &[Knob { name: "prt_l1", technique: "prt", reference: "none (band 1 per pixel; no f64 twin of a frame)" }, twin("prt_window")],
    run: prt_rows,
};

const fn twin(name: &'static str) -> Knob {
    Knob { name, technique: "prt", reference: "f64 twin" }
}

const REFERENCE_FACE: usize = 1024;

/// The bench's environment: a sky gradient with a warm horizon band (the painted-down sky of a
/// capture), the sun being added analytically by `sh_project` as in frames.
fn sky(d: [f64; 3]) -> [f64; 3] {
    let up = d[1].max(0.0);
    let band = (-(d[1] * d[1]) / 0.02).exp();
    let ground = if d[1] < 0.0 { 0.15 } else { 0.0 };
    [0.3 + 0.4 * up + 2.0 * band + ground, 0.45 + 0.5 * up + 1.2 * band + ground, 0.9 + 0.6 * up + 0.4 * band + ground]
}

fn sun() -> SunCone {
    let d = [0.4f64, 0.35, -0.85];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let half_angle = 0.267f64.to_radians();
    SunCone { direction: d.map(|v| v / n), half_angle, radiance: disk_radiance([60.0, 55.0, 45.0], half_angle) }
}

/// Unit normals spread over the sphere (a Fibonacci lattice).
fn normals(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            [r * (golden * i as f64).cos(), y, r * (golden * i as f64).sin()]
        })
        .collect()
}

/// The f64 reference, its irradiance over the test normals and their peak.
struct Reference {
    coeffs: Vec<[f64; 3]>,
    dirs: Vec<[f64; 3]>,
    irradiance: Vec<[f64; 3]>,
    peak: f64,
}

impl Reference {
    /// max |c − c_ref| over coefficients and channels, relative to the reference's c0.
    fn coeff_error(&self, coeffs: &[[f64; 3]]) -> f64 {
        let c0 = self.coeffs[0].iter().fold(0.0f64, |m, v| m.max(*v));
        coeffs.iter().zip(&self.coeffs).flat_map(|(g, r)| (0..3).map(move |ch| (g[ch] - r[ch]).abs())).fold(0.0, f64::max) / c0
    }
}

/// The sky plus the sun's cone, projected in f64 to order 4 over `face`² texels a face.
fn projected(face: usize, s: &SunCone) -> Vec<[f64; 3]> {
    with_sun(4, project_fn(4, face, sky), Some(s))
}

/// "/ copy_reference by wall time …" of `sh_project` at (order, face, weights) over `image`.
fn wall_clause(ctx: &Context, (order, face, weights): (usize, u32, ShWeights), image: &Image, s: &SunCone, runs: u32) -> Result<String> {
    let params = whiteout_engine::frame_state::FrameParams::default();
    let held = rendergraph::Access::SampledRead(rendergraph::Stage::Compute);
    let project = ShProject::with_weights(ctx, order, face, weights)?;
    let wall = wall::measure(ctx, image, held, params, runs, &|g, atlas| project.add_passes(g, atlas, Some(*s)));
    project.destroy(ctx);
    Ok(wall?.clause(2.0))
}

fn sh_project_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, stamps_trusted, mut out) = (setup.ctx, setup.runs, setup.stamps_trusted, Output::default());
    let s = sun();
    let coeffs = projected(REFERENCE_FACE, &s);
    let dirs = normals(256);
    let irradiance: Vec<[f64; 3]> = dirs.iter().map(|n| irradiance(&coeffs, *n)).collect();
    let peak = irradiance.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
    let reference = Reference { coeffs, dirs, irradiance, peak };
    for face in [16u32, 32, 64, 128, 256] {
        let n = face as usize;
        let atlas: Vec<[f64; 3]> = (0..6 * n * n).map(|t| { let (f, i, j) = atlas_texel(t, n); sky(texel_direction(f, i, j, n)) }).collect();
        let image = upload_atlas(ctx, face, &stored_atlas(&atlas))?;
        let result = face_rows(ctx, face, &image, &s, &reference, runs, stamps_trusted, &mut out);
        image.destroy(ctx);
        result?;
    }
    Ok(out)
}

/// Orders 2…4 at one face size, projecting the uploaded `image`.
#[allow(clippy::too_many_arguments)]
fn face_rows(ctx: &Context, face: u32, image: &Image, s: &SunCone, reference: &Reference, runs: u32, stamps_trusted: bool, out: &mut Output) -> Result<()> {
    for order in 2..=4usize {
        let mut runner = ShRunner::new(ctx, order, face, Some(*s), true)?;
        let measured = project_runs(ctx, &mut runner, image, runs);
        runner.destroy(ctx);
        let (coeffs, time, copy) = measured?;
        let coeff_err = reference.coeff_error(&coeffs);
        let irr_err = reference
            .dirs
            .iter()
            .zip(&reference.irradiance)
            .flat_map(|(d, r)| { let e = irradiance(&coeffs, *d); (0..3).map(move |ch| (e[ch] - r[ch]).abs()) })
            .fold(0.0, f64::max)
            / reference.peak;
        let value = format!("order {order} × {face}²");
        let default = order == PRT_ORDER && face == PRT_FACE_SIZE;
        if default {
            weights_rows(ctx, face, image, s, reference, (runs, stamps_trusted), (coeff_err, time), out)?;
        }
        out.rows.push(Row { knob: "sh_project_coeffs", value: value.clone(), error: coeff_err, metric: "max |c − c_ref| / c0 vs f64 order 4 at 1024²".into(), time, default });
        out.rows.push(Row { knob: "sh_project_irradiance", value, error: irr_err, metric: "max |E − E_ref| / peak E over 256 normals".into(), time, default });
        if order == 4 {
            // What the face size alone costs: the f64 projection of the unrounded atlas.
            let quad_err = reference.coeff_error(&projected(face as usize, s));
            out.notes.push(format!("{face}²: the f64 projection of the same sky (no float16, no fp32) errs by {quad_err:.3e} of c0; the GPU row's {coeff_err:.3e} adds the float16 atlas and the fp32 sums"));
            let (ms, copy) = (time.gpu_median, copy.gpu_median);
            let ratio = ms / copy.max(1e-9);
            out.notes.push(format!(
                "sh_project (order 4, {face}²) / copy_reference of the cube's bytes = {ms:.3} ms / {copy:.3} ms = {ratio:.2}× on {} (target ≤ 2×: {}){}",
                ctx.device_name,
                target_verdict(ratio <= 2.0, stamps_trusted),
                if ctx.device_name.contains("llvmpipe") && face <= 64 { "; on llvmpipe a dispatch's fixed cost dominates a cube this small" } else { "" }
            ));
            if !stamps_trusted {
                let clause = wall_clause(ctx, (order, face, ShWeights::Table), image, s, runs)?;
                out.notes.push(format!("sh_project (order 4, {face}²) / copy_reference {clause}"));
            }
        }
    }
    Ok(())
}

/// The `sh_weights` knob at the default order and face: the table (`table`: the row just
/// measured) against the analytic basis, same metric; and the analytic path's time against a
/// copy, by wall time where the timestamps do not hold.
#[allow(clippy::too_many_arguments)]
fn weights_rows(ctx: &Context, face: u32, image: &Image, s: &SunCone, reference: &Reference, (runs, stamps_trusted): (u32, bool), table: (f64, Timing), out: &mut Output) -> Result<()> {
    let metric = || format!("max |c − c_ref| / c0 vs f64 order 4 at 1024² (order {PRT_ORDER} × {face}²)");
    out.rows.push(Row { knob: "sh_weights", value: ShWeights::Table.name().into(), error: table.0, metric: metric(), time: table.1, default: true });
    let mut runner = ShRunner::with_weights(ctx, PRT_ORDER, face, ShWeights::Analytic, Some(*s), true)?;
    let measured = project_runs(ctx, &mut runner, image, runs);
    runner.destroy(ctx);
    let (coeffs, time, copy) = measured?;
    let err = reference.coeff_error(&coeffs);
    out.rows.push(Row { knob: "sh_weights", value: ShWeights::Analytic.name().into(), error: err, metric: metric(), time, default: false });
    let ratio = time.gpu_median / copy.gpu_median.max(1e-9);
    out.notes.push(format!(
        "sh_project with analytic weights (order {PRT_ORDER}, {face}²) / copy_reference = {:.3} ms / {:.3} ms = {ratio:.2}× on {} (target ≤ 2×: {})",
        time.gpu_median,
        copy.gpu_median,
        ctx.device_name,
        target_verdict(ratio <= 2.0, stamps_trusted)
    ));
    if !stamps_trusted {
        // Both weights by wall time at this order, so that the two read against each other.
        for weights in [ShWeights::Table, ShWeights::Analytic] {
            let clause = wall_clause(ctx, (PRT_ORDER, face, weights), image, s, runs)?;
            out.notes.push(format!("sh_project with {} weights (order {PRT_ORDER}, {face}²) / copy_reference {clause}", weights.name()));
        }
    }
    Ok(())
}

/// `runs` projections of `image`: the last run's coefficients, the projection's time and the
/// same-run copy's.
fn project_runs(ctx: &Context, runner: &mut ShRunner, image: &Image, runs: u32) -> Result<(Vec<[f64; 3]>, Timing, Timing)> {
    require_passes(runner.pass_names(), &|p| p.starts_with("sh_"), "the SH projection's graph")?;
    require_passes(runner.pass_names(), &|p| p == "copy_reference", "the SH projection's graph")?;
    let (mut project_ms, mut copy_ms, mut walls, mut last) = (Vec::new(), Vec::new(), Vec::new(), None);
    for _ in 0..runs.max(1) {
        let (run, wall) = timed(|| runner.run(ctx, image));
        let run = run?;
        walls.push(wall);
        let names = runner.pass_names();
        project_ms.push(names.iter().zip(&run.pass_ms).filter(|(p, _)| p.starts_with("sh_")).map(|(_, m)| m).sum::<f64>());
        copy_ms.push(names.iter().zip(&run.pass_ms).filter(|(p, _)| *p == "copy_reference").map(|(_, m)| *m).sum::<f64>());
        last = Some(run);
    }
    let last = last.context("no projection ran")?;
    Ok((last.coeffs.iter().map(|c| c.map(|v| v as f64)).collect(), Timing::of(&project_ms, &walls), Timing::of(&copy_ms, &walls)))
}

/// The `prt` scene with its `[prt]` block changed by `edit`, rendered (`runs` frames at `w`×`h`;
/// pass times are the median over them).
fn prt_frame(ctx: &Context, w: u32, h: u32, runs: u32, edit: impl Fn(&mut whiteout_engine::scene::Prt)) -> Result<(Vec<u8>, whiteout_engine::stats::Stats)> {
    render_scene(ctx, (w, h), "prt.toml", runs.max(1), |s| {
        if let Some(p) = s.prt.as_mut() {
            edit(p);
        }
    })
}

/// The most negative value of an order-`order` delta light's radiance series under `window`,
/// relative to its peak (techniques.md §C: −25 % unwindowed at order 4).
fn negative_lobe(order: usize, window: RingingWindow) -> f64 {
    let f = window.factors(order);
    let series = |c: f64| (0..order).map(|l| (2 * l + 1) as f64 / (4.0 * std::f64::consts::PI) * f[l] * whiteout_engine::sh::basis::legendre(l, c)).sum::<f64>();
    let peak = series(1.0);
    (0..4001).map(|k| series(-1.0 + 2.0 * k as f64 / 4000.0)).fold(f64::INFINITY, f64::min).min(0.0).abs() / peak
}

/// Per-vertex vs per-pixel band 1 (with the scene's bump; the per-pixel frame is the
/// reference, its time the `forward` pass that shades the hero), and the ringing window
/// (negative-lobe depth of the scene's order, its time `prt_transfer`, which applies it).
fn prt_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let (pixel, pixel_stats) = prt_frame(ctx, w, h, runs, |p| p.l1_per_pixel = true)?;
    let (vertex, vertex_stats) = prt_frame(ctx, w, h, runs, |p| p.l1_per_pixel = false)?;
    let linf = |a: &[u8], b: &[u8]| a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0) as f64 / 255.0;
    let forward = |s: &whiteout_engine::stats::Stats| Timing::of_capture(s, &|p| p == "forward", "the prt scene");
    let per_pixel_default = whiteout_engine::scene::defaults::PRT_L1_PER_PIXEL;
    let metric = || "prt scene: sRGB L∞ vs band 1 per pixel".to_string();
    out.rows.push(Row { knob: "prt_l1", value: "per-vertex".into(), error: linf(&vertex, &pixel), metric: metric(), time: forward(&vertex_stats)?, default: !per_pixel_default });
    out.rows.push(Row { knob: "prt_l1", value: "per-pixel".into(), error: 0.0, metric: metric(), time: forward(&pixel_stats)?, default: per_pixel_default });
    for window in [RingingWindow::None, RingingWindow::Hann, RingingWindow::Lanczos] {
        let (_, stats) = prt_frame(ctx, w, h, runs, |p| p.window = window)?;
        let order = stats.sh_coefficients.as_ref().map_or(3, |c| (c.len() as f64).sqrt() as usize);
        let ms = Timing::of_capture(&stats, &|p| p == "prt_transfer", "the prt scene")?;
        let value = format!("{window:?} (order {order})").to_lowercase();
        out.rows.push(Row { knob: "prt_window", value, error: negative_lobe(order, window), metric: "delta light: negative lobe / peak (f64; a property of the window, not a measurement)".into(), time: ms, default: window == RingingWindow::default() });
    }
    Ok(out)
}
