//! `whiteout bench`'s ice rows, on the `ice` scene: reflection rays per pixel (4 … 32) against
//! a 1024-ray render (mean sRGB |Δ| of the frame: the hit fraction's error as it shows), with
//! the `ice` pass's time. On llvmpipe a draw pass's timestamp does not measure its
//! rasterization, so the times there are indicative only.
use crate::bench::{pass_ms, Row};
use anyhow::Result;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::Context;
use whiteout_engine::scene::Scene;

fn frame(ctx: &Context, w: u32, h: u32, runs: u32, rays: u32) -> Result<(Vec<u8>, f64)> {
    let mut s = Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/ice.toml"))?;
    s.ice.as_mut().expect("the ice scene has [ice]").rays = rays;
    let (f, stats) = render_frames(ctx, &CaptureRequest { frames: runs.max(1), ..CaptureRequest::new(s, w, h) })?;
    Ok((f.ldr, pass_ms(&stats.pass_gpu_ms, &|p| p == "ice", "the ice scene")?))
}

pub(crate) fn ice_rows(ctx: &Context, w: u32, h: u32, runs: u32, rows: &mut Vec<Row>) -> Result<()> {
    let (reference, _) = frame(ctx, w, h, runs, 1024)?;
    for rays in [4u32, 8, 12, 16, 32] {
        let (px, ms) = frame(ctx, w, h, runs, rays)?;
        let err = px.iter().zip(&reference).map(|(a, b)| a.abs_diff(*b) as f64).sum::<f64>() / px.len().max(1) as f64 / 255.0;
        rows.push(Row { knob: "ice_rays", value: rays.to_string(), error: err, metric: "ice scene: mean sRGB |Δ| vs a 1024-ray render".into(), ms });
    }
    Ok(())
}
