//! The `sky` pass against its f64 CPU twin (`techniques::sky::twin::SkyTwin`, built from the
//! EXR file by its own decode, not from the texels the pass uploaded): every pixel of a frame
//! showing only the sky, under validation.
mod support;
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;

#[test]
fn sky_pixels_match_the_f64_twin() {
    let text = r#"
[scene]
name = "sky"
[sky]
exr = "/usr/share/blender/datafiles/studiolights/world/courtyard.exr"
intensity = 0.5
extract_sun = false
[[camera]]
name = "c"
position = [0.0, 0.0, 0.0]
target = [0.3, 0.2, -1.0]
fov_deg = 70.0
"#;
    let scene = Scene::parse("sky.toml", text, Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (w, h) = (96u32, 54u32);
    let req = CaptureRequest::new(scene.clone(), w, h);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let exr = Path::new("/usr/share/blender/datafiles/studiolights/world/courtyard.exr");
    let sky = whiteout_engine::techniques::sky::twin::SkyTwin::from_exr(exr, 0.5).unwrap_or_else(|e| panic!("{e} (install blender-data)"));
    let (sky_w, sky_h) = sky.size();
    // Each pixel's direction from the camera's own definition in f64 (`support::camera_ray`),
    // not from the matrix the GPU is given: the host builds that matrix in f32 (look-at and
    // projection, each entry within ~8 u of its f64 value), which turns a direction by well
    // under 1e-6 rad, below a thousandth of the atan/acos allowance below (~7.7e-4 rad).
    let cam = &scene.cameras[0];
    // Bilinear weights are quantised to subTexelPrecisionBits. Vulkan allows atan and acos an
    // error of 4096 ulp (spec, "Precision of SPIR-V instructions"): at most 4096 · ulp_f32(π)
    // radians, which moves the sample by that much of the map's 2π (u) or π (v) span.
    let weight_step = 2f64.powi(-(ctx.properties.limits.sub_texel_precision_bits as i32));
    let angle_error = 4096.0 * (std::f64::consts::PI * f64::from(f32::EPSILON) / 2.0);
    let texel_error = (angle_error / std::f64::consts::TAU * sky_w as f64).max(angle_error / std::f64::consts::PI * sky_h as f64);
    let mut worst = 0.0f64;
    for j in 0..h {
        for i in 0..w {
            let dir = support::camera_ray(cam.position, cam.target, cam.fov_deg, (w, h), (i as f64 + 0.5, j as f64 + 0.5));
            let (want, spread) = sky.radiance_f64(dir);
            let got = &frame.hdr[((j * w + i) * 4) as usize..][..3];
            for c in 0..3 {
                let g = got[c].to_f64();
                // Filtering: each of the two weights may be off by a step, and the sample point by
                // the angle error, times the texels' spread. The float16 target: Vulkan leaves
                // f32 → f16 rounding to the implementation (nearest or toward zero), so one ulp,
                // 2^-10 relative.
                let tolerance = spread * (2.0 * weight_step + texel_error) + want[c].abs() * 2f64.powi(-10) + 1e-6;
                worst = worst.max((g - want[c]).abs() / tolerance);
                assert!((g - want[c]).abs() <= tolerance, "pixel ({i},{j}) channel {c}: GPU {g}, CPU {}, tolerance {tolerance}", want[c]);
            }
        }
    }
    eprintln!("worst error / tolerance: {worst:.3}");
    support::finish_clean(ctx);
}

/// The twin's float16 rounding (worked on the f64 exponent) against the half crate's
/// conversion, over normals, subnormals, ties and the clamp.
#[test]
fn the_twins_float16_rounding_is_the_formats() {
    use whiteout_engine::techniques::sky::twin::float16_stored;
    let mut x = 1e-9f64;
    let mut checked = 0;
    while x < 70000.0 {
        for v in [x, x * (1.0 + 2f64.powi(-11)), x * (1.0 - 2f64.powi(-12))] {
            let want = half::f16::from_f64(v.min(65504.0)).to_f64();
            assert_eq!(float16_stored(v), want, "{v}");
            checked += 1;
        }
        x *= 1.0137;
    }
    // Exact ties between two float16 values round to the even one.
    for (v, want) in [(1.0 + 2f64.powi(-11), 1.0), (1.0 + 3.0 * 2f64.powi(-11), 1.0 + 2f64.powi(-9)), (2f64.powi(-25), 0.0), (3.0 * 2f64.powi(-25), 2f64.powi(-23))] {
        assert_eq!(float16_stored(v), want, "tie {v}");
    }
    assert_eq!([float16_stored(f64::NAN), float16_stored(f64::INFINITY), float16_stored(-3.0), float16_stored(1e6)], [0.0, 0.0, 0.0, 65504.0]);
    assert!(checked > 3000, "{checked}");
}
