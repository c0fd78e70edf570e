//! `whiteout run`: a winit window with a FIFO swapchain. Survives resize, minimize and
//! out-of-date/suboptimal swapchains; quits on Esc or close. `--frames N --screenshot FILE`
//! makes it unattended. The title shows the frame time (the median of the last 60 frames); a
//! minimized window waits for events instead of polling. Edits to the scene file and to the
//! shaders (`shader_watch`) are swapped in while it runs.
#![deny(unsafe_code)]
use crate::capture::{write_png, CapturedFrame};
use crate::context::{Acquired, Context, ContextDesc, Surface, Swapchain};
use crate::error::{EngineError, Result};
use crate::frame::{FrameParams, Target, LDR_BYTES};
use crate::memory::Buffer;
use crate::renderer::{Renderer, SceneObjects};
use ash::vk;
use gpu_allocator::MemoryLocation;
use crate::scene::{Reload, SceneWatcher};
use crate::shader_watch::{ShaderReload, ShaderWatcher};
use rendergraph::PlanCache;
use std::path::PathBuf;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, StartCause, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub scene: crate::scene::Scene,
    /// The shot to start at.
    pub shot: usize,
    pub context: ContextDesc,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    /// Quit after this many presented frames.
    pub frames: Option<u32>,
    /// Write the last frame here (PNG) before quitting.
    pub screenshot: Option<PathBuf>,
    /// Resize the window every N frames, alternating between two sizes (a stress test).
    pub resize_every: Option<u32>,
    /// The scene file, watched for edits (hot reload); None for no watching.
    pub scene_path: Option<PathBuf>,
    /// Debug views; each has its technique's key (`seam::ViewDecl`): F the shadow frustum, H
    /// the tone-map overlay, T the particles' self-shadowing term alone.
    pub views: crate::frame::Views,
    /// Frames recorded ahead of the GPU: 1, or 2 (each slot has its own graph executor,
    /// transients, command buffer, fence, acquire semaphore and per-frame buffers).
    pub frames_in_flight: usize,
    /// `--wrinkle-path`: overrides the scene's `[cloth] path`, on reloaded scenes too.
    pub wrinkle_path: Option<crate::scene::WrinklePath>,
    /// A GLSL tree watched for edits (shader hot reload); None for no watching.
    pub shader_dir: Option<PathBuf>,
    /// Quit as `--frames` does (screenshot included) once stdin reaches its end: a script ends
    /// the run when it has seen what it waits for.
    pub quit_on_stdin_close: bool,
}

/// Frames between two looks at the scene file (a stat call each).
const RELOAD_POLL_FRAMES: u32 = 15;

/// How often a minimized window wakes up to look at its size.
const MINIMIZED_POLL: std::time::Duration = std::time::Duration::from_millis(100);

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    pub frames: u32,
    pub swapchain_recreations: u32,
    /// How many frame graphs were compiled (the rest came from the plan cache).
    pub graph_compiles: u32,
    /// Scene-file edits swapped in, and edits rejected (the last good scene kept running).
    pub scene_reloads: u32,
    pub scene_reload_errors: u32,
    /// Shader edits swapped in (the scene's GPU objects rebuilt), and edits rejected (the last
    /// good pipelines kept running); the first line of the last rejection until a good edit.
    pub shader_reloads: u32,
    pub shader_reload_errors: u32,
    pub shader_error: Option<String>,
    pub validation_errors: u32,
    pub validation_warnings: u32,
    pub device: String,
    /// What the last scene's techniques measured (`seam::Technique::stats`), read at the end.
    pub techniques: std::collections::BTreeMap<String, serde_json::Value>,
    /// Frame intervals and the passes' GPU times.
    pub clock: crate::frame_clock::FrameClock,
    /// Event-loop wake-ups while the window was minimized, and the time between them (s).
    pub minimized_wakeups: u32,
    pub minimized_s: f64,
    /// Of those, by what woke the loop (winit's `StartCause`), counted in `new_events` whatever
    /// control flow was asked for: a wait that ran out, an event, or a poll — the loop going
    /// round without waiting, after a wake-up that was already minimized (a spin).
    pub minimized_timeouts: u32,
    pub minimized_events: u32,
    pub minimized_spins: u32,
    /// Redraws delivered while minimized (each would be a frame drawn for nobody).
    pub minimized_redraws: u32,
    /// The window title last shown (with the frame time).
    pub title: String,
}

struct Live {
    ctx: Context,
    surface: Option<Surface>,
    swapchain: Option<Swapchain>,
    objects: Option<SceneObjects>,
    /// One per frame in flight; frame n records into `renderers[n % len]`.
    renderers: Vec<Renderer>,
    acquire: Vec<vk::Semaphore>,
    /// The screenshot's readback, one per frame in flight.
    readback: Vec<Buffer>,
    /// The slot of the last submitted frame.
    last_slot: Option<usize>,
    /// Per slot: whether it holds a submitted frame whose timestamps were not read yet.
    timed: Vec<bool>,
    /// The last wake-up while minimized (to measure how long it was).
    minimized_wakeup: Option<std::time::Instant>,
    plans: PlanCache,
    watcher: Option<SceneWatcher>,
    shader_watcher: Option<ShaderWatcher>,
    /// Set when stdin closes (`quit_on_stdin_close`).
    stdin_closed: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    stale: bool,
    // Declared last: dropped after every Vulkan object that presents to it.
    window: Window,
}

struct App {
    opts: RunOptions,
    live: Option<Live>,
    error: Option<EngineError>,
    report: RunReport,
    /// The previous frame's parameters (None before the first): shot cuts reset adaptation.
    last: Option<FrameParams>,
}

/// Sets a scene's `[cloth] path` to `--wrinkle-path`'s; an error when the scene has no cloth.
pub fn apply_wrinkle_path(scene: &mut crate::scene::Scene, path: Option<crate::scene::WrinklePath>) -> Result<()> {
    let Some(p) = path else { return Ok(()) };
    match scene.cloth.as_mut() {
        Some(c) => {
            c.path = p;
            Ok(())
        }
        None => Err(EngineError::Io { path: scene.path.clone(), reason: format!("--wrinkle-path {}: the scene has no [cloth]", p.name()) }),
    }
}

/// Opens the window and runs until Esc, close, or `--frames`.
pub fn run(mut opts: RunOptions) -> Result<RunReport> {
    apply_wrinkle_path(&mut opts.scene, opts.wrinkle_path)?;
    let event_loop = EventLoop::new().map_err(|e| EngineError::Window(format!("cannot open a window ({e}); is DISPLAY set? Use `whiteout capture` when headless")))?;
    let mut app = App { opts, live: None, error: None, report: RunReport::default(), last: None };
    event_loop.run_app(&mut app).map_err(|e| EngineError::Window(e.to_string()))?;
    if let Some(live) = app.live.take() {
        app.report.device = live.ctx.device_name.clone();
        app.report.graph_compiles = live.plans.compiles() as u32;
        if let (Some(o), Ok(())) = (live.objects.as_ref(), live.ctx.wait_idle()) {
            match o.technique_stats(live.last_slot.unwrap_or(0)) {
                Ok(s) => app.report.techniques = s,
                Err(e) => app.error = app.error.take().or(Some(e)),
            }
        }
        let report = shutdown(live);
        app.report.validation_errors = report.counts.errors;
        app.report.validation_warnings = report.counts.warnings;
    }
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.report),
    }
}

/// Frees everything the window made, then the context: the final validation report, with the
/// messages raised while the device was destroyed.
fn shutdown(mut live: Live) -> crate::context::ValidationReport {
    let ctx = &live.ctx;
    let _ = ctx.wait_idle();
    live.renderers.drain(..).for_each(|r| r.destroy(ctx));
    live.readback.drain(..).for_each(|b| b.destroy(ctx));
    if let Some(o) = live.objects.take() {
        o.destroy(ctx);
    }
    if let Some(sc) = live.swapchain.take() {
        ctx.destroy_swapchain(sc);
    }
    if let Some(s) = live.surface.take() {
        ctx.destroy_surface(s);
    }
    live.acquire.drain(..).for_each(|s| ctx.destroy_semaphore(s));
    // The window outlives the context (its surface is gone already).
    let Live { ctx, window, .. } = live;
    let report = ctx.finish();
    drop(window);
    report
}

impl App {
    fn open(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let shader_watcher = self.opts.shader_dir.as_deref().map(ShaderWatcher::new).transpose()?;
        let attrs = Window::default_attributes()
            .with_title(format!("Whiteout — {}", self.opts.scene.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(self.opts.width, self.opts.height));
        let window = el.create_window(attrs).map_err(|e| EngineError::Window(e.to_string()))?;
        let (ctx, surface) = Context::with_window(&self.opts.context, &window)?;
        let objects = SceneObjects::new(&ctx, &self.opts.scene)?;
        let n = self.opts.frames_in_flight.clamp(1, crate::memory::MAX_FRAMES_IN_FLIGHT);
        let mut acquire = Vec::with_capacity(n);
        for _ in 0..n {
            match ctx.semaphore() {
                Ok(s) => acquire.push(s),
                Err(e) => {
                    acquire.into_iter().for_each(|s| ctx.destroy_semaphore(s));
                    objects.destroy(&ctx);
                    return Err(e);
                }
            }
        }
        self.report.device = ctx.device_name.clone();
        let stdin_closed = self.opts.quit_on_stdin_close.then(watch_stdin);
        self.live = Some(Live { ctx, surface: Some(surface), swapchain: None, objects: Some(objects), renderers: Vec::new(), acquire, readback: Vec::new(), last_slot: None, timed: Vec::new(), minimized_wakeup: None, plans: PlanCache::new(), watcher: self.opts.scene_path.as_deref().map(SceneWatcher::new), shader_watcher, stdin_closed, stale: true, window });
        Ok(())
    }

    /// Re-creates the swapchain and the frame graph for the window's current size.
    fn recreate(live: &mut Live, opts: &RunOptions, report: &mut RunReport) -> Result<()> {
        let size = live.window.inner_size();
        let ctx = &live.ctx;
        ctx.wait_idle()?;
        live.renderers.drain(..).for_each(|r| r.destroy(ctx));
        live.readback.drain(..).for_each(|b| b.destroy(ctx));
        live.last_slot = None;
        live.timed = vec![false; live.acquire.len()];
        let surface = live.surface.as_ref().ok_or_else(|| EngineError::Window("surface lost".into()))?;
        let sc = ctx.swapchain(surface, size.width, size.height, live.swapchain.take())?;
        let (w, h) = (sc.extent.width, sc.extent.height);
        let objects = live.objects.as_ref().ok_or_else(|| EngineError::Window("scene lost".into()))?;
        let target = Target::Window { format: sc.format, screenshot: opts.screenshot.is_some() };
        live.swapchain = Some(sc);
        // Made one by one into `live`, so that a failure part-way leaves them to be freed.
        for slot in 0..live.acquire.len() {
            live.renderers.push(Renderer::in_slot(ctx, objects, target, opts.views, (w, h), &mut live.plans, slot)?);
            if opts.screenshot.is_some() {
                let bytes = w as u64 * h as u64 * LDR_BYTES;
                live.readback.push(Buffer::new(ctx, &format!("ldr_readback[{slot}]"), bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?);
            }
        }
        live.stale = false;
        report.swapchain_recreations += 1;
        Ok(())
    }

    /// Every few frames: swaps in a good edit of the scene file; reports a bad one and keeps
    /// the last good scene.
    fn hot_reload(&mut self) -> Result<()> {
        let Some(live) = self.live.as_mut() else { return Ok(()) };
        if !self.report.frames.is_multiple_of(RELOAD_POLL_FRAMES) {
            return Ok(());
        }
        match live.watcher.as_mut().and_then(SceneWatcher::poll) {
            None => {}
            Some(Reload::Rejected(e)) => {
                eprintln!("scene reload failed, keeping the last good scene: {e}");
                self.report.scene_reload_errors += 1;
            }
            Some(Reload::Changed(mut scene)) => match apply_wrinkle_path(&mut scene, self.opts.wrinkle_path).and_then(|_| SceneObjects::new(&live.ctx, &scene)) {
                Ok(objects) => {
                    swap_objects(live, objects)?;
                    self.opts.scene = *scene;
                    self.report.scene_reloads += 1;
                    eprintln!("scene reload at frame {}: the edited scene swapped in", self.report.frames);
                }
                Err(e) => {
                    eprintln!("scene reload failed, keeping the last good scene: {e}");
                    self.report.scene_reload_errors += 1;
                }
            },
        }
        Ok(())
    }

    /// Every few frames: recompiles the shaders an edit under the watched GLSL tree touches;
    /// swaps in the pipelines rebuilt from a good edit, reports each error line of a bad one
    /// and keeps the last good pipelines.
    fn shader_reload(&mut self) -> Result<()> {
        let Some(live) = self.live.as_mut() else { return Ok(()) };
        let Some(watcher) = live.shader_watcher.as_mut() else { return Ok(()) };
        // Offset from the scene's poll, so the two never land on one frame.
        if (self.report.frames + RELOAD_POLL_FRAMES / 2) % RELOAD_POLL_FRAMES != 0 {
            return Ok(());
        }
        let Some(change) = watcher.poll() else { return Ok(()) };
        let frame = self.report.frames;
        match watcher.apply(change, &live.ctx, &self.opts.scene) {
            ShaderReload::Rebuilt { objects, shaders } => {
                swap_objects(live, objects)?;
                eprintln!("shader reload at frame {frame}: {} recompiled, the scene's GPU objects rebuilt", shaders.join(", "));
                self.report.shader_reloads += 1;
                self.report.shader_error = None;
            }
            ShaderReload::Unused { shaders } => {
                eprintln!("shader reload at frame {frame}: {} compiled; no pipeline of this run uses them", shaders.join(", "));
                self.report.shader_error = None;
            }
            ShaderReload::Rejected { errors } => {
                for e in &errors {
                    eprintln!("shader reload failed at frame {frame}, keeping the last good pipelines: {e}");
                }
                self.report.shader_reload_errors += 1;
                self.report.shader_error = errors.into_iter().next();
            }
        }
        Ok(())
    }

    /// Draws one frame; returns whether one was presented.
    fn draw(&mut self) -> Result<bool> {
        self.hot_reload()?;
        self.shader_reload()?;
        let Some(live) = self.live.as_mut() else { return Ok(false) };
        if minimized(&live.window) {
            return Ok(false);
        }
        let size = live.window.inner_size();
        if live.stale || live.swapchain.as_ref().is_some_and(|s| s.extent.width != size.width || s.extent.height != size.height) {
            Self::recreate(live, &self.opts, &mut self.report)?;
        }
        let k = self.report.frames as usize % live.acquire.len();
        let (Some(sc), Some(r)) = (live.swapchain.as_ref(), live.renderers.get_mut(k)) else { return Ok(false) };
        let ctx = &live.ctx;
        // Slot k's previous frame must be done before its buffers and semaphore are reused.
        ctx.wait_frame(&r.slot)?;
        if live.timed.get(k).copied().unwrap_or(false) {
            r.executor.read_pass_ms(&ctx.gpu()).map_err(crate::error::exec_err)?;
            self.report.clock.record_passes(r.executor.pass_names(), r.executor.pass_ms());
            live.timed[k] = false;
        }
        let index = match ctx.acquire(sc, live.acquire[k])? {
            Acquired::OutOfDate => {
                live.stale = true;
                return Ok(false);
            }
            Acquired::Image { index, suboptimal } => {
                live.stale |= suboptimal;
                index
            }
        };
        if let Some(id) = r.outputs.swapchain {
            r.executor.bind_image(id, sc.images[index as usize], vk::ImageView::null());
        }
        if let (Some(id), Some(b)) = (r.outputs.ldr_readback, live.readback.get(k)) {
            r.executor.bind_buffer(id, b.buffer);
        }
        ctx.begin_frame(&r.slot)?;
        let time = self.opts.scene.shot_start(self.opts.shot) + self.report.frames as f64 / self.opts.fps;
        let params = FrameParams::at(&self.opts.scene, time, sc.extent.width, sc.extent.height, self.last.as_ref());
        self.last = Some(params);
        let state = match live.objects.as_mut() {
            Some(o) => o.prepare_frame_in(&params, k)?,
            None => params.into(),
        };
        r.record(ctx, &state)?;
        // Wait on the acquire at the stage of the swapchain image's first use, which is also the
        // source stage of its UNDEFINED transition, so the two chain.
        let wait_stage = r.outputs.swapchain.map_or(vk::PipelineStageFlags2::ALL_COMMANDS, |id| r.executor.plan().wait_stage(id));
        ctx.submit_frame(&r.slot, Some((live.acquire[k], wait_stage)), Some(sc.render_done[index as usize]))?;
        live.last_slot = Some(k);
        if let Some(t) = live.timed.get_mut(k) {
            *t = true;
        }
        live.stale |= ctx.present(sc, index)?;
        self.report.frames += 1;
        self.report.clock.tick(std::time::Instant::now());
        if self.report.frames.is_multiple_of(30) {
            self.report.title = self.report.clock.title(&self.opts.scene.name);
            if let Some(e) = &self.report.shader_error {
                self.report.title = format!("{} — shader error: {e}", self.report.title);
            }
            live.window.set_title(&self.report.title);
        }
        if self.report.frames == 1 {
            eprintln!("running {} on {} ({}x{}); Esc or closing the window quits", self.opts.scene.name, ctx.device_name, sc.extent.width, sc.extent.height);
        }
        if let Some(n) = self.opts.resize_every {
            if self.report.frames.is_multiple_of(n) {
                let grow = (self.report.frames / n) % 2 == 1;
                let (w, h) = if grow { (self.opts.width + 64, self.opts.height + 48) } else { (self.opts.width, self.opts.height) };
                let _ = live.window.request_inner_size(winit::dpi::PhysicalSize::new(w, h));
            }
        }
        Ok(true)
    }

    fn finish_if_done(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let closed = self.live.as_ref().and_then(|l| l.stdin_closed.as_ref()).is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
        if !closed && self.opts.frames.is_none_or(|n| self.report.frames < n) {
            return Ok(());
        }
        if let (Some(path), Some(live)) = (self.opts.screenshot.clone(), self.live.as_ref()) {
            let k = live.last_slot.unwrap_or(0);
            if let (Some(r), Some(b), Some(sc)) = (live.renderers.get(k), live.readback.get(k), live.swapchain.as_ref()) {
                live.ctx.wait_frame(&r.slot)?;
                let frame = CapturedFrame { width: sc.extent.width, height: sc.extent.height, ldr: b.read_bytes()?, hdr: Vec::new() };
                write_png(&path, &frame)?;
            }
        }
        el.exit();
        Ok(())
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: EngineError) {
        self.error = Some(e);
        el.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.live.is_none() {
            if let Err(e) = self.open(el) {
                self.fail(el, e);
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::KeyboardInput { event: KeyEvent { logical_key: Key::Named(NamedKey::Escape), state: ElementState::Pressed, .. }, .. } => el.exit(),
            WindowEvent::KeyboardInput { event: KeyEvent { logical_key: Key::Character(c), state: ElementState::Pressed, repeat: false, .. }, .. } => {
                // A debug view is a pass (or a pass's setting) of its own: rebuild the graph with
                // or without it. Only the views this scene's techniques offer have keys.
                if let Some(l) = self.live.as_mut() {
                    let view = l.objects.as_ref().and_then(|o| o.views().iter().find(|v| c.eq_ignore_ascii_case(&v.key.to_string())).copied());
                    if let Some(v) = view {
                        self.opts.views.toggle(v.name);
                        l.stale = true;
                    }
                }
            }
            WindowEvent::Resized(_) => {
                if let Some(l) = self.live.as_mut() {
                    l.stale = true;
                }
            }
            WindowEvent::RedrawRequested => {
                if self.live.as_ref().is_some_and(|l| minimized(&l.window)) {
                    self.report.minimized_redraws += 1;
                }
                let step = self.draw().and_then(|_| self.finish_if_done(el));
                if let Err(e) = step {
                    self.fail(el, e);
                }
            }
            _ => {}
        }
    }

    fn new_events(&mut self, _el: &ActiveEventLoop, cause: StartCause) {
        let Some(l) = self.live.as_ref() else { return };
        if minimized(&l.window) {
            let r = &mut self.report;
            match cause {
                StartCause::ResumeTimeReached { .. } => r.minimized_timeouts += 1,
                StartCause::WaitCancelled { .. } => r.minimized_events += 1,
                // A poll after a wake-up that was already minimized (`about_to_wait` keeps its
                // time); the first one was asked for before the window was minimized.
                StartCause::Poll if l.minimized_wakeup.is_some() => r.minimized_spins += 1,
                _ => {}
            }
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        let Some(l) = self.live.as_mut() else { return };
        // Minimized: sleep until an event or a tenth of a second, instead of asking for
        // redraws that draw nothing.
        if minimized(&l.window) {
            let now = std::time::Instant::now();
            if let Some(prev) = l.minimized_wakeup.replace(now) {
                self.report.minimized_s += (now - prev).as_secs_f64();
            }
            self.report.minimized_wakeups += 1;
            el.set_control_flow(ControlFlow::WaitUntil(now + MINIMIZED_POLL));
            return;
        }
        l.minimized_wakeup = None;
        el.set_control_flow(ControlFlow::Poll);
        l.window.request_redraw();
    }
}

/// Replaces the scene's GPU objects (a scene or shader reload) once the GPU is done with the
/// old ones; the frame graph is rebuilt on the next frame.
fn swap_objects(live: &mut Live, objects: SceneObjects) -> Result<()> {
    live.ctx.wait_idle()?;
    live.renderers.drain(..).for_each(|r| r.destroy(&live.ctx));
    live.last_slot = None;
    if let Some(old) = live.objects.replace(objects) {
        old.destroy(&live.ctx);
    }
    live.stale = true;
    Ok(())
}

/// A thread that drains stdin and raises the flag when it ends.
fn watch_stdin() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let raised = flag.clone();
    std::thread::spawn(move || {
        let _ = std::io::copy(&mut std::io::stdin().lock(), &mut std::io::sink());
        raised.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    flag
}

/// Whether `window` shows nothing: zero-sized, or minimized where the platform says so.
fn minimized(window: &winit::window::Window) -> bool {
    let size = window.inner_size();
    size.width == 0 || size.height == 0 || window.is_minimized() == Some(true)
}
