//! The soak: 1,000 frames of the `whiteout` showcase at 320×180 under the Khronos validation
//! layers with synchronization validation. After warm-up gpu-allocator's live allocations stay
//! flat, no message is raised (during the frames or while the device is destroyed), the final
//! frame holds no non-finite pixel, and the C heap's bytes in use (`mallinfo2`, sampled every
//! 25 frames) show no slope beyond their own noise. (It once grew ~2 MB a frame: lavapipe
//! re-specialized and recompiled the hair fragment shader and the particles' vertex shaders
//! every frame because their control flow read frame-block uniforms; they now select instead
//! of branching on those, docs/checks.md "Soak".)
mod support;
use whiteout_engine::capture::{decode_hdr, CapturedFrame};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Target};
use whiteout_engine::memory;
use whiteout_engine::renderer::{Renderer, SceneObjects};

/// Frames between samples, and frames in all.
const EVERY: u32 = 25;
const FRAMES: u32 = 1000;

/// Resident set size, bytes (`/proc/self/statm`'s second field, in pages): printed, not bounded.
fn rss() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    frame: u32,
    /// The least of the C heap's bytes in use (`memory::host_heap_in_use_bytes`, glibc's
    /// `mallinfo2`) after each of the [`EVERY`] frames up to this one. A leak stays, so it
    /// raises every frame's reading and the least with them; memory a frame has not handed
    /// back yet when its fence signals does not (lavapipe's queue thread frees a submission's
    /// working memory on its own time: one reading right after a fence held 22 MB more than
    /// its neighbours).
    heap: u64,
    rss: u64,
    gpu_allocations: usize,
}

/// `frames` frames of whiteout under validation, checked for messages, GPU allocations and
/// the last frame's finiteness; returns a sample every [`EVERY`] frames after warm-up
/// ([`warm_up_frames`]).
/// `leak` bytes are leaked each frame (0 but in the leak check's own run).
fn soak(frames: u32, leak: usize) -> Vec<Sample> {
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
    let warm = warm_up_frames(&scene);
    let mut samples = Vec::with_capacity((frames / EVERY) as usize + 1);
    let mut least = u64::MAX;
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
        if leak > 0 {
            std::hint::black_box(Box::leak(vec![k as u8; leak].into_boxed_slice()));
        }
        if k + 1 > warm - EVERY {
            least = least.min(memory::host_heap_in_use_bytes());
        }
        if k + 1 >= warm && (k + 1) % EVERY == 0 {
            samples.push(Sample { frame: k + 1, heap: least, rss: rss(), gpu_allocations: allocations(&ctx) });
            least = u64::MAX;
        }
    }
    let frame = CapturedFrame { width: w, height: h, ldr: readbacks.ldr.read_bytes().unwrap(), hdr: decode_hdr(&readbacks.hdr.read_bytes().unwrap(), scene.scene_colour) };
    let heap: Vec<String> = samples.iter().map(|s| format!("{}:{}", s.frame, s.heap)).collect();
    eprintln!("soak heap bytes in use (frame:bytes): {}", heap.join(" "));
    let (first, last) = (samples[0], samples[samples.len() - 1]);
    eprintln!("soak resident size (not bounded): {:.1} MB at frame {}, {:.1} MB at frame {}", first.rss as f64 / 1e6, first.frame, last.rss as f64 / 1e6, last.frame);
    let counts = ctx.validation_counts();
    assert_eq!((counts.errors, counts.warnings), (0, 0), "{:#?}", ctx.validation_messages());
    assert_eq!(frame.nonfinite_pixels(), 0, "non-finite pixels in the last frame");
    assert!(samples.iter().all(|s| s.gpu_allocations == first.gpu_allocations), "GPU allocations grew after warm-up: {samples:?}");
    drop((readbacks, r));
    objects.destroy(&ctx);
    support::finish_clean(ctx);
    samples
}

/// The leak the soak must see: 1 KiB a frame (issue 26).
const LEAK_TO_SEE: f64 = 1024.0;

/// Flat host memory after warm-up: the least-squares slope of the C heap's bytes in use over
/// the samples stays under the bound their own residuals set (`growth::Fit::noise_bound`), and
/// that bound is below 1 KiB a frame, so a leak that size could not pass. Warm-up is one loop
/// of the showcase's shots (every shot and cut visited) rounded up to a sample.
#[test]
fn a_thousand_whiteout_frames_stay_clean_finite_and_flat() {
    // Read by this harness only: the leak check's own run (docs/checks.md "Soak").
    let leak = std::env::var("WHITEOUT_SOAK_LEAK_BYTES").map_or(0, |v| v.parse().expect("WHITEOUT_SOAK_LEAK_BYTES: a byte count"));
    let samples = soak(FRAMES, leak);
    let points: Vec<(f64, f64)> = samples.iter().map(|s| (s.frame as f64, s.heap as f64)).collect();
    let f = growth::fit(&points);
    eprintln!("soak heap slope {:.1} B/frame, noise bound {:.1} B/frame (se {:.2}, rho {:.2}, {} samples)", f.slope, f.noise_bound(), f.se, f.rho, f.n);
    assert!(f.noise_bound() < LEAK_TO_SEE, "too noisy to see a 1 KiB-a-frame leak: {f:?}");
    assert!(!f.leaks(), "host memory grows {:.1} B a frame after warm-up, above its noise bound {:.1}: {f:?}", f.slope, f.noise_bound());
}

/// Frames of the showcase's shots, looped, before the first sample: one whole loop, rounded up
/// to a multiple of [`EVERY`].
fn warm_up_frames(scene: &whiteout_engine::scene::Scene) -> u32 {
    let loop_frames = (scene.shots.iter().map(|s| s.duration as f64).sum::<f64>() * 30.0).ceil() as u32;
    loop_frames.div_ceil(EVERY).max(1) * EVERY
}

/// The heap samples of one clean run (frames 250–1000 of 2026-12-22), and the same run with a
/// leak added: the verdict passes the first, fails it with 1 KiB a frame (and with 64 B),
/// passes a bounded swing as large as the run's, and fails that swing over a lumpy leak.
#[test]
fn the_slope_check_tells_a_leak_from_the_noise() {
    let clean = RECORDED.iter().map(|&(f, b)| (f as f64, b as f64)).collect::<Vec<_>>();
    let with = |leak: f64| clean.iter().map(|&(x, y)| (x, y + leak * x)).collect::<Vec<_>>();
    let f = growth::fit(&clean);
    assert!(!f.leaks() && f.noise_bound() < LEAK_TO_SEE, "{f:?}");
    for leak in [LEAK_TO_SEE, 64.0] {
        let g = growth::fit(&with(leak));
        assert!(g.leaks(), "{leak} B a frame passed: {g:?}");
        assert!((g.slope - f.slope - leak).abs() < 1e-6, "the leak is the slope's change");
    }
    // A swing of ±10 kB with the showcase's period, no trend: noise, not growth.
    let swing: Vec<(f64, f64)> = (10..=40).map(|k| (k as f64 * 25.0, 1.7e8 + 1e4 * (k as f64 * 25.0 * std::f64::consts::TAU / 240.0).sin())).collect();
    assert!(!growth::fit(&swing).leaks(), "{:?}", growth::fit(&swing));
    // The same swing over a leak of 1 KiB a frame taken in 100 KiB lumps: a leak.
    let lumps: Vec<(f64, f64)> = swing.iter().map(|&(x, y)| (x, y + (x / 100.0).floor() * 100.0 * LEAK_TO_SEE)).collect();
    assert!(growth::fit(&lumps).leaks(), "{:?}", growth::fit(&lumps));
}

/// The least-squares line through the samples, and what their own scatter says about its slope.
mod growth {
    /// A fitted line's slope (bytes a frame), the standard error of that slope from the
    /// residuals (ordinary least squares: se² = Σr² / (n − 2) / Σ(x − x̄)²), and the residuals'
    /// lag-one autocorrelation ρ.
    #[derive(Clone, Copy, Debug)]
    pub struct Fit {
        pub slope: f64,
        pub se: f64,
        pub rho: f64,
        pub n: usize,
    }

    pub fn fit(points: &[(f64, f64)]) -> Fit {
        let n = points.len();
        assert!(n >= 4, "a slope and its error need 4 points");
        let nf = n as f64;
        let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / nf, points.iter().map(|p| p.1).sum::<f64>() / nf);
        let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let slope = sxy / sxx;
        let r: Vec<f64> = points.iter().map(|p| p.1 - my - slope * (p.0 - mx)).collect();
        let ss: f64 = r.iter().map(|x| x * x).sum();
        let rho = if ss > 0.0 { r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss } else { 0.0 };
        Fit { slope, se: (ss / (nf - 2.0) / sxx).sqrt(), rho, n }
    }

    /// Student's t quantile for `df` degrees of freedom at the one-sided level whose normal
    /// quantile is `z` (Cornish–Fisher expansion to 1/df², Abramowitz & Stegun 26.7.5: within
    /// 0.002 of the tables from df = 10 at z = 3.09).
    fn student_t(z: f64, df: f64) -> f64 {
        z + (z.powi(3) + z) / (4.0 * df) + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * df * df)
    }

    /// One-sided 0.1 % (the normal quantile 3.0902): the soak's false-alarm rate a run.
    const Z_999: f64 = 3.0902;

    impl Fit {
        /// The slope that noise alone stays under (one-sided 0.1 %): t·se, with se widened by
        /// √((1+ρ)/(1−ρ)) and the degrees of freedom cut to n·(1−ρ)/(1+ρ) − 2 for residuals
        /// that follow each other (the effective sample size of an AR(1) series).
        pub fn noise_bound(&self) -> f64 {
            let rho = self.rho.clamp(0.0, 0.9);
            let widen = ((1.0 + rho) / (1.0 - rho)).sqrt();
            let df = (self.n as f64 * (1.0 - rho) / (1.0 + rho) - 2.0).max(2.0);
            student_t(Z_999, df) * self.se * widen
        }

        /// Growth beyond the noise is a leak.
        pub fn leaks(&self) -> bool {
            self.slope > self.noise_bound()
        }
    }
}

/// (frame, heap bytes in use) of a clean run, frames 250–1000 (printed by the soak).
const RECORDED: [(u32, u64); 31] = [
    (250, 170409920), (275, 170409984), (300, 170410592), (325, 170409888), (350, 170410128), (375, 170416912), (400, 170406976), (425, 170417600),
    (450, 170409104), (475, 170418848), (500, 170421264), (525, 170421120), (550, 170421568), (575, 170421760), (600, 170421600), (625, 170411600),
    (650, 170422688), (675, 170413056), (700, 170423040), (725, 170410960), (750, 170411504), (775, 170411136), (800, 170411072), (825, 170410976),
    (850, 170415168), (875, 170406208), (900, 170416288), (925, 170406096), (950, 170416912), (975, 170421344), (1000, 170421632),
];
