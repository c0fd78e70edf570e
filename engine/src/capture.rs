//! Headless capture: render N frames of a scene, read the last one back, and write
//! `<scene>.png` (sRGB 8-bit), `<scene>.exr` (linear half) and `stats.json`.
//!
//! Files are written under temporary names and renamed at the end, so a failed capture leaves
//! no partly written output behind.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::frame::{FrameParams, Outputs, Target, LDR_BYTES};
use crate::memory::Buffer;
use crate::renderer::{Renderer, SceneObjects};
use rendergraph::PlanSummary;
use crate::stats::{median, Stats, TransientBytesJson};
use gpu_allocator::MemoryLocation;
use half::f16;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct CaptureRequest {
    /// The output file stem (`<scene>.png`), normally the scene's name.
    pub name: String,
    pub scene: crate::scene::Scene,
    pub out_dir: PathBuf,
    pub frames: u32,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    /// Overrides the time of the last frame (seconds into `shot`); otherwise (frames - 1) / fps.
    pub time: Option<f64>,
    /// The shot the frames start in (0-based).
    pub shot: usize,
    /// Capture the last frame with RenderDoc's in-app API (RenderDoc must be injected).
    pub renderdoc: bool,
    /// Debug views drawn into the capture.
    pub views: crate::frame::Views,
}

impl CaptureRequest {
    /// One frame of `scene` at time 0 of its first shot, named after the scene, written to
    /// the current directory: refine with struct-update syntax.
    pub fn new(scene: crate::scene::Scene, width: u32, height: u32) -> Self {
        CaptureRequest {
            name: scene.name.clone(),
            scene,
            out_dir: PathBuf::from("."),
            frames: 1,
            width,
            height,
            fps: 30.0,
            time: None,
            shot: 0,
            renderdoc: false,
            views: Default::default(),
        }
    }
}

/// The pixels of a captured frame.
pub struct CapturedFrame {
    pub width: u32,
    pub height: u32,
    /// RGBA8, sRGB-encoded.
    pub ldr: Vec<u8>,
    /// RGBA half floats, linear.
    pub hdr: Vec<f16>,
}

impl CapturedFrame {
    pub fn nonfinite_pixels(&self) -> u64 {
        self.hdr.chunks_exact(4).filter(|p| p.iter().any(|c| !c.is_finite())).count() as u64
    }
}

fn io_err(path: &Path) -> impl Fn(String) -> EngineError + '_ {
    move |reason| EngineError::Io { path: path.display().to_string(), reason }
}

/// Renders and reads back; writes nothing to disk.
pub fn render_frames(ctx: &Context, req: &CaptureRequest) -> Result<(CapturedFrame, Stats)> {
    let mut objects = SceneObjects::new(ctx, &req.scene)?;
    let taken = objects.check_views(&req.views).and_then(|_| with_renderer(ctx, req, &mut objects));
    objects.destroy(ctx);
    // Counted once every object is gone: teardown's messages are the capture's too.
    let (frame, taken) = taken?;
    let stats = stats(ctx, req, &frame, taken);
    Ok((frame, stats))
}

/// What a capture measured, kept until the objects are destroyed and the counts are final.
struct Taken {
    times: Vec<Vec<f64>>,
    /// Each frame's pass statistics (empty where the device does not count).
    work: Vec<Vec<rendergraph::executor::PassStatistics>>,
    walls: Vec<f64>,
    names: Vec<String>,
    /// Per live pass: the pipelines it bound, by debug name, and its declared traffic.
    pipelines: Vec<Vec<String>>,
    traffic: Vec<rendergraph::executor::PassTraffic>,
    summary: PlanSummary,
    sh_coefficients: Option<Vec<[f32; 3]>>,
    techniques: std::collections::BTreeMap<String, serde_json::Value>,
}

/// Builds the renderer, captures, and destroys it whatever happened.
fn with_renderer(ctx: &Context, req: &CaptureRequest, objects: &mut SceneObjects) -> Result<(CapturedFrame, Taken)> {
    let mut r = Renderer::new(ctx, objects, Target::Capture, req.views, (req.width, req.height), &mut rendergraph::PlanCache::new())?;
    let taken = Readbacks::new(ctx, req, &r).and_then(|bufs| {
        let taken = capture_into(ctx, req, &mut r, objects, &bufs);
        bufs.destroy(ctx);
        taken
    });
    r.destroy(ctx);
    taken
}

/// The frames, read back.
fn capture_into(ctx: &Context, req: &CaptureRequest, r: &mut Renderer, objects: &mut SceneObjects, bufs: &Readbacks) -> Result<(CapturedFrame, Taken)> {
    if let (Some((id, _)), Some(b)) = (r.outputs.sh_readback, &bufs.sh) {
        r.executor.bind_buffer(id, b.buffer);
    }
    let Ran { times, walls, work } = run_frames(ctx, req, r, objects, &bufs.ldr, &bufs.hdr)?;
    let sh_coefficients = bufs.sh_coefficients()?;
    let frame = CapturedFrame { width: req.width, height: req.height, ldr: bufs.ldr.read_bytes()?, hdr: decode_hdr(&bufs.hdr.read_bytes()?, req.scene.scene_colour) };
    // What the techniques measured in the last frame (capture renders in slot 0).
    let techniques = objects.technique_stats(0)?;
    let names = r.executor.pass_names().to_vec();
    let pipelines = r.executor.pass_pipelines().iter().map(|ps| ps.iter().map(|p| ctx.pipeline_name(*p).unwrap_or_else(|| "(unnamed)".into())).collect()).collect();
    let traffic = r.executor.pass_traffic();
    Ok((frame, Taken { times, work, walls, names, pipelines, traffic, summary: r.summary.clone(), sh_coefficients, techniques }))
}

/// The capture's host-visible readbacks: the LDR and HDR frames, and the SH coefficients when
/// the frame exports them.
struct Readbacks {
    ldr: Buffer,
    hdr: Buffer,
    sh: Option<Buffer>,
}

impl Readbacks {
    fn new(ctx: &Context, req: &CaptureRequest, r: &Renderer) -> Result<Self> {
        let pixels = req.width as u64 * req.height as u64;
        let hdr_bytes = crate::color::bytes(req.scene.scene_colour);
        let sizes = [("ldr_readback", Some(pixels * LDR_BYTES)), ("hdr_readback", Some(pixels * hdr_bytes)), ("sh_readback", r.outputs.sh_readback.map(|(_, size)| size))];
        let mut made: Vec<Option<Buffer>> = Vec::with_capacity(sizes.len());
        for (name, size) in sizes {
            let Some(size) = size else {
                made.push(None);
                continue;
            };
            match Buffer::new(ctx, name, size, ash::vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu) {
                Ok(b) => made.push(Some(b)),
                Err(e) => {
                    made.into_iter().flatten().for_each(|b| b.destroy(ctx));
                    return Err(e);
                }
            }
        }
        let mut it = made.into_iter();
        let (ldr, hdr, sh) = (it.next().flatten(), it.next().flatten(), it.next().flatten());
        Ok(Readbacks { ldr: ldr.expect("always made"), hdr: hdr.expect("always made"), sh })
    }

    /// The SH coefficients as RGB triples (each a vec4 in the buffer).
    fn sh_coefficients(&self) -> Result<Option<Vec<[f32; 3]>>> {
        let f = |c: &[u8]| f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
        self.sh.as_ref().map(|b| b.read_bytes().map(|bytes| bytes.chunks_exact(16).map(|c| [f(&c[0..4]), f(&c[4..8]), f(&c[8..12])]).collect())).transpose()
    }

    fn destroy(self, ctx: &Context) {
        self.ldr.destroy(ctx);
        self.hdr.destroy(ctx);
        if let Some(b) = self.sh {
            b.destroy(ctx);
        }
    }
}

/// The capture's `stats.json`, with the validation counts as they stand now.
fn stats(ctx: &Context, req: &CaptureRequest, frame: &CapturedFrame, t: Taken) -> Stats {
    let counts = ctx.validation_counts();
    let summary = t.summary;
    let (triangles, invocations) = if t.work.is_empty() { (None, None) } else {
        let (tri, inv) = crate::stats::work(&t.names, &t.work);
        (Some(tri), Some(inv))
    };
    Stats {
        triangles,
        invocations,
        scene: req.name.clone(),
        validation_errors: counts.errors,
        validation_warnings: counts.warnings,
        nonfinite_pixels: frame.nonfinite_pixels(),
        passes: summary.passes.clone(),
        culled_passes: summary.culled_passes.clone(),
        barriers: summary.barriers,
        pass_gpu_ms: t.names.iter().cloned().zip(t.times.iter().map(|x| median(x))).collect(),
        pass_pipelines: t.names.iter().cloned().zip(t.pipelines).collect(),
        pass_bytes: t.names.iter().cloned().zip(t.traffic.iter().map(|x| crate::stats::PassBytes { read: x.read_bytes, written: x.written_bytes, colour_attachments: x.colour_attachments })).collect(),
        frame_wall_ms: crate::stats::FrameMs::of(&t.walls),
        pass_gpu_samples: t.names.into_iter().zip(t.times).collect(),
        frame_wall_samples: t.walls,
        transient_bytes: TransientBytesJson { unaliased: summary.transient_bytes.unaliased, aliased: summary.transient_bytes.aliased, peak_live: summary.transient_bytes.peak_live },
        frames: req.frames,
        width: req.width,
        height: req.height,
        device: ctx.device_name.clone(),
        driver: ctx.driver_info(),
        validation: ctx.validation,
        sh_coefficients: t.sh_coefficients,
        techniques: t.techniques,
    }
}

/// What the frames measured: the per-pass GPU times (ms), one vector per live pass; each
/// frame's wall time (ms); each frame's pass statistics (none where the device does not count).
struct Ran {
    times: Vec<Vec<f64>>,
    walls: Vec<f64>,
    work: Vec<Vec<rendergraph::executor::PassStatistics>>,
}

/// Runs every frame.
fn run_frames(ctx: &Context, req: &CaptureRequest, r: &mut Renderer, objects: &mut SceneObjects, ldr: &Buffer, hdr: &Buffer) -> Result<Ran> {
    bind_readbacks(r, &r.outputs.clone(), ldr, hdr);
    let mut rdoc = if req.renderdoc { Some(crate::renderdoc::FrameCapture::connect()?) } else { None };
    let mut times = vec![Vec::with_capacity(req.frames as usize); r.executor.pass_names().len()];
    let mut prev: Option<FrameParams> = None;
    let mut walls = Vec::with_capacity(req.frames as usize);
    let mut work = Vec::new();
    for k in 0..req.frames {
        let last = k + 1 == req.frames;
        let local = match (last, req.time) {
            (true, Some(t)) => t,
            _ => k as f64 / req.fps,
        };
        let time = req.scene.shot_start(req.shot) + local;
        let params = FrameParams::at(&req.scene, time, req.width, req.height, prev.as_ref());
        prev = Some(params);
        let mut rdoc = rdoc.as_mut().filter(|_| last);
        if let Some(rd) = rdoc.as_deref_mut() {
            rd.start();
        }
        let start = std::time::Instant::now();
        ctx.begin_frame(&r.slot)?;
        let state = objects.prepare_frame(&params)?;
        r.record(ctx, &state)?;
        ctx.submit_frame(&r.slot, None, None)?;
        ctx.wait_frame(&r.slot)?;
        walls.push(start.elapsed().as_secs_f64() * 1e3);
        if let Some(rd) = rdoc {
            rd.end();
            log::info!("RenderDoc captures: {:?}", rd.captures());
        }
        let ms = r.executor.read_pass_ms(&ctx.gpu()).map_err(crate::error::exec_err)?;
        for (t, m) in times.iter_mut().zip(ms) {
            t.push(*m);
        }
        if let Some(s) = r.executor.read_pass_statistics(&ctx.gpu()).map_err(crate::error::exec_err)? {
            work.push(s.to_vec());
        }
    }
    Ok(Ran { times, walls, work })
}

/// The scene colour's readback as half floats (a float32 scene colour is rounded: captures
/// write linear half EXRs).
pub fn decode_hdr(bytes: &[u8], colour: crate::scene::SceneColour) -> Vec<f16> {
    match colour {
        crate::scene::SceneColour::Fp16 => bytes.chunks_exact(2).map(|b| f16::from_le_bytes([b[0], b[1]])).collect(),
        crate::scene::SceneColour::Fp32 => bytes.chunks_exact(4).map(|b| f16::from_f32(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))).collect(),
    }
}

fn bind_readbacks(r: &mut Renderer, out: &Outputs, ldr: &Buffer, hdr: &Buffer) {
    if let Some(id) = out.ldr_readback {
        r.executor.bind_buffer(id, ldr.buffer);
    }
    if let Some(id) = out.hdr_readback {
        r.executor.bind_buffer(id, hdr.buffer);
    }
}

/// The paths a capture writes.
pub struct CapturePaths {
    pub png: PathBuf,
    pub exr: PathBuf,
    pub stats: PathBuf,
}

impl CapturePaths {
    pub fn new(dir: &Path, scene: &str) -> Self {
        CapturePaths { png: dir.join(format!("{scene}.png")), exr: dir.join(format!("{scene}.exr")), stats: dir.join("stats.json") }
    }
}

fn tmp(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Writes the PNG: the encode pass already produced sRGB values.
pub fn write_png(path: &Path, frame: &CapturedFrame) -> Result<()> {
    image::save_buffer_with_format(path, &frame.ldr, frame.width, frame.height, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
        .map_err(|e| io_err(path)(e.to_string()))
}

/// Writes the PNG under a temporary name and renames it, so that a failure leaves no partial
/// file behind (the `tonemap` command's one output).
pub fn write_png_atomically(path: &Path, frame: &CapturedFrame) -> Result<()> {
    let partial = tmp(path);
    let written = write_png(&partial, frame).and_then(|_| std::fs::rename(&partial, path).map_err(|e| io_err(path)(e.to_string())));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// Writes the EXR (linear half). Non-finite values, which stats.json counts, are written as 0
/// (NaN) or ±65504 (±Inf) so that no NaN or Inf ever reaches a capture.
pub fn write_exr(path: &Path, frame: &CapturedFrame) -> Result<()> {
    let clean = |v: f16| if v.is_nan() { f16::ZERO } else if v.is_infinite() { if v > f16::ZERO { f16::MAX } else { f16::MIN } } else { v };
    let w = frame.width as usize;
    exr::prelude::write_rgba_file(path, w, frame.height as usize, |x, y| {
        let p = &frame.hdr[(y * w + x) * 4..][..4];
        (clean(p[0]), clean(p[1]), clean(p[2]), clean(p[3]))
    })
    .map_err(|e| io_err(path)(e.to_string()))
}

/// The whole capture: render, tear the context down, then write the three files atomically.
/// The context is consumed so that `stats.json`'s validation counts are the final report's,
/// after `vkDestroyDevice`: messages raised at teardown (objects never freed) count too. With
/// validation on, any message fails the capture before anything is written.
pub fn capture(ctx: Context, req: &CaptureRequest) -> Result<Stats> {
    let rendered = render_frames(&ctx, req);
    let validation = ctx.validation;
    let report = ctx.finish();
    let (frame, mut stats) = rendered?;
    stats.validation_errors = report.counts.errors;
    stats.validation_warnings = report.counts.warnings;
    if validation && report.counts.errors + report.counts.warnings > 0 {
        return Err(EngineError::Validation { errors: report.counts.errors, warnings: report.counts.warnings });
    }
    write_capture(req, &frame, &stats)?;
    Ok(stats)
}

/// Writes `<name>.png`, `<name>.exr` and `stats.json` into the request's directory, each under
/// a temporary name first, so that a failure leaves no partial file behind.
pub fn write_capture(req: &CaptureRequest, frame: &CapturedFrame, stats: &Stats) -> Result<()> {
    std::fs::create_dir_all(&req.out_dir).map_err(|e| io_err(&req.out_dir)(e.to_string()))?;
    let paths = CapturePaths::new(&req.out_dir, &req.name);
    let json = serde_json::to_string_pretty(&stats).map_err(|e| io_err(&paths.stats)(e.to_string()))?;
    let written = (|| {
        write_png(&tmp(&paths.png), frame)?;
        write_exr(&tmp(&paths.exr), frame)?;
        std::fs::write(tmp(&paths.stats), json + "\n").map_err(|e| io_err(&paths.stats)(e.to_string()))?;
        for p in [&paths.png, &paths.exr, &paths.stats] {
            std::fs::rename(tmp(p), p).map_err(|e| io_err(p)(e.to_string()))?;
        }
        Ok(())
    })();
    if written.is_err() {
        for p in [&paths.png, &paths.exr, &paths.stats] {
            let _ = std::fs::remove_file(tmp(p));
        }
    }
    written
}
