//! `whiteout bench`'s materials rows: the `materials` scene with its textures sampled through
//! their mip chains at LOD biases −1, 0 (default), +1 and +2, and without mipmaps (level 0
//! only): NVIDIA FLIP's mean against a reference supersampled 2 × 2 (the frame rendered at
//! twice the size with the default filtering, box-filtered down in linear light), beside the
//! `forward` pass's time. On llvmpipe a draw pass's timestamps do not measure its
//! rasterization (it bins draws and rasterizes later), so those times are indicative only.
use super::common::{render_scene, rgb, Group, Knob, Output, Row, Setup, Timing};
use anyhow::Result;
use whiteout_engine::context::Context;
use whiteout_engine::scene::TextureFiltering;
use whiteout_engine::stats::Stats;

pub(super) const GROUP: Group = Group {
    name: "materials",
    words: &["materials", "texture_lod"],
    knobs: &[Knob { name: "texture_lod", technique: "materials", reference: "none (a 2×2-supersampled render; no f64 twin of a frame)" }],
    run: materials_rows,
};

/// The materials scene with its textures filtered by `f`, rendered `runs` frames at `size`.
fn frame(ctx: &Context, size: (u32, u32), runs: u32, f: TextureFiltering) -> Result<(Vec<u8>, Stats)> {
    render_scene(ctx, size, "materials.toml", runs.max(1), |s| s.texture_filtering = f)
}

fn decode(v: u8) -> f64 {
    whiteout_engine::color::srgb_to_linear_f64(v as f64 / 255.0)
}

fn encode(v: f64) -> u8 {
    let s = if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// A `2w × 2h` RGBA8 sRGB frame box-filtered to `w × h` in linear light.
fn downsample(big: &[u8], w: u32, h: u32) -> Vec<u8> {
    let (w, h) = (w as usize, h as usize);
    let mut out = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            for c in 0..4 {
                let at = |dx: usize, dy: usize| big[((2 * y + dy) * 2 * w + 2 * x + dx) * 4 + c];
                if c == 3 {
                    out.push(at(0, 0));
                    continue;
                }
                out.push(encode((decode(at(0, 0)) + decode(at(1, 0)) + decode(at(0, 1)) + decode(at(1, 1))) / 4.0));
            }
        }
    }
    out
}

fn materials_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let (big, _) = frame(ctx, (2 * w, 2 * h), runs, TextureFiltering::default())?;
    let reference = rgb(&downsample(&big, w, h), w, h);
    let variants = [("no mips", TextureFiltering { mipmaps: false, lod_bias: 0.0 }), ("bias -1", TextureFiltering { lod_bias: -1.0, mipmaps: true }), ("bias 0", TextureFiltering::default()), ("bias +1", TextureFiltering { lod_bias: 1.0, mipmaps: true }), ("bias +2", TextureFiltering { lod_bias: 2.0, mipmaps: true })];
    for (value, f) in variants {
        let (px, stats) = frame(ctx, (w, h), runs, f)?;
        let (flip, _) = whiteout_ci::flip(&reference, &rgb(&px, w, h)).map_err(anyhow::Error::msg)?;
        let ms = Timing::of_capture(&stats, &|p| p == "forward", "the materials scene")?;
        let metric = "materials scene: FLIP mean vs a 2×2-supersampled render (default filtering)".to_string();
        out.rows.push(Row { knob: "texture_lod", value: value.into(), error: flip.mean as f64, metric, time: ms, default: f == TextureFiltering::default() });
    }
    Ok(out)
}
