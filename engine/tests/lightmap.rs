//! Light maps on the GPU: the procedural room drawn with a light map of one constant per face
//! shows each face's own constant (times the albedo) and nothing else lights it; the built-in
//! room's baked light map is reproducible from its f64 bake.
mod support;
use glam::DVec3;
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::lighting::lightmap::{bake_point_light_f64, constant_tiles, write_exr};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::forward::LIGHTMAP_SIZE;

/// The forward shader's constant albedo (`glsl/forward/lit.frag`).
const ALBEDO: [f64; 3] = [0.72, 0.18, 0.16];
/// Floor, ceiling, left, right, back: float16-exact values.
const FACES: [[f64; 3]; 5] = [[0.5, 0.25, 0.125], [0.25, 0.5, 0.125], [0.125, 0.25, 0.5], [0.5, 0.5, 0.25], [0.25, 0.125, 0.5]];

#[test]
fn each_face_of_the_room_samples_its_own_light_map_tile() {
    let dir = std::env::temp_dir().join(format!("whiteout-lightmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = LIGHTMAP_SIZE;
    write_exr(&dir.join("tiles.exr"), &constant_tiles(FACES, w, h), w, h).unwrap();
    let text = r#"
[scene]
name = "room"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "room"
room = { size = 4.0 }
lightmap = "tiles.exr"
[[instance]]
mesh = "room"
[[camera]]
name = "c"
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_deg = 60.0
"#;
    let scene = Scene::parse("room.toml", text, &dir).unwrap();
    let (width, height) = (160u32, 90u32);
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let req = CaptureRequest::new(scene, width, height);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let pixel = |x: f64, y: f64| {
        let (i, j) = ((x * width as f64) as usize, (y * height as f64) as usize);
        let p = &frame.hdr[(j * width as usize + i) * 4..][..3];
        [p[0].to_f64(), p[1].to_f64(), p[2].to_f64()]
    };
    // Where each face is seen through the open side: camera at z = 5, 60° vertical field of view.
    let samples = [(0.5, 0.92, 0), (0.5, 0.08, 1), (0.25, 0.5, 2), (0.75, 0.5, 3), (0.5, 0.5, 4)];
    for (x, y, face) in samples {
        let got = pixel(x, y);
        for c in 0..3 {
            // Lambert: the light map holds irradiance, radiance is albedo / π · E.
            let want = ALBEDO[c] / std::f64::consts::PI * FACES[face][c];
            // Texture and target are float16: two roundings of at most 2^-11 relative each, plus
            // the f32 arithmetic (a few 2^-24).
            assert!((got[c] - want).abs() <= want * (2.0 * 2f64.powi(-11) + 8.0 * 2f64.powi(-24)) + 1e-7, "face {face} at ({x},{y}) channel {c}: {} vs {want}", got[c]);
        }
    }
    support::finish_clean(ctx);
}

/// The built-in lightmap scene's EXR is the f64 bake of its room and light; a missing one is
/// written (and the test fails, so it is committed on purpose).
#[test]
fn built_in_room_light_map_is_its_f64_bake() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/lightmap_room.exr");
    let (w, h) = LIGHTMAP_SIZE;
    let baked = bake_point_light_f64(4.0, DVec3::new(0.3, 1.4, -0.4), [6.0, 5.4, 4.6], w, h);
    if !path.exists() {
        write_exr(&path, &baked, w, h).unwrap();
        panic!("wrote missing {}; review and commit it", path.display());
    }
    let file = whiteout_engine::assets::load_exr_rgb(&path).unwrap();
    assert_eq!((file.width, file.height), (w, h));
    for (a, b) in file.data.iter().zip(&baked) {
        for c in 0..3 {
            // Stored as f32: one rounding of the f64 bake.
            assert!((a[c] as f64 - b[c]).abs() <= b[c].abs() * f64::from(f32::EPSILON), "{a:?} vs {b:?}");
        }
    }
}
