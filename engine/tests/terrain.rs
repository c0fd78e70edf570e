//! The terrain shader's material (`glsl/include/terrain_blend.glsl`, evaluated by
//! `debug/terrain_material.comp`) and the snow cover (`glsl/include/snow.glsl`, by
//! `debug/snow_cover.comp`) against their f64 twins at random sample points and at the
//! thresholds, and snow that depends on the simulated time only (a capture at frame k equals
//! one that starts there), under validation. (Which scenes draw the terrain:
//! `scene_passes.rs`; its mesh and height map: the module's unit tests.)
mod support;
use ash::vk;
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::techniques::terrain::blend::{material_f64, BlendParams};

#[repr(C)]
#[derive(Clone, Copy)]
struct Push {
    params: [f32; 4],
    count: u32,
    pad: [u32; 3],
}

/// f32's unit roundoff.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// The GPU's error on (snow, bumpy), from the order of operations the twin shares (inputs and
/// knobs are f32 values on both sides, so only the arithmetic differs):
/// * a smoothstep: t = (x − e0)/(e1 − e0) is two subtractions (u each) and a division (Vulkan
///   allows 2.5 ulp), so t errs by ≤ 4.5u·t; s(t) = t²(3 − 2t) has |ds/dt| ≤ 1.5, so that is
///   ≤ 6.75u, and the polynomial's own three roundings add ≤ 4u: 11u for s ≤ 1;
/// * the slope × altitude product: 2 · 11u + u = 23u;
/// * each override step `snow += (1 − snow)·c` carries the error with a factor 1 − c ≤ 1 and
///   adds ≤ 3u (subtract, multiply, add), and the rock step `snow *= 1 − g` ≤ 2u: 8u.
/// So snow errs by ≤ 31u; bumpy (three steps from an exact 1) by ≤ 9u. One bound of 32u.
const TOLERANCE: f64 = 32.0 * U;

#[test]
fn the_terrain_material_matches_its_f64_twin() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let p = BlendParams { slope_snow: 0.88f32 as f64, slope_rock: 0.7f32 as f64, snow_line: 0.45f32 as f64, snow_fade: 0.1f32 as f64 };
    let mut rng = whiteout_engine::rng::XorShift64(0x7e44a1);
    let mut samples: Vec<[f32; 8]> = (0..20_000)
        .map(|k| {
            // Half the points paint-free (the slope blend alone), half painted.
            let paint = |r: &mut whiteout_engine::rng::XorShift64| if k % 2 == 0 { 0.0 } else { r.next_f32() };
            [rng.next_f32(), rng.next_f32(), paint(&mut rng), paint(&mut rng), paint(&mut rng), 0.0, 0.0, 0.0]
        })
        .collect();
    // The thresholds themselves, and the corners of the paint cube.
    for up in [0.0, 0.7, 0.88, 1.0] {
        for h in [0.0, 0.35, 0.45, 0.55, 1.0] {
            for c in 0..8 {
                samples.push([up, h, (c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32, 0.0, 0.0, 0.0]);
            }
        }
    }
    let slot = |b| SlotDesc { binding: b, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
    let pipeline = ctx.compute_pipeline("terrain_material_test", whiteout_spirv::get("debug/terrain_material.comp").unwrap(), &[slot(0), slot(1)], std::mem::size_of::<Push>() as u32).unwrap();
    let input = support::storage(&ctx, "terrain_samples", &samples);
    let n = samples.len() as u32;
    let push = Push { params: [p.slope_snow as f32, p.slope_rock as f32, p.snow_line as f32, p.snow_fade as f32], count: n, pad: [0; 3] };
    let got = support::floats(&support::run_compute(&ctx, pipeline, &[(0, input.buffer)], 1, n as u64 * 8, push, [n.div_ceil(64), 1, 1]));
    let mut worst = 0.0f64;
    for (k, s) in samples.iter().enumerate() {
        let want = material_f64(s[0] as f64, s[1] as f64, [s[2] as f64, s[3] as f64, s[4] as f64], &p);
        let (snow, bumpy) = (got[2 * k] as f64, got[2 * k + 1] as f64);
        let err = (snow - want.snow).abs().max((bumpy - want.bumpy).abs());
        worst = worst.max(err);
        assert!(err <= TOLERANCE, "sample {k} {s:?}: GPU ({snow}, {bumpy}), twin {want:?}, tolerance {TOLERANCE:e}");
    }
    eprintln!("{} samples: worst error {worst:.3e} (tolerance {TOLERANCE:.3e})", samples.len());
    input.destroy(&ctx);
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}

/// The snow cover's GPU error: t = (up − SLIDE)/(REST − SLIDE) errs by ≤ 4.5u·t (two
/// subtractions, a 2.5-ulp division), so the smoothstep `hold` by ≤ 1.5·4.5u + 4u = 10.75u;
/// 2·amount·up by ≤ 2u (the factor 2 is exact); their product adds u: ≤ 14u. Bound 16u.
const COVER_TOLERANCE: f64 = 16.0 * U;

#[test]
fn the_snow_cover_matches_its_f64_twin() {
    use whiteout_engine::techniques::snow::{cover_f64, REST, SLIDE};
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut rng = whiteout_engine::rng::XorShift64(0x5a0f);
    let mut samples: Vec<[f32; 2]> = (0..20_000).map(|_| [rng.signed_f32(), rng.next_f32() * 1.2]).collect();
    for up in [-1.0, 0.0, SLIDE as f32, REST as f32, 1.0] {
        for a in [0.0, 0.25, 0.5, 1.0] {
            samples.push([up, a]);
        }
    }
    let slot = |b| SlotDesc { binding: b, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
    let pipeline = ctx.compute_pipeline("snow_cover_test", whiteout_spirv::get("debug/snow_cover.comp").unwrap(), &[slot(0), slot(1)], 4).unwrap();
    let input = support::storage(&ctx, "snow_samples", &samples);
    let n = samples.len() as u32;
    let got = support::floats(&support::run_compute(&ctx, pipeline, &[(0, input.buffer)], 1, n as u64 * 4, n, [n.div_ceil(64), 1, 1]));
    let mut worst = 0.0f64;
    for (k, s) in samples.iter().enumerate() {
        let want = cover_f64(s[0] as f64, s[1] as f64);
        let err = (got[k] as f64 - want).abs();
        worst = worst.max(err);
        assert!(err <= COVER_TOLERANCE, "sample {k} {s:?}: GPU {}, twin {want}", got[k]);
        if s[0] <= 0.0 {
            assert_eq!(got[k], 0.0, "a vertical or downward face gets no snow");
        }
    }
    eprintln!("{} snow samples: worst error {worst:.3e} (tolerance {COVER_TOLERANCE:.3e})", samples.len());
    input.destroy(&ctx);
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}

/// Snow accumulates from the simulated time alone: frame k captured on its own (a cold start
/// at t = k / fps) and as the last of k + 1 frames give the same image, and the snow shows
/// (the frame differs from one without snow).
#[test]
fn a_snowy_capture_at_frame_k_is_the_same_from_a_cold_start() {
    use whiteout_engine::capture::{render_frames, CaptureRequest};
    let text = r#"
[scene]
name = "snowfall"
background = [0.2, 0.25, 0.3]
ambient = [0.3, 0.32, 0.35]
[[mesh]]
name = "ground"
plane = { size = 6.0 }
albedo = [0.2, 0.18, 0.15]
[[mesh]]
name = "torus"
torus = { major = 0.6, minor = 0.25 }
albedo = [0.5, 0.1, 0.1]
[[instance]]
mesh = "ground"
translation = [0.0, -0.6, 0.0]
[[instance]]
mesh = "torus"
rotation_deg = [90.0, 0.0, 0.0]
[[camera]]
name = "c"
position = [0.0, 1.5, 3.0]
target = [0.0, -0.2, 0.0]
[[light]]
kind = "directional"
direction = [0.3, 0.9, 0.2]
color = [2.0, 2.0, 2.0]
[[shot]]
name = "s"
camera = "c"
duration = 10.0
tone = { operator = "curve" }
[snow]
start = 0.0
rate = 0.08
"#;
    let scene = whiteout_engine::scene::Scene::parse("snowfall.toml", text, std::path::Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let k = 150u32;
    let base = CaptureRequest::new(scene.clone(), 96, 64);
    let fps = base.fps;
    let warm = render_frames(&ctx, &CaptureRequest { frames: k + 1, ..base.clone() }).unwrap().0;
    let cold = render_frames(&ctx, &CaptureRequest { frames: 1, time: Some(k as f64 / fps), ..base.clone() }).unwrap().0;
    assert!(warm.ldr == cold.ldr, "frame {k} differs between a cold start and {} frames", k + 1);
    let mut bare = scene;
    bare.snow = None;
    let none = render_frames(&ctx, &CaptureRequest { frames: 1, time: Some(k as f64 / fps), ..CaptureRequest::new(bare, 96, 64) }).unwrap().0;
    let changed = none.ldr.chunks_exact(4).zip(cold.ldr.chunks_exact(4)).filter(|(a, b)| a != b).count();
    assert!(changed > 500, "the snow changed only {changed} pixels");
    support::finish_clean(ctx);
}
