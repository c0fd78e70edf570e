//! Skinned glTF meshes that are not the PRT hero, drawn by `forward` with their file's
//! materials: split by material into draws of the skinning pass's output, through the
//! textured pipeline's deformed variant (TEXCOORD_0, a cotangent frame for normal maps). Under
//! validation with synchronization validation.
mod support;
use std::path::{Path, PathBuf};
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;

fn ctx() -> Context {
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

/// simple_skin with TEXCOORD_0 and `material`, its texture 0 a 4² image of one colour.
fn skinned(name: &str, rgb: [u8; 3], material: serde_json::Value) -> PathBuf {
    let texels: Vec<u8> = (0..16).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect();
    support::skinned_gltf::with_material(&Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("skinned-material-{name}")), &texels, 4, material)
}

/// A base colour texture × factor, as a dielectric of roughness 0.45.
fn base_color(factor: f64) -> serde_json::Value {
    serde_json::json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "baseColorFactor": [factor, factor, factor, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.45 } })
}

/// The skinned mesh (no PRT: forward draws it) under a sky-blue ambient and one directional
/// light, with `material` lines on the mesh (none: the file's materials).
fn scene(name: &str, file: &Path, material: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"{name}\"\nambient = [0.3, 0.35, 0.45]\n\
         [[mesh]]\nname = \"body\"\ngltf = \"{}\"\n{material}\n\
         [[instance]]\nmesh = \"body\"\nrotation_deg = [0.0, 20.0, 0.0]\n\
         [[light]]\nkind = \"directional\"\ndirection = [0.3, 0.6, 0.8]\ncolor = [2.0, 1.9, 1.7]\n\
         [[camera]]\nname = \"c\"\nposition = [0.5, 1.0, 3.0]\ntarget = [0.5, 1.0, 0.0]\nfov_deg = 45.0\n\
         [[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n[shot.tone]\noperator = \"curve\"\n",
        file.display()
    );
    Scene::parse("skinned_materials.toml", &text, Path::new(".")).unwrap()
}

fn render(ctx: &Context, s: Scene) -> (Vec<u8>, Vec<[f32; 3]>) {
    let (f, stats) = render_frames(ctx, &CaptureRequest::new(s, 96, 64)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
    (f.ldr.clone(), f.hdr.chunks_exact(4).map(|p| [p[0].to_f32(), p[1].to_f32(), p[2].to_f32()]).collect())
}

fn max_code_difference(a: &[u8], b: &[u8]) -> u8 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

#[test]
fn a_skinned_mesh_s_base_colour_texture_is_its_albedo_in_forward() {
    let ctx = ctx();
    let white = skinned("white", [255, 255, 255], base_color(0.8));
    let red = skinned("red", [255, 0, 0], base_color(0.8));
    let objects = whiteout_engine::renderer::SceneObjects::new(&ctx, &scene("skinned_mat_white", &white, "")).unwrap();
    let textured = objects.geometry.draws().iter().filter(|d| d.is_deformed_textured()).count();
    objects.destroy(&ctx);
    assert_eq!(textured, 1, "the skinned mesh's one primitive is one textured draw of its skinned vertices");
    // White × 0.8 is flat albedo 0.8 (without a normal texture the normal scale is 0; the
    // textured path's other rounding — sRGB decode, sampling, the cotangent frame's
    // renormalisation — is allowed a code value).
    let (flat, _) = render(&ctx, scene("skinned_mat_flat", &white, "albedo = [0.8, 0.8, 0.8]\nroughness = 0.45"));
    let (textured_white, w) = render(&ctx, scene("skinned_mat_white", &white, ""));
    assert!(max_code_difference(&flat, &textured_white) <= 1, "white × 0.8 differs from flat 0.8 by {} code values", max_code_difference(&flat, &textured_white));
    // In linear HDR: red's albedo is 0.8 in both, so the red channel is the same; green loses
    // its diffuse share (what is left is the specular, which no albedo scales).
    let (_, r) = render(&ctx, scene("skinned_mat_red", &red, ""));
    let red_changed = w.iter().zip(&r).filter(|(a, b)| a[0] != b[0]).count();
    let darker_green = w.iter().zip(&r).filter(|(a, b)| b[1] < 0.5 * a[1]).count();
    assert!(darker_green > 100 && red_changed == 0, "a red base colour should halve green at least ({darker_green} pixels) and leave red alone ({red_changed} pixels differ)");
    support::finish_clean(ctx);
}

/// Skinned vertices carry one UV set: a material asking for TEXCOORD_1 is one clear error
/// naming the file.
#[test]
fn a_skinned_material_on_the_second_uv_set_is_one_clear_error() {
    let ctx = ctx();
    let material = serde_json::json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0, "texCoord": 1 } } });
    let file = skinned("uv1", [255, 255, 255], material);
    let err = support::setup_error(&ctx, &scene("skinned_mat_uv1", &file, ""), "a skinned material on TEXCOORD_1 must be an error");
    assert!(err.contains(&file.display().to_string()) && err.contains("TEXCOORD_0"), "{err}");
    support::finish_clean(ctx);
}

/// The cube capture sees a skinned part with its file's material too: a red base colour keeps
/// the SH lighting's red rows bit for bit and takes all of its green (the capture is Lambert:
/// a red albedo reflects no green, and nothing else is in view but black).
#[test]
fn the_cube_capture_draws_a_skinned_part_s_base_colour_texture() {
    let ctx = ctx();
    let sh = |name: &str, file: &Path| {
        let text = format!(
            "[scene]\nname = \"{name}\"\nambient = [0.4, 0.4, 0.4]\nbackground = [0.0, 0.0, 0.0]\n\
             [[mesh]]\nname = \"hero\"\ntorus = {{ major = 0.3, minor = 0.1, rings = 16, sides = 8 }}\nalbedo = [0.8, 0.8, 0.8]\n\
             [[mesh]]\nname = \"body\"\ngltf = \"{}\"\n\
             [[instance]]\nmesh = \"hero\"\n\
             [[instance]]\nmesh = \"body\"\ntranslation = [-0.5, -1.0, -0.6]\n\
             [[light]]\nkind = \"directional\"\ndirection = [0.3, 0.6, 0.8]\ncolor = [2.0, 2.0, 2.0]\n\
             [[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [prt]\nhero = \"hero\"\norder = 2\nface_size = 16\nsamples = 8\nbounces = 0\n",
            file.display()
        );
        let s = Scene::parse("skinned_capture.toml", &text, Path::new(".")).unwrap();
        let (_, stats) = render_frames(&ctx, &CaptureRequest::new(s, 64, 48)).unwrap();
        assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
        stats.sh_coefficients.expect("a [prt] scene reports its SH lighting")
    };
    let white = sh("skinned_capture_white", &skinned("capture-white", [255, 255, 255], base_color(0.8)));
    let red = sh("skinned_capture_red", &skinned("capture-red", [255, 0, 0], base_color(0.8)));
    assert!(white[0][1] > 1e-3, "the body must be in the capture's view: {white:?}");
    assert!(white.iter().zip(&red).all(|(w, r)| w[0] == r[0]), "red rows differ: {white:?} vs {red:?}");
    assert!(red.iter().all(|r| r[1] == 0.0 && r[2] == 0.0), "a red body reflects no green or blue into the capture: {red:?}");
    support::finish_clean(ctx);
}

/// A morph-only glTF mesh (AnimatedMorphCube, assimp-testmodels) is drawn from the morph pass's
/// output with its file's material: its base colour factor 0.604 and roughness 0.5 equal a flat
/// material of those values (within the default flat normal texture's code value), and differ
/// from another albedo.
#[test]
fn a_morph_mesh_s_file_material_is_drawn_from_the_morph_output() {
    let ctx = ctx();
    let cube = Path::new("/usr/share/assimp/models/glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
    let objects = whiteout_engine::renderer::SceneObjects::new(&ctx, &scene("morph_mat_file", cube, "")).unwrap();
    let textured = objects.geometry.draws().iter().filter(|d| d.is_deformed_textured()).count();
    objects.destroy(&ctx);
    assert_eq!(textured, 1, "the cube's one primitive is one textured draw of its morphed vertices");
    let (file, _) = render(&ctx, scene("morph_mat_file", cube, ""));
    let (flat, _) = render(&ctx, scene("morph_mat_flat", cube, "albedo = [0.6038274, 0.6038274, 0.6038274]\nroughness = 0.5"));
    let (other, _) = render(&ctx, scene("morph_mat_other", cube, "albedo = [0.2, 0.2, 0.2]\nroughness = 0.5"));
    assert!(max_code_difference(&file, &flat) <= 1, "the file's material differs from its flat equal by {} code values", max_code_difference(&file, &flat));
    assert!(max_code_difference(&file, &other) > 10, "the comparison cannot tell albedos apart");
    support::finish_clean(ctx);
}
