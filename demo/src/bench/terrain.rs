//! `whiteout bench`'s terrain and snow rows, on the `terrain` scene: the level-of-detail
//! distance (error against a full-detail render, with the triangles drawn), the main against
//! the background shader (error against all-main), and snow on and off (frame time only).
//! On llvmpipe a draw pass's timestamp does not measure its rasterization (it bins draws and
//! rasterizes later), so the `terrain` times there are indicative only; the README says so.
use super::common::{mean_diff, render_scene, scene_path, Group, Knob, Output, Row, Setup, Timing};
use whiteout_engine::scene::defaults::{TERRAIN_BACKGROUND_DISTANCE, TERRAIN_LOD_DISTANCE};
use whiteout_engine::stats::Stats;
use anyhow::Result;
use whiteout_engine::context::Context;
use whiteout_engine::scene::{Scene, Terrain};
use whiteout_engine::techniques::terrain;

pub(super) const GROUP: Group = Group {
    name: "terrain",
    words: &["terrain", "snow"],
    knobs: &[
        Knob { name: "terrain_lod_distance", technique: "terrain", reference: "none (the full-detail render; no f64 twin of a frame)" },
        Knob { name: "terrain_shader", technique: "terrain", reference: "none (the main shader everywhere; no f64 twin of a frame)" },
        Knob { name: "snow", technique: "snow", reference: "none (time only: snow changes the image by design)" },
    ],
    run: terrain_rows,
};

/// The scene with `edit` applied, rendered (`runs` frames): sRGB pixels and the capture's stats.
fn frame(ctx: &Context, w: u32, h: u32, runs: u32, edit: impl Fn(&mut Scene)) -> Result<(Vec<u8>, Stats)> {
    render_scene(ctx, (w, h), "terrain.toml", runs.max(1), edit)
}

fn terrain_of(s: &mut Scene) -> &mut Terrain {
    s.terrain.as_mut().expect("the terrain scene has [terrain]")
}

fn terrain_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let base = Scene::load(&scene_path("terrain.toml"))?;
    let t = base.terrain.clone().expect("the terrain scene has [terrain]");
    let map = terrain::height_map(&t)?;
    let eye = terrain::lod_eye(&base);
    let time = |s: &Stats| Timing::of_capture(s, &|p| p == "terrain", "the terrain scene");
    // Full detail everywhere: no chunk is farther than this. Each variant renders once; the
    // reference is the last of its list (full detail, the main shader everywhere).
    let full = 1.0e6f32;
    let lods = [15.0f32, 30.0, 60.0, 120.0, full];
    let frames = lods.iter().map(|&d| frame(ctx, w, h, runs, |s| terrain_of(s).lod_distance = d)).collect::<Result<Vec<_>>>()?;
    let reference = &frames[lods.len() - 1].0;
    for (&d, (px, ms)) in lods.iter().zip(&frames) {
        let (near, far) = terrain::triangle_counts(&Terrain { lod_distance: d, ..t.clone() }, &map, eye);
        let value = if d == full { "full".to_string() } else { format!("{d} m") };
        let metric = format!("terrain scene: mean sRGB |Δ| vs full detail ({} triangles)", near + far);
        out.rows.push(Row { knob: "terrain_lod_distance", value, error: mean_diff(px, reference), metric, time: time(ms)?, default: d == TERRAIN_LOD_DISTANCE });
    }
    let shaders = [("all background", 0.0), ("default", TERRAIN_BACKGROUND_DISTANCE), ("all main", full)];
    let frames = shaders.iter().map(|&(_, d)| frame(ctx, w, h, runs, |s| terrain_of(s).background_distance = d)).collect::<Result<Vec<_>>>()?;
    let all_main = &frames[shaders.len() - 1].0;
    for (&(value, d), (px, ms)) in shaders.iter().zip(&frames).rev() {
        let (near, far) = terrain::triangle_counts(&Terrain { background_distance: d, ..t.clone() }, &map, eye);
        let metric = format!("terrain scene: mean sRGB |Δ| vs the main shader everywhere ({near} main + {far} background triangles)");
        out.rows.push(Row { knob: "terrain_shader", value: value.into(), error: mean_diff(px, all_main), metric, time: time(ms)?, default: d == TERRAIN_BACKGROUND_DISTANCE });
    }
    for (value, on) in [("off", false), ("on", true)] {
        let (_, ms) = frame(ctx, w, h, runs, |s| if !on { s.snow = None })?;
        let total = Timing::of_capture(&ms, &|_| true, "the terrain scene")?;
        let metric = "time only: the frame's passes with and without [snow] (snow changes the image by design, so no reference)".to_string();
        // A scene's choice, not a setting with a default.
        out.rows.push(Row { knob: "snow", value: value.into(), error: 0.0, metric, time: total, default: false });
    }
    Ok(out)
}
