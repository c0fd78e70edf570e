//! After warm-up, running a frame through the render graph allocates nothing on the heap:
//! begin, write the frame uniforms, record (barriers, rendering, every pass closure), submit,
//! wait, read timestamps.
//! Measured with a counting global allocator, under validation.
mod support;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Target};
use whiteout_engine::renderer::{Renderer, SceneObjects};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is process-wide: the tests here take turns.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// What `measured` frames of `scene` at 160×90 (capture target) did after `warm` frames of
/// warm-up: heap allocations, pass closures run, and the live passes.
struct Measured {
    allocs: usize,
    passes_run: usize,
    live: Vec<String>,
}

fn run_frames(ctx: &Context, scene: &whiteout_engine::scene::Scene, warm: u32, measured: u32) -> Measured {
    let (w, h) = (160u32, 90u32);
    let mut objects = SceneObjects::new(ctx, scene).unwrap();
    let mut r = Renderer::new(ctx, &objects, Target::Capture, Default::default(), (w, h), &mut rendergraph::PlanCache::new()).unwrap();
    let readbacks = support::bind_readbacks(ctx, &mut r, scene, (w, h));
    let mut prev: Option<FrameParams> = None;
    let mut frame = |k: u32| {
        let params = FrameParams::at(scene, k as f64 / 30.0, w, h, prev.as_ref());
        prev = Some(params);
        ctx.begin_frame(&r.slot).unwrap();
        let state = objects.prepare_frame(&params).unwrap();
        r.record(ctx, &state).unwrap();
        ctx.submit_frame(&r.slot, None, None).unwrap();
        ctx.wait_frame(&r.slot).unwrap();
        r.executor.read_pass_ms(&ctx.gpu()).unwrap().len()
    };
    for k in 0..warm {
        frame(k);
    }
    let before = ALLOCS.load(Ordering::SeqCst);
    let passes_run = (warm..warm + measured).map(&mut frame).sum();
    let allocs = ALLOCS.load(Ordering::SeqCst) - before;
    let live = r.summary.passes.clone();
    drop((readbacks, r));
    objects.destroy(ctx);
    Measured { allocs, passes_run, live }
}

#[test]
fn frames_after_warm_up_allocate_nothing() {
    let _turn = TURN.lock().unwrap_or_else(|p| p.into_inner());
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let m = run_frames(&ctx, &smoke_scene(), 3, 20);
    assert!(m.live.len() >= 8, "the smoke frame has its forward, tone-map and readback passes: {:?}", m.live);
    assert_eq!(m.passes_run, 20 * m.live.len(), "every frame ran every live pass");
    assert_eq!(m.allocs, 0, "20 frames allocated {} times", m.allocs);
    support::finish_clean(ctx);
}

/// Heap allocations per frame after warm-up, for every built-in scene at 160×90 (capture
/// target): printed as a table (README "Two frames in flight, and what a frame allocates"), and zero everywhere.
#[test]
fn every_built_in_scene_allocates_nothing_per_frame_after_warm_up() {
    let _turn = TURN.lock().unwrap_or_else(|p| p.into_inner());
    let (dir, names) = support::built_in_scenes();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut table = Vec::new();
    for name in &names {
        let scene = whiteout_engine::scene::Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
        let m = run_frames(&ctx, &scene, 3, 10);
        table.push(format!("{name}: {} allocations per frame", m.allocs as f64 / 10.0));
    }
    println!("{}", table.join("\n"));
    assert!(table.iter().all(|l| l.ends_with(": 0 allocations per frame")), "{table:#?}");
    support::finish_clean(ctx);
}

fn smoke_scene() -> whiteout_engine::scene::Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/smoke.toml");
    whiteout_engine::scene::Scene::load(&p).unwrap()
}
