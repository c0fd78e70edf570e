//! The smoke scene through the render graph, on the GPU, under validation with
//! synchronization validation: zero messages, no non-finite pixels, and the display encode
//! matching its f64 CPU twin.
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::display::encode_pixel_f64;

fn request(frames: u32) -> CaptureRequest {
    CaptureRequest { frames, ..CaptureRequest::new(smoke_scene(), 160, 90) }
}

#[test]
fn smoke_frames_run_with_zero_validation_messages() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (frame, stats) = render_frames(&ctx, &request(3)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings), (0, 0), "{:#?}", ctx.validation_messages());
    assert_eq!(frame.nonfinite_pixels(), 0);
    assert_eq!(stats.passes, ["forward", "encode_srgb", "readback_ldr", "readback_hdr"]);
    assert!(stats.pass_gpu_ms.values().all(|ms| ms.is_finite() && *ms >= 0.0));
    // The torus is lit: some pixels are far brighter than the background clear colour.
    let bright = frame.ldr.chunks_exact(4).filter(|p| p[0] > 150).count();
    assert!(bright > 100, "only {bright} bright pixels: the mesh did not draw");
}

/// The GPU computes in f32 and converts to UNORM8 with round-to-nearest (Vulkan allows the
/// conversion 0.6 ULP of slack). A value within f32 error of a rounding midpoint can thus land
/// on either neighbour: the bound is 1 code value, and anything more is a real difference.
#[test]
fn encode_srgb_matches_f64_twin_within_one_code_value() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (frame, _) = render_frames(&ctx, &request(1)).unwrap();
    let mut worst = 0i32;
    for (hdr, ldr) in frame.hdr.chunks_exact(4).zip(frame.ldr.chunks_exact(4)) {
        let want = encode_pixel_f64([hdr[0].to_f64(), hdr[1].to_f64(), hdr[2].to_f64()]);
        for c in 0..4 {
            worst = worst.max((want[c] as i32 - ldr[c] as i32).abs());
        }
    }
    assert!(worst <= 1, "encode_srgb differs from its f64 twin by {worst} code values");
    assert_eq!(ctx.validation_counts().errors, 0, "{:?}", ctx.validation_messages());
}

#[test]
fn simulated_time_makes_frames_deterministic() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let a = render_frames(&ctx, &CaptureRequest { time: Some(1.25), ..request(1) }).unwrap().0;
    let b = render_frames(&ctx, &CaptureRequest { time: Some(1.25), ..request(2) }).unwrap().0;
    let c = render_frames(&ctx, &CaptureRequest { time: Some(0.0), ..request(1) }).unwrap().0;
    assert_eq!(a.ldr, b.ldr, "the same simulated time must give the same frame");
    assert_ne!(a.ldr, c.ldr, "the torus rotates with time");
}

fn smoke_scene() -> whiteout_engine::scene::Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/smoke.toml");
    whiteout_engine::scene::Scene::load(&p).unwrap()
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
    assert_eq!(ctx.validation_counts().errors, 0, "{:?}", ctx.validation_messages());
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
    assert_eq!(ctx.validation_counts().errors, 0, "{:?}", ctx.validation_messages());
}
