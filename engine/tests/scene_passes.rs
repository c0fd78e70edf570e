//! Effects come from the scene: each built-in scene's frame graph holds exactly the passes its
//! content calls for (a scene without a sky has no sky pass), on the GPU under validation.
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::Target;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;

/// The live passes each built-in scene must have, in execution order (capture target).
const EXPECTED: &[(&str, &[&str])] = &[
    ("lighting", &["skinning", "shadow_map", "sky", "forward", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("smoke", &["forward", "encode_srgb", "readback_ldr", "readback_hdr"]),
    ("whiteout", &["skinning", "shadow_map", "sky", "forward", "encode_srgb", "readback_ldr", "readback_hdr"]),
];

#[test]
fn each_built_in_scene_has_exactly_its_passes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    let mut scenes: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
        .collect();
    scenes.sort();
    assert_eq!(scenes, EXPECTED.iter().map(|(n, _)| n.to_string()).collect::<Vec<_>>(), "every built-in scene needs a row here");
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    for (name, passes) in EXPECTED {
        let scene = Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
        let objects = SceneObjects::new(&ctx, &scene).unwrap();
        let (graph, _) = objects.build(Target::Capture, Default::default(), 64, 36);
        let plan = compile(&ctx, &graph).unwrap();
        let live: Vec<&str> = plan.passes.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(&live, passes, "{name}");
        assert_eq!(scene.sky.is_some(), live.contains(&"sky"), "{name}: a sky pass exactly when the scene has a sky");
        assert_eq!(scene.shadow.is_some(), live.contains(&"shadow_map"), "{name}: a shadow pass exactly when the scene has a shadow light");
        objects.destroy(&ctx);
    }
    assert_eq!(ctx.validation_counts().errors, 0, "{:?}", ctx.validation_messages());
}
