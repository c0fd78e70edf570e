//! The forward pass's shading against its f64 CPU twin (`brdf_cos_f64`): a ground plane under
//! one directional light, seen from above, so every pixel has the same normal and light but
//! its own view vector (specular varies across the frame). Under validation.
mod support;
use glam::{DVec3, DVec4};
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::forward::{brdf_cos_f64, view_proj};

const ALBEDO: [f64; 3] = [0.6, 0.5, 0.4];
const ROUGHNESS: f64 = 0.35;
const E: [f64; 3] = [3.0, 2.5, 2.0];

#[test]
fn forward_shading_matches_the_f64_brdf() {
    let text = format!(
        r#"
[scene]
name = "brdf"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "ground"
plane = {{ size = 40.0 }}
albedo = [{}, {}, {}]
roughness = {ROUGHNESS}
[[instance]]
mesh = "ground"
[[camera]]
name = "c"
position = [0.0, 2.0, 1.0]
target = [0.0, 0.0, -1.0]
fov_deg = 50.0
[[light]]
kind = "directional"
direction = [0.3, 0.8, -0.5]
color = [{}, {}, {}]
"#,
        ALBEDO[0], ALBEDO[1], ALBEDO[2], E[0], E[1], E[2]
    );
    let scene = Scene::parse("brdf.toml", &text, Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (w, h) = (64u32, 40u32);
    let req = CaptureRequest::new(scene.clone(), w, h);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let cam = &scene.cameras[0];
    let inv = view_proj(cam, w as f32 / h as f32).as_dmat4().inverse();
    let eye = DVec3::from(cam.position.map(f64::from));
    let l = DVec3::from(scene.lights[0].direction.unwrap().map(f64::from));
    let (mut compared, mut worst) = (0, 0.0f64);
    for j in 0..h {
        for i in 0..w {
            // The plane point seen through the pixel centre.
            let at = |z: f64| {
                let p = inv * DVec4::new((i as f64 + 0.5) / w as f64 * 2.0 - 1.0, (j as f64 + 0.5) / h as f64 * 2.0 - 1.0, z, 1.0);
                p.truncate() / p.w
            };
            let (near, far) = (at(0.0), at(1.0));
            let d = far - near;
            if d.y >= -1e-6 {
                continue; // above the horizon: background
            }
            let p = near + d * (-near.y / d.y);
            if p.x.abs() > 19.0 || p.z.abs() > 19.0 || (p - eye).length() > 45.0 {
                continue; // near the plane's edge or the far plane
            }
            let f = brdf_cos_f64(DVec3::Y, l, (eye - p).normalize(), ALBEDO, ROUGHNESS);
            let got = &frame.hdr[((j * w + i) * 4) as usize..][..3];
            for c in 0..3 {
                let want = f[c] * E[c];
                // f32 shading (pow, divisions, normalisations: a few hundred ulp at most, 2^-14
                // relative is generous for that) and the float16 target (one ulp, 2^-10 relative:
                // Vulkan leaves the rounding mode to the implementation).
                let tolerance = want * (2f64.powi(-10) + 2f64.powi(-14)) + 1e-6;
                let err = (got[c].to_f64() - want).abs();
                worst = worst.max(err / tolerance);
                assert!(err <= tolerance, "pixel ({i},{j}) channel {c}: GPU {}, CPU {want}", got[c].to_f64());
            }
            compared += 1;
        }
    }
    eprintln!("compared {compared} pixels; worst error / tolerance {worst:.3}");
    assert!(compared > 1000, "only {compared} pixels compared");
    support::finish_clean(ctx);
}
