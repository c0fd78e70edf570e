//! Effects come from the scene: each built-in scene's frame graph holds exactly the passes its
//! content calls for (a scene without a sky has no sky pass). The pass lists are planned on the
//! null device (no driver); what frees GPU objects runs on the GPU under validation.
mod support;
use std::path::Path;
use whiteout_engine::context::null::LAVAPIPE;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::Target;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;

/// The live passes each built-in scene must have, in execution order (capture target).
const EXPECTED: &[(&str, &[&str])] = &[
    ("cloth", &["skinning", "shadow_map", "wrinkle_weight", "cloth", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("face", &["morph_clear", "morph", "shadow_map", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("hair", &["skinning", "shadow_map", "hair_cards", "min_max_depth", "min_max_blur_x", "min_max_blur_y", "sky", "forward", "hair", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("height_fog", &["shadow_map", "sky", "terrain", "forward", "height_fog", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("ice", &["skinning", "sky", "forward", "scene_copy", "ice", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("lighting", &["skinning", "shadow_map", "sky", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("lightmap", &["forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("materials", &["shadow_map", "sky", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("particles", &["shadow_map", "particles_sim", "min_max_depth", "min_max_blur_x", "min_max_blur_y", "sky", "forward", "particles_keys", "particles_sort", "particles", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("prt", &["skinning", "shadow_map", "cube_capture", "sh_project", "sh_reduce_1", "prt_transfer", "sky", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr", "readback_sh"]),
    ("smoke", &["forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("terrain", &["shadow_map", "sky", "terrain", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("tonemap", &["sky", "forward", "histogram_scatter", "histogram_reduce", "ward_adjust", "s_curve_lut", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("whiteout", &["morph_clear", "morph", "skinning", "shadow_map", "wrinkle_weight", "cube_capture", "sh_project", "sh_reduce_1", "prt_transfer", "hair_cards", "particles_sim", "min_max_depth", "min_max_blur_x", "min_max_blur_y", "sky", "terrain", "cloth", "forward", "scene_copy", "ice", "hair", "particles_keys", "particles_sort", "particles", "histogram_scatter", "histogram_reduce", "ward_adjust", "tonemap", "encode_srgb", "readback_ldr", "readback_hdr", "readback_sh"]),
];

#[test]
fn each_built_in_scene_has_exactly_its_passes() {
    let (dir, scenes) = support::built_in_scenes();
    assert_eq!(scenes, EXPECTED.iter().map(|(n, _)| n.to_string()).collect::<Vec<_>>(), "every built-in scene needs a row here");
    let ctx = Context::null(LAVAPIPE);
    for (name, passes) in EXPECTED {
        let scene = Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
        let objects = SceneObjects::new(&ctx, &scene).unwrap();
        let (graph, _) = objects.build(Target::Capture, Default::default(), 64, 36);
        let plan = compile(&ctx, &graph).unwrap();
        let live: Vec<&str> = plan.passes.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(&live, passes, "{name}");
        assert_eq!(scene.sky.is_some(), live.contains(&"sky"), "{name}: a sky pass exactly when the scene has a sky");
        assert_eq!(scene.shadow.is_some(), live.contains(&"shadow_map"), "{name}: a shadow pass exactly when the scene has a shadow light");
        for p in ["hair_cards", "hair"] {
            assert_eq!(scene.blocks.has("hair"), live.contains(&p), "{name}: {p} exactly when the scene has [hair]");
        }
        for p in ["particles_sim", "particles_sort", "particles"] {
            assert_eq!(scene.particles.is_some(), live.contains(&p), "{name}: {p} exactly when the scene has [particles]");
        }
        assert_eq!(scene.particles.is_some() || scene.blocks.has("hair"), live.contains(&"min_max_depth"), "{name}: min_max_depth exactly with particles or hair");
        assert_eq!(scene.terrain.is_some(), live.contains(&"terrain"), "{name}: a terrain pass exactly when the scene has [terrain]");
        let fog = scene.block::<whiteout_engine::techniques::height_fog::HeightFog>().is_some();
        assert_eq!(fog, live.contains(&"height_fog"), "{name}: a height_fog pass exactly when the scene has [height_fog]");
        for p in ["ice", "scene_copy"] {
            assert_eq!(scene.block::<whiteout_engine::techniques::ice::Ice>().is_some(), live.contains(&p), "{name}: {p} exactly when the scene has [ice]");
        }
        let morphs = objects.geometry.morphs.len();
        for p in ["morph_clear", "morph"] {
            assert_eq!(morphs > 0, live.contains(&p), "{name}: {p} exactly when the scene has meshes with morph targets");
        }
        for p in ["wrinkle_weight", "cloth"] {
            assert_eq!(scene.cloth.is_some(), live.contains(&p), "{name}: {p} exactly when the scene has [cloth]");
        }
        for p in ["cube_capture", "sh_project", "prt_transfer"] {
            assert_eq!(scene.prt.is_some(), live.contains(&p), "{name}: {p} exactly when the scene has a [prt] hero");
        }
        objects.destroy(&ctx);
    }
}

/// Swapping scenes (what hot reload does) frees every pipeline, layout and sampler a scene made.
#[test]
fn scene_objects_release_everything_they_made() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    support::test_cache();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let before = ctx.owned_objects();
    for _ in 0..3 {
        let objects = SceneObjects::new(&ctx, &Scene::load(&dir.join("whiteout.toml")).unwrap()).unwrap();
        assert!(ctx.owned_objects() > before);
        objects.destroy(&ctx);
        assert_eq!(ctx.owned_objects(), before, "a scene left objects behind");
    }
    support::finish_clean(ctx);
}

/// A scene whose glTF turns corrupt after the scene file was read (its pre-check passed) fails
/// building with the asset's error and leaves nothing behind (the sky made before it is freed
/// too).
#[test]
fn failed_scene_build_leaves_nothing_behind() {
    let dir = std::env::temp_dir().join(format!("whiteout-badasset-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy("/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", dir.join("bad.glb")).unwrap();
    let text = r#"
[scene]
name = "bad"
[sky]
exr = "/usr/share/blender/datafiles/studiolights/world/courtyard.exr"
[[mesh]]
name = "m"
gltf = "bad.glb"
[[instance]]
mesh = "m"
[[camera]]
name = "c"
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
"#;
    let scene = Scene::parse("bad.toml", text, &dir).unwrap();
    std::fs::write(dir.join("bad.glb"), b"glTF\x02\x00\x00\x00garbage").unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let before = ctx.owned_objects();
    let err = SceneObjects::new(&ctx, &scene).err().expect("a corrupt glTF must fail").to_string();
    assert!(err.contains("bad.glb"), "{err}");
    assert_eq!(ctx.owned_objects(), before, "objects leaked: {err}");
    support::finish_clean(ctx);
}

/// A scene whose shots all use the artist curve alone pays for no histogram and no Ward pass,
/// unless the overlay (which shows them) is on; the histogram path comes from `[histogram]`.
#[test]
fn tone_passes_follow_the_shots_operators_and_the_overlay() {
    let text = |op: &str, path: &str| {
        format!(
            "[scene]\nname = \"t\"\n[histogram]\npath = \"{path}\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [[shot]]\nname = \"a\"\ncamera = \"c\"\nduration = 1.0\n[shot.tone]\noperator = \"{op}\"\n"
        )
    };
    let ctx = Context::null(LAVAPIPE);
    let live = |op: &str, path: &str, overlay: bool| {
        let scene = Scene::parse("t.toml", &text(op, path), Path::new(".")).unwrap();
        let objects = SceneObjects::new(&ctx, &scene).unwrap();
        let mut views = whiteout_engine::frame::Views::default();
        views.set("overlay", overlay);
        let plan = compile(&ctx, &objects.build(Target::Capture, views, 32, 32).0).unwrap();
        objects.destroy(&ctx);
        plan.passes.iter().map(|p| p.name.clone()).collect::<Vec<_>>()
    };
    let curve = live("curve", "scatter", false);
    assert!(!curve.iter().any(|p| p.starts_with("histogram") || p == "ward_adjust"), "{curve:?}");
    assert!(curve.iter().any(|p| p == "tonemap"));
    let shown = live("curve", "scatter", true);
    assert!(shown.iter().any(|p| p == "histogram_scatter") && shown.iter().any(|p| p == "overlay"), "{shown:?}");
    let compute = live("ward", "compute", false);
    assert!(compute.iter().any(|p| p == "histogram_compute") && !compute.iter().any(|p| p == "histogram_scatter"), "{compute:?}");
}
