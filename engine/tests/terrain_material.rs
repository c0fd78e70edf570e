//! `[terrain] rock_material`: a glTF metallic-roughness material drawn on the terrain's rock
//! (the ground the slope blend leaves bare), tiled over world x, z; snow stays procedural.
//! Under validation with synchronization validation.
mod support;
use std::path::{Path, PathBuf};
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;

/// The procedural rock's colour and roughness (terrain.frag's ROCK, TerrainPass's push).
const ROCK: [f64; 3] = [0.32, 0.29, 0.27];
const ROCK_ROUGHNESS: f64 = 0.85;

/// A glTF file that is only a material: base colour texture (a 4² image of `rgb`) × `factor`,
/// a dielectric of the procedural rock's roughness.
fn material_file(name: &str, rgb: [u8; 3], factor: [f64; 3]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("terrain-material-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let texels: Vec<u8> = (0..16).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect();
    image::save_buffer(dir.join("rock.png"), &texels, 4, 4, image::ExtendedColorType::Rgba8).unwrap();
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "baseColorFactor": [factor[0], factor[1], factor[2], 1.0], "metallicFactor": 0.0, "roughnessFactor": ROCK_ROUGHNESS } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": "rock.png" }],
    });
    let path = dir.join("rock.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    path
}

/// A small range of mountains under a directional light, its rock from `material` (a line of
/// the `[terrain]` block, or none).
fn scene(name: &str, material: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"{name}\"\nambient = [0.3, 0.32, 0.36]\nbackground = [0.5, 0.55, 0.6]\n\
         [terrain]\nseed = 7\nsize = 200.0\nheight = 60.0\nsamples = 65\nchunk = 16\nlod_distance = 1000.0\nbackground_distance = 1000.0\nslope_snow = 0.9\nslope_rock = 0.75\nsnow_line = 0.6\n{material}\n\
         [[light]]\nkind = \"directional\"\ndirection = [0.4, 0.7, 0.3]\ncolor = [2.0, 1.9, 1.8]\n\
         [[camera]]\nname = \"c\"\nposition = [0.0, 70.0, 120.0]\ntarget = [0.0, 10.0, 0.0]\nfov_deg = 50.0\nnear = 0.5\nfar = 1000.0\n\
         [[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n[shot.tone]\noperator = \"curve\"\n"
    );
    Scene::parse("terrain_material.toml", &text, Path::new(".")).unwrap()
}

fn render(ctx: &Context, s: Scene) -> (Vec<u8>, Vec<[f32; 3]>) {
    let (f, stats) = render_frames(ctx, &CaptureRequest::new(s, 96, 64)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
    (f.ldr.clone(), f.hdr.chunks_exact(4).map(|p| [p[0].to_f32(), p[1].to_f32(), p[2].to_f32()]).collect())
}

#[test]
fn the_terrain_s_rock_takes_a_gltf_material() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let line = |p: &Path| format!("rock_material = \"{}\"\nmaterial_tile = 4.0", p.display());
    // White × the procedural rock's colour is the procedural rock (without a normal texture
    // the normal scale is 0; the material path's other rounding — sRGB decode, sampling, the
    // renormalised normal — is allowed a code value).
    let white = material_file("white", [255, 255, 255], ROCK);
    let (procedural, _) = render(&ctx, scene("terrain_rock_procedural", ""));
    let (textured, w) = render(&ctx, scene("terrain_rock_white", &line(&white)));
    let d = procedural.iter().zip(&textured).map(|(a, b)| a.abs_diff(*b)).max().unwrap_or(0);
    assert!(d <= 1, "white × ROCK differs from the procedural rock by {d} code values");
    // A red texture keeps the red channel bit for bit (the same albedo there, the same
    // normals) and takes the rock's green diffuse away.
    let red = material_file("red", [255, 0, 0], ROCK);
    let (_, r) = render(&ctx, scene("terrain_rock_red", &line(&red)));
    let red_changed = w.iter().zip(&r).filter(|(a, b)| a[0] != b[0]).count();
    let darker_green = w.iter().zip(&r).filter(|(a, b)| b[1] < 0.7 * a[1]).count();
    assert!(red_changed == 0 && darker_green > 100, "a red rock should darken green ({darker_green} pixels) and leave red alone ({red_changed} pixels differ)");
    support::finish_clean(ctx);
}

/// A rock material file that is missing, or has no material, is one clear error naming it.
#[test]
fn a_bad_rock_material_is_one_clear_error() {
    let missing = "[scene]\nname = \"m\"\n[terrain]\nrock_material = \"no/such/rock.gltf\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n";
    let e = Scene::parse("terrain_bad.toml", missing, Path::new(".")).expect_err("a missing rock material must not parse").to_string();
    assert!(e.contains("no/such/rock.gltf") && e.contains("terrain_bad.toml:4"), "{e}");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("terrain-material-none");
    std::fs::create_dir_all(&dir).unwrap();
    let bare = dir.join("bare.gltf");
    std::fs::write(&bare, r#"{"asset":{"version":"2.0"}}"#).unwrap();
    let s = scene("terrain_rock_bare", &format!("rock_material = \"{}\"", bare.display()));
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let err = support::setup_error(&ctx, &s, "a rock material file without a material must be an error");
    assert!(err.contains(&bare.display().to_string()) && err.contains("no material"), "{err}");
    support::finish_clean(ctx);
}
