//! `whiteout bench`'s particle rows, on the `particles` scene: per-vertex vs per-pixel shadow
//! lookups (error against per-pixel), the min/max target's resolution (against 1024²) and the
//! blur radius (against no blur), each beside its pass's GPU time; the particle count (time
//! only); and `min_max_depth` against a plain depth-only pass of the same sprites.
use whiteout_engine::frame_state::FrameGraph;
use super::common::{mean_diff, pass_samples, render_scene, require_passes, scene_path, Group, Knob, Output, Row, Setup, Timing};
use whiteout_engine::scene::defaults::{MIN_MAX_BLUR_RADIUS, MIN_MAX_SIZE};
use whiteout_engine::stats::Stats;
use anyhow::Result;
use ash::vk;
use whiteout_engine::seam::Bound;
use whiteout_engine::rendergraph::{self, Access, ImageImport};
use whiteout_engine::context::Context;
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Image;
use whiteout_engine::scene::{Particles, Scene, ShadowLookup};
use whiteout_engine::techniques::particles::gpu::{particle_frame, ParticleBuffers};
use whiteout_engine::techniques::particles::min_max::{DepthOnlyReference, MinMaxDepth};
use whiteout_engine::techniques::particles::sim::ParticleSim;

pub(super) const GROUP: Group = Group {
    name: "particles",
    words: &["particle", "min_max"],
    knobs: &[
        Knob { name: "particle_shadow", technique: "particles", reference: "none (per-pixel lookups; no f64 twin of a frame)" },
        Knob { name: "min_max_size", technique: "particles", reference: "none (a 1024² target; no f64 twin of a frame)" },
        Knob { name: "min_max_blur", technique: "particles", reference: "none (no blur; no f64 twin of a frame)" },
        Knob { name: "particle_count", technique: "particles", reference: "none (time only)" },
    ],
    run: particle_rows,
};

/// The scene with its `[particles]` changed, rendered (`runs` frames, at least 3 so the
/// particles have moved): sRGB pixels and the capture's stats.
fn frame(ctx: &Context, w: u32, h: u32, runs: u32, edit: impl Fn(&mut Particles)) -> Result<(Vec<u8>, Stats)> {
    render_scene(ctx, (w, h), "particles.toml", runs.max(3), |s| edit(s.particles.as_mut().expect("the particles scene has [particles]")))
}

/// The time of the passes whose names start with `prefix`; none: an error.
fn ms(s: &Stats, prefix: &str) -> Result<Timing> {
    Timing::of_capture(s, &|k| k.starts_with(prefix), "the particles scene")
}

/// The per-frame GPU time of the `particles` draw alone: the passes named `particles…` less
/// the `particles_…` compute passes before it.
fn draw_only(s: &Stats) -> Result<Timing> {
    let all = pass_samples(s, &|k| k.starts_with("particles"), "the particles scene")?;
    let compute = pass_samples(s, &|k| k.starts_with("particles_"), "the particles scene")?;
    let draw: Vec<f64> = all.iter().zip(&compute).map(|(a, c)| a - c).collect();
    Ok(Timing::of(&draw, &s.frame_wall_samples))
}

fn particle_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let (pixel, tp) = frame(ctx, w, h, runs, |p| p.shadow_lookup = ShadowLookup::Pixel)?;
    let (vertex, tv) = frame(ctx, w, h, runs, |p| p.shadow_lookup = ShadowLookup::Vertex)?;
    let metric = || "particles scene: mean sRGB |Δ| vs per-pixel lookups".to_string();
    let vertex_default = ShadowLookup::default() == ShadowLookup::Vertex;
    out.rows.push(Row { knob: "particle_shadow", value: "per-vertex".into(), error: mean_diff(&vertex, &pixel), metric: metric(), time: draw_only(&tv)?, default: vertex_default });
    out.rows.push(Row { knob: "particle_shadow", value: "per-pixel".into(), error: 0.0, metric: metric(), time: draw_only(&tp)?, default: !vertex_default });
    let (reference, _) = frame(ctx, w, h, runs, |p| p.min_max_size = 1024)?;
    for size in [128u32, 256, 512, 1024] {
        let (f, t) = frame(ctx, w, h, runs, |p| p.min_max_size = size)?;
        out.rows.push(Row { knob: "min_max_size", value: size.to_string(), error: mean_diff(&f, &reference), metric: "particles scene: mean sRGB |Δ| vs a 1024² target".into(), time: ms(&t, "min_max_depth")?, default: size == MIN_MAX_SIZE });
    }
    let (unblurred, _) = frame(ctx, w, h, runs, |p| p.blur_radius = 0)?;
    for radius in [0u32, 1, 2, 4] {
        let (f, t) = frame(ctx, w, h, runs, |p| p.blur_radius = radius)?;
        // Radius 0 has no blur pass (the graph leaves it out): its cost is none, not a miss.
        let time = if radius == 0 { Timing::of(&[0.0], &t.frame_wall_samples) } else { ms(&t, "min_max_blur")? };
        out.rows.push(Row { knob: "min_max_blur", value: radius.to_string(), error: mean_diff(&f, &unblurred), metric: "particles scene: mean sRGB |Δ| vs no blur".into(), time, default: radius == MIN_MAX_BLUR_RADIUS });
    }
    for count in [1_000u32, 10_000, 100_000] {
        let (_, t) = frame(ctx, w, h, runs, |p| scale_counts(p, count))?;
        // Both groups must have run; the time is their per-frame sum.
        ms(&t, "min_max")?;
        let total = Timing::of_capture(&t, &|k| k.starts_with("particles") || k.starts_with("min_max"), "the particles scene")?;
        // A workload, not a setting: no default.
        out.rows.push(Row { knob: "particle_count", value: count.to_string(), error: 0.0, metric: "time only: sim + min/max + keys + sort + draw".into(), time: total, default: false });
    }
    let mut note = min_max_against_depth_only(ctx)?;
    if !setup.stamps_trusted {
        note.push_str(" (timestamps, which do not measure passes on this device: see the timestamp check)");
    }
    out.notes.push(note);
    Ok(out)
}

/// The emitters' counts scaled to `total` particles, in proportion.
fn scale_counts(p: &mut Particles, total: u32) {
    let now = p.total() as f64;
    for e in &mut p.emitters {
        e.count = ((e.count as f64 / now * total as f64).round() as u32).max(1);
    }
}

/// One graph: the simulation, `min_max_depth` (no blur) and the depth-only reference of the
/// same sprites; the ratio of their median times over 5 frames.
fn min_max_against_depth_only(ctx: &Context) -> Result<String> {
    let s = Scene::load(&scene_path("particles.toml"))?;
    let p = s.particles.clone().unwrap();
    let shadow = s.shadow.clone().unwrap();
    let sim = ParticleSim::new(ctx, &p)?;
    let mut buffers = ParticleBuffers::new(ctx, &p)?;
    let mm = MinMaxDepth::new(ctx, p.min_max_size, 0)?;
    let reference = DepthOnlyReference::new(ctx)?;
    let desc = rendergraph::ImageDesc::new_2d(whiteout_engine::techniques::forward::DEPTH_FORMAT, p.min_max_size, p.min_max_size);
    let depth = Image::new(ctx, "depth_only_target", &desc, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)?;
    let mut g = FrameGraph::typed();
    let state = sim.add_pass(&mut g);
    let target = mm.add_passes(&mut g, &state, sim.count, buffers.frame.buffer(0), buffers.emitters.buffer);
    let import = ImageImport { initial: None, final_access: Access::DepthAttachmentWrite, read_only: false };
    let mut d = g.import_image("depth_only_target", desc, import);
    reference.add_pass(&mut g, &state, sim.count, buffers.frame.buffer(0), buffers.emitters.buffer, &mut d);
    g.export_image(&d);
    let mut sink = g.import_image("min_max_sink", rendergraph::ImageDesc::new_2d(vk::Format::R16G16B16A16_SFLOAT, p.min_max_size, p.min_max_size), ImageImport { initial: None, final_access: Access::TransferDst, read_only: false });
    let sink_img = Image::new(ctx, "min_max_sink", &rendergraph::ImageDesc::new_2d(vk::Format::R16G16B16A16_SFLOAT, p.min_max_size, p.min_max_size), vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED)?;
    whiteout_engine::display::add_image_copy(&mut g, "keep_min_max", &target, &mut sink);
    g.export_image(&sink);
    let binds = [
        (state.id(), Bound::Buffer(sim.state.buffer)),
        (d.id(), Bound::Image { image: depth.image, view: depth.view }),
        (sink.id(), Bound::Image { image: sink_img.image, view: sink_img.view }),
    ];
    // Six frames of the simulation; the first (its reset) is not timed.
    let run = whiteout_engine::graph_run::run_graph(ctx, g, &binds, 6, &mut |k| {
        let f = FrameParams { time: k as f64 / 30.0, dt: if k == 0 { 0.0 } else { 1.0 / 30.0 }, reset: k == 0, width: 1, height: 1, ..Default::default() };
        buffers.frame.write(0, &[particle_frame(&shadow, &Default::default(), &p, 1, f.time)])?;
        Ok(f.into())
    });
    depth.destroy(ctx);
    sink_img.destroy(ctx);
    sim.destroy(ctx);
    buffers.destroy(ctx);
    mm.destroy(ctx);
    reference.destroy(ctx);
    let r = run?;
    for pass in ["min_max_depth", "depth_only_reference"] {
        require_passes(&r.names, &|n| n == pass, "the min/max comparison graph")?;
    }
    let (mm_ms, ref_ms) = (r.picked_ms(&|n| n == "min_max_depth"), r.picked_ms(&|n| n == "depth_only_reference"));
    let (mm_ms, ref_ms) = (&mm_ms[1..], &ref_ms[1..]);
    let (a, b) = (whiteout_engine::stats::median(mm_ms), whiteout_engine::stats::median(ref_ms));
    Ok(format!("min_max_depth / depth-only pass of the same {} sprites = {a:.3} ms / {b:.3} ms = {:.2}× on {}", p.total(), a / b.max(1e-9), ctx.device_name))
}
