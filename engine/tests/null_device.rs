//! The null device (`context::null`) plans what the real lavapipe plans: for every built-in
//! scene, the graph its set-up builds without a driver is the graph it builds on lavapipe, and
//! the lavapipe model's memory requirements place every transient where lavapipe's own do
//! (same DOT, byte for byte: passes, culled passes, resources, edges, barriers, alias slots).
mod support;
use whiteout_engine::context::null::LAVAPIPE;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::Target;
use whiteout_engine::renderer::SceneObjects;
use whiteout_engine::scene::Scene;

fn scenes() -> Vec<(String, Scene)> {
    let (dir, names) = support::built_in_scenes();
    names.into_iter().map(|n| (n.clone(), Scene::load(&dir.join(format!("{n}.toml"))).unwrap())).collect()
}

/// DOT and JSON summary of `scene`'s capture graph at `size`, built on `build_ctx` and planned
/// with `plan_ctx`'s memory requirements.
fn plan(build_ctx: &Context, plan_ctx: &Context, name: &str, scene: &Scene, size: (u32, u32)) -> (String, String) {
    let objects = SceneObjects::new(build_ctx, scene).unwrap();
    let (graph, _) = objects.build(Target::Capture, Default::default(), size.0, size.1);
    let plan = graph.compile(plan_ctx.requirements().as_ref()).unwrap();
    objects.destroy(build_ctx);
    (graph.to_dot(&plan), plan.summary().to_json(name))
}

#[test]
fn the_null_device_plans_every_built_in_scene_as_lavapipe_does() {
    let real = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(real.device_name.contains("llvmpipe"), "this check compares against lavapipe, not {}", real.device_name);
    let null = Context::null(LAVAPIPE);
    assert!(null.is_null());
    for (name, scene) in scenes() {
        // Odd sizes exercise the model's row padding; 640×360 is what captures use.
        for size in [(640, 360), (333, 187), (64, 36)] {
            let on_lavapipe = plan(&real, &real, &name, &scene, size);
            let without_driver = plan(&null, &null, &name, &scene, size);
            assert_eq!(without_driver.1, on_lavapipe.1, "{name} at {size:?}: summaries differ");
            assert_eq!(without_driver.0, on_lavapipe.0, "{name} at {size:?}: DOT differs");
        }
    }
    let c = real.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "{:#?}", real.validation_messages());
    support::finish_clean(real);
}

/// The model is a model: a device whose rows pad differently plans different memory, so the
/// comparison above can fail.
#[test]
fn a_different_memory_model_changes_the_plan() {
    let (name, scene) = scenes().into_iter().find(|(n, _)| n == "smoke").unwrap();
    let null = Context::null(LAVAPIPE);
    let other = Context::null(whiteout_engine::context::null::DeviceModel { row_alignment: 256, row_multiple: 8, ..LAVAPIPE });
    let a = plan(&null, &null, &name, &scene, (333, 187));
    let b = plan(&other, &other, &name, &scene, (333, 187));
    assert_ne!(a.1, b.1, "transient bytes should follow the model");
}
