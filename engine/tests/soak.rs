//! The soak: 1,000 frames of the `whiteout` showcase at 320×180 under the Khronos validation
//! layers with synchronization validation. After warm-up gpu-allocator's live allocations stay
//! flat, no message is raised (during the frames or while the device is destroyed), and the
//! final frame holds no non-finite pixel, and the process's resident memory stays flat. (It
//! once grew ~2 MB a frame: lavapipe re-specialized and recompiled the hair fragment shader and
//! the particles' vertex shaders every frame because their control flow read frame-block
//! uniforms; they now select instead of branching on those, README "Soak".)
mod support;
use whiteout_engine::capture::{decode_hdr, CapturedFrame};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Target};
use whiteout_engine::renderer::{Renderer, SceneObjects};

/// Frames before the baseline: every per-slot buffer, pipeline cache entry and the layers' own
/// per-command-buffer state exist by then.
const WARM: u32 = 100;

/// Resident set size, bytes (`/proc/self/statm`'s second field, in pages).
fn rss() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

/// (frame, RSS bytes, GPU allocations) after warm-up, half-way and at the end.
type Samples = Vec<(u32, u64, usize)>;

/// `frames` frames of whiteout under validation, checked for messages, GPU allocations and
/// the last frame's finiteness; returns the samples.
fn soak(frames: u32) -> Samples {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.validation, "the soak runs under validation");
    let (dir, _) = support::built_in_scenes();
    let scene = whiteout_engine::scene::Scene::load(&dir.join("whiteout.toml")).unwrap();
    let (w, h) = (320u32, 180u32);
    let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
    let mut r = Renderer::new(&ctx, &objects, Target::Capture, Default::default(), (w, h), &mut rendergraph::PlanCache::new()).unwrap();
    let readbacks = support::bind_readbacks(&ctx, &mut r, &scene, (w, h));
    let allocations = |ctx: &Context| ctx.allocator().generate_report().allocations.len();
    let length: f64 = scene.shots.iter().map(|s| s.duration as f64).sum();
    let mut prev: Option<FrameParams> = None;
    let mut samples = Vec::new();
    for k in 0..frames {
        // The showcase's shots, looped: every shot and cut is visited.
        let t = (k as f64 / 30.0) % length.max(1.0 / 30.0);
        let params = FrameParams::at(&scene, t, w, h, prev.as_ref());
        prev = Some(params);
        ctx.begin_frame(&r.slot).unwrap();
        let state = objects.prepare_frame(&params).unwrap();
        r.record(&ctx, &state).unwrap();
        ctx.submit_frame(&r.slot, None, None).unwrap();
        ctx.wait_frame(&r.slot).unwrap();
        if k + 1 == WARM || k + 1 == (WARM + frames) / 2 || k + 1 == frames {
            samples.push((k + 1, rss(), allocations(&ctx)));
        }
    }
    let frame = CapturedFrame { width: w, height: h, ldr: readbacks.ldr.read_bytes().unwrap(), hdr: decode_hdr(&readbacks.hdr.read_bytes().unwrap(), scene.scene_colour) };
    eprintln!("soak (frame, RSS bytes, GPU allocations): {samples:?}");
    let counts = ctx.validation_counts();
    assert_eq!((counts.errors, counts.warnings), (0, 0), "{:#?}", ctx.validation_messages());
    assert_eq!(frame.nonfinite_pixels(), 0, "non-finite pixels in the last frame");
    let [(_, _, gpu_warm), (_, _, gpu_mid), (_, _, gpu_end)] = samples[..] else { unreachable!() };
    assert!(gpu_warm == gpu_mid && gpu_mid == gpu_end, "GPU allocations grew after warm-up: {samples:?}");
    drop((readbacks, r));
    objects.destroy(&ctx);
    support::finish_clean(ctx);
    samples
}

/// glibc's malloc as the soak measures it: one arena, no trimming, and blocks under 32 MiB
/// from the heap. With the defaults, lavapipe's per-frame working memory (tens of MB in a worker
/// thread's arena — llvmpipe's binning, most likely — freed after each frame and trimmed, or a
/// whole secondary heap unmapped)
/// swings the resident size by ~17–40 MB between frames (measured: 302–348 MB, every 50th
/// frame, in `/proc/self/smaps`: two anonymous thread-arena heaps), so two samples compared
/// wherever the swing happened to be, and an 8 KiB-a-frame leak could hide under it. Kept by
/// the allocator, the resident size is the high-water mark, which only a leak (or a frame
/// bigger than any before it) raises: measured 307.8 → 309.2 → 309.5 MB at frames 100, 550
/// and 1000 in one run, 308.1 → 309.3 → 309.8 MB in another (README "Soak").
const TUNABLES: &str = "glibc.malloc.arena_max=1:glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=4294967295";

/// Flat resident memory after warm-up: the second half grows no more than one page per frame
/// (4 KiB × frames: a leak of any per-frame object larger than a page, or a shader compiled a
/// frame, would exceed it). The test runs itself again in a child process with [`TUNABLES`]
/// (glibc reads them at start-up only).
#[test]
fn a_thousand_whiteout_frames_stay_clean_finite_and_flat() {
    const NAME: &str = "a_thousand_whiteout_frames_stay_clean_finite_and_flat";
    if std::env::var_os("WHITEOUT_SOAK_CHILD").is_none() {
        let out = std::process::Command::new(std::env::current_exe().unwrap()).args([NAME, "--exact", "--nocapture"]).env("GLIBC_TUNABLES", TUNABLES).env("WHITEOUT_SOAK_CHILD", "1").output().unwrap();
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success() && text.contains("1 passed"), "the soak failed in its child process:\n{text}");
        eprintln!("{}", text.lines().filter(|l| l.starts_with("soak ")).collect::<Vec<_>>().join("\n"));
        return;
    }
    let samples = soak(1000);
    let [(_, _, _), (mid_frame, rss_mid, _), (end_frame, rss_end, _)] = samples[..] else { unreachable!() };
    let allowed = 4096 * u64::from(end_frame - mid_frame);
    assert!(rss_end.saturating_sub(rss_mid) <= allowed, "resident memory grew after warm-up: {samples:?}");
}
