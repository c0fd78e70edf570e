//! Tone mapping: HDR scene colour → the display's range (the seed: "Tone Mapping and Real-Time
//! Histogram").
//!
//! Passes, in order (each only when a shot or the overlay needs it):
//! - `histogram_scatter` + `histogram_reduce`, or `histogram_clear` + `histogram_compute`
//!   ([`histogram`]): log2-luminance counts, exact for any image up to 2^32 pixels;
//! - `ward_adjust` ([`ward`]): Ward's histogram adjustment, then temporal adaptation into a
//!   persistent state buffer (exposure, the brightness-map LUT), reset on a shot cut;
//! - `s_curve_lut` ([`s_curve`]): the shot's S-curve baked into a LUT, when the shot asks;
//! - `tonemap`: per pixel, `curve`, `ward` or `ward+curve`, then saturation and vignette;
//! - `overlay`: histogram bars, ceilings, the map, the curve and the exposure marker.
//!
//! [`tonemap_pixel_f64`] is the f64 twin of the `tonemap` pass.
pub mod block;
pub mod histogram;
pub mod run;
pub mod s_curve;
pub mod ward;

use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::FrameParams;
use crate::memory::Buffer;
use crate::seam::{self, Blackboard, Bound, Shared, Technique};
use crate::scene::{CeilingKind, Scene, Shot, ToneOperator, WardLoopKind};
use ash::vk;
use gpu_allocator::MemoryLocation;
pub use block::{HistogramDef, SCENE_BLOCK};
use histogram::{BinLayout, Histogram, HistogramPath};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, ImageDesc, ImageHandle, PassKind, Stage};
use s_curve::CurveControls;
pub use crate::scene::tone::{curve_controls, MAX_CURVE_LUT};

/// The display image the tone map writes (display-linear, [0, 1]).
pub const DISPLAY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Words before the state buffer's `data[]` (see `glsl/tonemap/ward_adjust.comp`).
pub const STATE_HEADER_WORDS: usize = 8;

/// The tone-map overlay: histogram, ceilings, map, curve, exposure (key H in `run`,
/// `--overlay` or `--view overlay`).
pub const OVERLAY_VIEW: crate::seam::ViewDecl =
    crate::seam::ViewDecl { name: "overlay", key: 'h', shows: "the tone map's histogram, ceilings, map, curve and exposure", needs: "a tone-mapped scene" };

/// What the `tonemap` pass does for one shot, as the shader's push constants hold it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShotTone {
    pub operator: ToneOperator,
    /// 2^(shot exposure in stops): the scale before the curve.
    pub exposure_scale: f32,
    /// The artist's S-curve.
    pub curve: CurveControls,
    pub lut_size: u32,
    pub saturation: f32,
    pub vignette: f32,
    pub ward: ward::WardSettings,
    pub adapt_up: f32,
    pub adapt_down: f32,
}

impl ShotTone {
    pub fn from_shot(s: &Shot) -> Self {
        let ward = ward::WardSettings {
            luminance_scale: s.luminance_scale as f64,
            ceiling: match s.tone.ceiling {
                CeilingKind::Human => ward::Ceiling::Human,
                CeilingKind::Linear => ward::Ceiling::Linear,
            },
            ward_loop: match s.tone.ward_loop {
                WardLoopKind::Strict => ward::WardLoop::Strict,
                WardLoopKind::Radiance => ward::WardLoop::Radiance,
            },
            ..Default::default()
        };
        ShotTone {
            operator: s.tone.operator,
            exposure_scale: s.exposure.exp2(),
            curve: curve_controls(&s.tone.curve),
            lut_size: s.tone.lut_size,
            saturation: s.post.saturation,
            vignette: s.post.vignette,
            ward,
            adapt_up: s.tone.adapt_up,
            adapt_down: s.tone.adapt_down,
        }
    }

    /// A shot for tone-mapping an image outside any scene (`whiteout tonemap`, bench, tests):
    /// the scene file's defaults with this operator, exposure (stops) and luminance scale.
    pub fn for_image(operator: ToneOperator, exposure: f32, luminance_scale: f32) -> Self {
        let shot = Shot {
            name: "image".into(),
            camera: 0,
            duration: f32::INFINITY,
            exposure,
            luminance_scale,
            fog: None,
            script: None,
            tone: crate::scene::Tone { operator, ..Default::default() },
            post: Default::default(),
        };
        Self::from_shot(&shot)
    }

    /// The six control points as the shaders take them.
    pub fn points(&self) -> [[f32; 2]; 6] {
        self.curve.points().map(|q| [q[0] as f32, q[1] as f32])
    }

    pub fn uses_ward(&self) -> bool {
        self.operator != ToneOperator::Curve
    }

    fn mode(&self) -> u32 {
        match self.operator {
            ToneOperator::Curve => 0,
            ToneOperator::Ward => 1,
            ToneOperator::WardCurve => 2,
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy)]
struct WardPush {
    bins: u32,
    log2_min: f32,
    log2_max: f32,
    luminance_scale: f32,
    ld_max: f32,
    ld_min: f32,
    human: u32,
    max_iterations: u32,
    tolerance: f32,
    reset: u32,
    speed_up: f32,
    speed_down: f32,
    dt: f32,
    strict: u32,
    pad: [u32; 2],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ApplyPush {
    mode: u32,
    bins: u32,
    log2_min: f32,
    inv_width: f32,
    exposure_scale: f32,
    lut_size: u32,
    saturation: f32,
    vignette: f32,
    points: [[f32; 2]; 6],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct LutPush {
    size: u32,
    pad: u32,
    points: [[f32; 2]; 6],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct OverlayPush {
    origin: [u32; 2],
    size: [u32; 2],
    bins: u32,
    log2_min: f32,
    inv_width: f32,
    has_counts: u32,
    points: [[f32; 2]; 6],
}

/// Choices for `Tonemap::add_passes_with`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ToneGraph {
    pub overlay: bool,
    /// Override the scene's histogram path.
    pub path: Option<HistogramPath>,
    /// Build the histogram (and Ward) even when no shot's operator needs it.
    pub histogram: bool,
}

/// What the tone map added to a graph.
pub struct TonePasses {
    /// Display-linear colour in [0, 1], ready for the sRGB encode.
    pub display: ImageHandle,
    /// The histogram counts, when the graph builds one.
    pub counts: Option<BufferHandle>,
    /// The imported, persistent state buffer (bind it with `Tonemap::state_buffer`).
    pub state: BufferHandle,
}

/// The tone map's GPU objects for one scene.
pub struct Tonemap {
    pub histogram: Histogram,
    pub shots: Vec<ShotTone>,
    ward: Pipeline,
    apply: Pipeline,
    curve_lut: Pipeline,
    overlay: Pipeline,
    pub(crate) state: Buffer,
    sampler: vk::Sampler,
}

fn slots(list: &[(u32, vk::DescriptorType)]) -> Vec<SlotDesc> {
    list.iter().map(|&(binding, ty)| SlotDesc { binding, ty, stages: vk::ShaderStageFlags::COMPUTE }).collect()
}

impl Tonemap {
    /// For a scene: its `[histogram]` and its shots' tone settings.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let h = scene.block::<HistogramDef>().cloned().unwrap_or_default();
        let layout = BinLayout { bins: h.bins, log2_min: h.log2_min, log2_max: h.log2_max };
        let path = HistogramPath::parse(&h.path).unwrap_or_default();
        Self::with_layout(ctx, layout, path, scene.shots.iter().map(ShotTone::from_shot).collect())
    }

    /// With an explicit layout and shots (the `tonemap` command, tests and bench).
    pub fn with_layout(ctx: &Context, layout: BinLayout, path: HistogramPath, shots: Vec<ShotTone>) -> Result<Self> {
        let histogram = Histogram::new(ctx, layout, path)?;
        let (storage, sampled, image) =
            (vk::DescriptorType::STORAGE_BUFFER, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_IMAGE);
        let get = whiteout_spirv::get;
        let ward = ctx.compute_pipeline("tonemap.ward_adjust", get("tonemap/ward_adjust.comp")?, &slots(&[(0, storage), (1, storage)]), size::<WardPush>())?;
        let apply = ctx.compute_pipeline(
            "tonemap.apply",
            get("tonemap/apply.comp")?,
            &slots(&[(0, sampled), (1, storage), (2, storage), (3, image)]),
            size::<ApplyPush>(),
        )?;
        let curve_lut = ctx.compute_pipeline("tonemap.s_curve_lut", get("tonemap/curve_lut.comp")?, &slots(&[(0, storage)]), size::<LutPush>())?;
        let overlay =
            ctx.compute_pipeline("tonemap.overlay", get("tonemap/overlay.comp")?, &slots(&[(0, storage), (1, storage), (2, image)]), size::<OverlayPush>())?;
        let words = STATE_HEADER_WORDS + 3 * layout.bins as usize;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
        let mut state = Buffer::new(ctx, "tone_state", words as u64 * 4, usage, MemoryLocation::CpuToGpu)?;
        // valid = 0: the first frame takes its own map without adapting.
        state.write(&vec![0u32; words])?;
        Ok(Tonemap { histogram, shots, ward, apply, curve_lut, overlay, state, sampler: ctx.sampler(false)? })
    }

    pub fn destroy(self, ctx: &Context) {
        self.histogram.destroy(ctx);
        for p in [&self.ward, &self.apply, &self.curve_lut, &self.overlay] {
            ctx.release_pipeline(p);
        }
        self.state.destroy(ctx);
        ctx.release_sampler(self.sampler);
    }

    /// The persistent state buffer to bind to `TonePasses::state`.
    pub fn state_buffer(&self) -> vk::Buffer {
        self.state.buffer
    }

    fn needs_ward(&self, overlay: bool) -> bool {
        overlay || self.shots.iter().any(ShotTone::uses_ward)
    }

    /// Adds the tone map over the resolved `hdr` image (`width` × `height`).
    pub fn add_passes(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32, overlay: bool) -> TonePasses {
        self.add_passes_with(g, hdr, width, height, ToneGraph { overlay, ..Default::default() })
    }

    /// As `add_passes`, with the caller's choices (the `tonemap` command, tests, bench).
    pub fn add_passes_with(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32, opts: ToneGraph) -> TonePasses {
        let (overlay, path) = (opts.overlay, opts.path);
        let desc = BufferDesc { size: self.state.size, usage: vk::BufferUsageFlags::empty() };
        let import = BufferImport { initial: Some(Access::StorageReadWrite(Stage::Compute)), final_access: Access::StorageReadWrite(Stage::Compute), read_only: false };
        let mut state = g.import_buffer("tone_state", desc, import);
        let counts = (opts.histogram || self.needs_ward(overlay)).then(|| {
            let counts = self.histogram.add_path(g, path.unwrap_or(self.histogram.path), hdr, width, height);
            self.add_ward(g, &counts, &mut state);
            counts
        });
        let lut = self.add_curve_lut(g);
        let mut display = g.create_image("display", ImageDesc::new_2d(DISPLAY_FORMAT, width, height));
        self.add_apply(g, hdr, &state, lut.as_ref(), &mut display, (width, height));
        if overlay {
            self.add_overlay(g, counts.as_ref(), &state, &mut display, (width, height));
        }
        g.export_buffer(&state);
        TonePasses { display, counts, state }
    }

    fn shot_of<'a>(shots: &'a [ShotTone], ctx: &rendergraph::executor::PassContext<crate::frame_state::FrameState>) -> (&'a ShotTone, FrameParams) {
        let f = ctx.frame().params;
        (&shots[f.shot.min(shots.len() - 1)], f)
    }

    fn add_ward(&self, g: &mut FrameGraph, counts: &BufferHandle, state: &mut BufferHandle) {
        let (pipeline, counts_id, state_id, shots, layout) = (self.ward, counts.id(), state.id(), self.shots.clone(), self.histogram.layout);
        let mut pass = g.add_pass("ward_adjust", PassKind::Compute);
        pass.read_buffer(counts, Access::StorageRead(Stage::Compute));
        pass.write_buffer(state, Access::StorageReadWrite(Stage::Compute));
        pass.record(move |ctx| {
            let (s, f) = Self::shot_of(&shots, ctx);
            let w = &s.ward;
            let push = WardPush {
                bins: layout.bins,
                log2_min: layout.log2_min,
                log2_max: layout.log2_max,
                luminance_scale: w.luminance_scale as f32,
                ld_max: w.ld_max as f32,
                ld_min: w.ld_min as f32,
                human: (w.ceiling == ward::Ceiling::Human) as u32,
                max_iterations: w.max_iterations,
                tolerance: w.tolerance as f32,
                reset: f.reset as u32,
                speed_up: s.adapt_up,
                speed_down: s.adapt_down,
                dt: f.dt,
                strict: (w.ward_loop == ward::WardLoop::Strict) as u32,
                pad: [0; 2],
            };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer: counts_id }, Binding::StorageBuffer { binding: 1, buffer: state_id }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(1, 1, 1);
        });
    }

    fn add_curve_lut(&self, g: &mut FrameGraph) -> Option<BufferHandle> {
        let size = self.shots.iter().map(|s| s.lut_size).max().unwrap_or(0);
        if size == 0 {
            return None;
        }
        let mut lut = g.create_buffer("curve_lut", BufferDesc::new(size as u64 * 4));
        let (pipeline, lut_id, shots) = (self.curve_lut, lut.id(), self.shots.clone());
        let mut pass = g.add_pass("s_curve_lut", PassKind::Compute);
        pass.write_buffer(&mut lut, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            let (s, _) = Self::shot_of(&shots, ctx);
            let push = LutPush { size: s.lut_size.max(2), pad: 0, points: s.points() };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer: lut_id }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(push.size.div_ceil(64), 1, 1);
        });
        Some(lut)
    }

    fn add_apply(&self, g: &mut FrameGraph, hdr: &ImageHandle, state: &BufferHandle, lut: Option<&BufferHandle>, display: &mut ImageHandle, size: (u32, u32)) {
        let (pipeline, sampler, shots, layout) = (self.apply, self.sampler, self.shots.clone(), self.histogram.layout);
        let (hdr_id, state_id, display_id) = (hdr.id(), state.id(), display.id());
        let lut_binding = match lut {
            Some(l) => Binding::StorageBuffer { binding: 2, buffer: l.id() },
            // Never read (no shot bakes a LUT), but the slot must hold a buffer.
            None => Binding::ExternalStorage { binding: 2, buffer: self.state.buffer },
        };
        let mut pass = g.add_pass("tonemap", PassKind::Compute);
        pass.read_image(hdr, Access::SampledRead(Stage::Compute));
        pass.read_buffer(state, Access::StorageRead(Stage::Compute));
        if let Some(l) = lut {
            pass.read_buffer(l, Access::StorageRead(Stage::Compute));
        }
        pass.write_image(display, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            let (s, _) = Self::shot_of(&shots, ctx);
            let push = ApplyPush {
                mode: s.mode(),
                bins: layout.bins,
                log2_min: layout.log2_min,
                inv_width: (1.0 / layout.width()) as f32,
                exposure_scale: s.exposure_scale,
                lut_size: s.lut_size,
                saturation: s.saturation,
                vignette: s.vignette,
                points: s.points(),
            };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(
                &pipeline,
                &[
                    Binding::Sampled { binding: 0, image: hdr_id, sampler },
                    Binding::StorageBuffer { binding: 1, buffer: state_id },
                    lut_binding,
                    Binding::StorageImage { binding: 3, image: display_id },
                ],
            );
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(size.0.div_ceil(8), size.1.div_ceil(8), 1);
        });
    }

    fn add_overlay(&self, g: &mut FrameGraph, counts: Option<&BufferHandle>, state: &BufferHandle, display: &mut ImageHandle, size: (u32, u32)) {
        let (pipeline, shots, layout, state_id, display_id) = (self.overlay, self.shots.clone(), self.histogram.layout, state.id(), display.id());
        let panel = overlay_panel(size.0, size.1);
        let counts_binding = match counts {
            Some(c) => Binding::StorageBuffer { binding: 0, buffer: c.id() },
            None => Binding::ExternalStorage { binding: 0, buffer: self.state.buffer },
        };
        let mut pass = g.add_pass("overlay", PassKind::Compute);
        if let Some(c) = counts {
            pass.read_buffer(c, Access::StorageRead(Stage::Compute));
        }
        pass.read_buffer(state, Access::StorageRead(Stage::Compute));
        pass.write_image(display, Access::StorageReadWrite(Stage::Compute));
        let has_counts = counts.is_some() as u32;
        pass.record(move |ctx| {
            let (s, _) = Self::shot_of(&shots, ctx);
            let push = OverlayPush {
                origin: [panel.0, panel.1],
                size: [panel.2, panel.3],
                bins: layout.bins,
                log2_min: layout.log2_min,
                inv_width: (1.0 / layout.width()) as f32,
                has_counts,
                points: s.points(),
            };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[counts_binding, Binding::StorageBuffer { binding: 1, buffer: state_id }, Binding::StorageImage { binding: 2, image: display_id }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(panel.2.div_ceil(8), panel.3.div_ceil(8), 1);
        });
    }
}

fn size<T>() -> u32 {
    std::mem::size_of::<T>() as u32
}

/// The overlay's panel (x, y, width, height): the bottom-left 40 % × 30 %, inset by 2 %.
pub fn overlay_panel(width: u32, height: u32) -> (u32, u32, u32, u32) {
    let (w, h) = ((width * 2 / 5).max(1), (height * 3 / 10).max(1));
    let (mx, my) = (width / 50, height / 50);
    (mx.min(width - w), (height - h).saturating_sub(my), w, h)
}

/// The state buffer as the host reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct ToneState {
    pub exposure: f32,
    pub iterations: u32,
    pub fallback: u32,
    pub log2_average: f32,
    pub frame_exposure: f32,
    pub valid: bool,
    /// The adapted brightness map, one entry per regular bin.
    pub lut: Vec<f32>,
    /// This frame's ceilings and unadapted map.
    pub ceilings: Vec<f32>,
    pub frame_lut: Vec<f32>,
}

impl ToneState {
    pub fn from_bytes(bytes: &[u8], bins: usize) -> Self {
        let word = |i: usize| u32::from_le_bytes(bytes[i * 4..i * 4 + 4].try_into().unwrap());
        let float = |i: usize| f32::from_bits(word(i));
        let range = |k: usize| (0..bins).map(|i| float(STATE_HEADER_WORDS + k * bins + i)).collect();
        ToneState {
            exposure: float(0),
            iterations: word(1),
            fallback: word(2),
            log2_average: float(3),
            frame_exposure: float(4),
            valid: word(5) != 0,
            lut: range(0),
            ceilings: range(1),
            frame_lut: range(2),
        }
    }
}

/// The f64 twin of the `tonemap` pass for one pixel. `ward_lut` is the adapted map (one entry
/// per regular bin); `curve_lut` is the baked curve when the shot uses one; `uv` is the pixel
/// centre in [0, 1]² (vignette).
pub fn tonemap_pixel_f64(rgb: [f64; 3], s: &ShotTone, layout: &BinLayout, ward_lut: &[f64], curve_lut: Option<&[f64]>, uv: [f64; 2]) -> [f64; 3] {
    let clean = |v: f64| if v >= 0.0 && v < 3.0e38 { v } else { 0.0 };
    let c = rgb.map(clean);
    let lum = histogram::luminance_f64(c);
    let curve = &s.curve;
    let curve_at = |x: f64| match curve_lut {
        Some(l) => s_curve::lut_eval(l, x),
        None => curve.eval(x),
    };
    let ward_at = |l: f64| ward_map_f64(l, layout, ward_lut);
    let mut out = [0.0; 3];
    if lum > 1e-30 {
        let y = match s.operator {
            ToneOperator::Curve => curve_at(lum * s.exposure_scale as f64),
            ToneOperator::Ward => ward_at(lum),
            ToneOperator::WardCurve => curve_at(ward_at(lum) * s.exposure_scale as f64),
        };
        out = c.map(|v| v * y / lum);
    }
    let grey = histogram::luminance_f64(out);
    let sat = s.saturation as f64;
    let d = [uv[0] - 0.5, uv[1] - 0.5];
    let vig = 1.0 - s.vignette as f64 * 2.0 * (d[0] * d[0] + d[1] * d[1]);
    out.map(|v| clean((grey + sat * (v - grey)) * vig).clamp(0.0, 1.0))
}

/// Ward's map at scene luminance `lum`: the LUT interpolated between bin centres in log2,
/// falling linearly to 0 below the first centre and held above the last.
pub fn ward_map_f64(lum: f64, layout: &BinLayout, lut: &[f64]) -> f64 {
    let inv_w = 1.0 / layout.width();
    let u = (lum.log2() - layout.log2_min as f64) * inv_w - 0.5;
    if u <= 0.0 || u.is_nan() {
        let centre = (layout.log2_min as f64 + 0.5 * layout.width()).exp2();
        return lut[0] * (lum / centre).min(1.0);
    }
    let last = (layout.bins - 1) as f64;
    if u >= last {
        return lut[layout.bins as usize - 1];
    }
    let i = u as usize;
    lut[i] + (u - i as f64) * (lut[i + 1] - lut[i])
}

/// The tone map as a technique: at [`seam::Stage::Post`] it turns `hdr` into `display`.
impl Technique for Tonemap {
    fn name(&self) -> &'static str {
        "tonemap"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        vec![SlotUse::new(Stage::Post, Slot::Hdr, Use::Read), SlotUse::new(Stage::Post, Slot::Display, Use::Write)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage != seam::Stage::Post {
            return;
        }
        let hdr = bb.hdr.as_ref().expect("declared: Read(Hdr)");
        let tone = self.add_passes(g, hdr, bb.width, bb.height, bb.views.on(OVERLAY_VIEW.name));
        bb.binds.push((tone.state.id(), Bound::Buffer(self.state_buffer())));
        bb.display = Some(tone.display);
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        Tonemap::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: every scene is tone-mapped.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    Ok(Some(Box::new(Tonemap::new(ctx, s.scene)?)))
}
