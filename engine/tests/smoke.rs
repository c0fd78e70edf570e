//! The smoke scene through the render graph, on the GPU, under validation with
//! synchronization validation: zero messages, no non-finite pixels, and the display encode
//! matching its f64 CPU twin.
mod support;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::display::encode_pixel_f64;
use whiteout_engine::scene::ToneOperator;
use whiteout_engine::techniques::tonemap::{histogram::BinLayout, tonemap_pixel_f64, ShotTone};

fn request(frames: u32) -> CaptureRequest {
    CaptureRequest { frames, ..CaptureRequest::new(smoke_scene(), 160, 90) }
}

#[test]
fn smoke_frames_run_with_zero_validation_messages() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (frame, stats) = render_frames(&ctx, &request(3)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings), (0, 0), "{:#?}", ctx.validation_messages());
    assert_eq!(frame.nonfinite_pixels(), 0);
    // The curve operator needs no histogram: the scene pays for the tone map it uses.
    assert_eq!(stats.passes, ["forward", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]);
    assert!(stats.pass_gpu_ms.values().all(|ms| ms.is_finite() && *ms >= 0.0));
    // The torus is lit: some pixels are far brighter than the background clear colour.
    let bright = frame.ldr.chunks_exact(4).filter(|p| p[0] > 150).count();
    assert!(bright > 100, "only {bright} bright pixels: the mesh did not draw");
    support::finish_clean(ctx);
}

/// The GPU computes in f32 and converts to UNORM8 with round-to-nearest (Vulkan allows the
/// conversion 0.6 ULP of slack). A value within f32 error of a rounding midpoint can thus land
/// on either neighbour: the bound is 1 code value, and anything more is a real difference.
/// The tone map's float16 output adds at most 2^−11 relative, under 0.06 code values (the
/// sRGB curve's x·dE/dx ≤ 0.44 · 255). The twin is the encode of the tone map's twin.
#[test]
fn encode_srgb_matches_f64_twin_within_one_code_value() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let req = request(1);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let shot = ShotTone::from_shot(&req.scene.shots[0]);
    let layout = BinLayout::default();
    let mut worst = 0i32;
    for (i, (hdr, ldr)) in frame.hdr.chunks_exact(4).zip(frame.ldr.chunks_exact(4)).enumerate() {
        let (x, y) = ((i % 160) as f64, (i / 160) as f64);
        let uv = [(x + 0.5) / 160.0, (y + 0.5) / 90.0];
        let display = tonemap_pixel_f64([hdr[0].to_f64(), hdr[1].to_f64(), hdr[2].to_f64()], &shot, &layout, &[0.0; 128], None, uv);
        let want = encode_pixel_f64(display);
        for c in 0..4 {
            worst = worst.max((want[c] as i32 - ldr[c] as i32).abs());
        }
    }
    assert!(worst <= 1, "encode_srgb differs from its f64 twin by {worst} code values");
    support::finish_clean(ctx);
}

#[test]
fn simulated_time_makes_frames_deterministic() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let a = render_frames(&ctx, &CaptureRequest { time: Some(1.25), ..request(1) }).unwrap().0;
    let b = render_frames(&ctx, &CaptureRequest { time: Some(1.25), ..request(2) }).unwrap().0;
    let c = render_frames(&ctx, &CaptureRequest { time: Some(0.0), ..request(1) }).unwrap().0;
    assert_eq!(a.ldr, b.ldr, "the same simulated time must give the same frame");
    assert_ne!(a.ldr, c.ldr, "the torus rotates with time");
    support::finish_clean(ctx);
}

/// The smoke scene with its tone map made the identity for display values: the `curve`
/// operator with the identity curve at exposure 0 maps a pixel of luminance ≤ 1 to itself
/// (`tonemap_pixel_f64`), so these tests reason about the display encode and the scene's
/// radiance directly. The tone map has tests of its own (tests/tonemap.rs).
fn smoke_scene() -> whiteout_engine::scene::Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/smoke.toml");
    let mut scene = whiteout_engine::scene::Scene::load(&p).unwrap();
    for s in &mut scene.shots {
        s.tone.operator = ToneOperator::Curve;
        s.tone.curve = identity_curve();
        s.exposure = 0.0;
    }
    scene
}

fn identity_curve() -> whiteout_engine::scene::Curve {
    whiteout_engine::scene::Curve { p0: [0.0, 0.0], p1: [0.25, 0.25], p4: [0.75, 0.75], p5: [1.0, 1.0], s2: 0.25, s3: 0.75 }
}

/// Dense shot fog: every pixel the torus covers becomes the fog colour (the clear colour
/// behind it is not fogged), so the encoded frame holds exactly two colours.
#[test]
fn dense_fog_turns_geometry_into_fog_colour() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut req = request(1);
    req.scene.shots[0].fog = Some(whiteout_engine::scene::Fog { color: [0.5, 0.5, 0.5], density: 1e4, start: 0.0 });
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let fog = encode_pixel_f64([0.5; 3]);
    let background = encode_pixel_f64(req.scene.background.map(f64::from));
    let mut fogged = 0;
    for p in frame.ldr.chunks_exact(4) {
        let near = |want: [u8; 4]| (0..3).all(|c| (p[c] as i32 - want[c] as i32).abs() <= 1);
        // MSAA edges blend the two colours; interior pixels are one or the other.
        if near(fog) {
            fogged += 1;
        } else {
            assert!((0..3).all(|c| p[c] <= fog[c].max(background[c]) + 1), "a pixel escaped the fog: {p:?}");
        }
    }
    assert!(fogged > 1000, "only {fogged} fogged pixels");
    support::finish_clean(ctx);
}

/// A shot script drives the frame: a script that turns every light off and moves the camera
/// changes the capture, and one that fails keeps the last good values (here: none yet, so the
/// scene file's), with the capture still clean.
#[test]
fn shot_script_sets_light_intensity_and_camera() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let dir = std::env::temp_dir().join(format!("whiteout-shot-script-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dark = dir.join("dark.lua");
    std::fs::write(&dark, "function update(t)\n  return { light_intensity = 0.0, camera_position = { 0.0, 0.8, 6.0 } }\nend\n").unwrap();
    let broken = dir.join("broken.lua");
    std::fs::write(&broken, "function update(t)\n  return os.time()\nend\n").unwrap();
    let plain = render_frames(&ctx, &request(1)).unwrap().0;
    let mut req = request(1);
    req.scene.shots[0].script = Some(dark);
    let scripted = render_frames(&ctx, &req).unwrap().0;
    let bright = |f: &whiteout_engine::capture::CapturedFrame| f.ldr.chunks_exact(4).filter(|p| p[0] > 150).count();
    assert!(bright(&plain) > 100);
    assert_eq!(bright(&scripted), 0, "lights off: nothing is brightly lit");
    req.scene.shots[0].script = Some(broken);
    let kept = render_frames(&ctx, &req).unwrap().0;
    assert_eq!(kept.ldr, plain.ldr, "a failing script leaves the scene file's values");
    support::finish_clean(ctx);
}

/// A float32 scene colour (`[scene] scene_colour = "fp32"`) renders through the same graph
/// under validation, and differs from the float16 frame only by float16's rounding: 2^−11
/// relative, under 0.06 sRGB code values, so at most 1 after the encode's own rounding.
#[test]
fn a_float32_scene_colour_matches_the_float16_frame_within_one_code_value() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let half = render_frames(&ctx, &request(1)).unwrap().0;
    let mut req = request(1);
    req.scene.scene_colour = whiteout_engine::scene::SceneColour::Fp32;
    let (full, stats) = render_frames(&ctx, &req).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings), (0, 0), "{:#?}", ctx.validation_messages());
    assert_eq!(full.nonfinite_pixels(), 0);
    let worst = half.ldr.iter().zip(&full.ldr).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(worst <= 1, "fp32 and fp16 frames differ by {worst} code values");
    assert!(full.ldr.chunks_exact(4).filter(|p| p[0] > 150).count() > 100, "the fp32 frame drew the torus");
    support::finish_clean(ctx);
}
