//! Set-up that fails part-way leaks nothing: gpu-allocator's report holds no allocation it did
//! not hold before, the context holds no extra pipeline or sampler, and the context's final
//! validation report (taken after vkDestroyDevice, where the layer lists objects that were
//! never destroyed) is clean. And that report does catch a leak.
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::Target;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;

fn gpu() -> Context {
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

/// Live allocations and context-owned objects: what a leak would raise.
fn held(ctx: &Context) -> (usize, usize) {
    (ctx.allocator().generate_report().allocations.len(), ctx.owned_objects())
}

fn assert_final_report_clean(ctx: Context) {
    let report = ctx.finish();
    assert!(report.is_clean(), "{:#?}", report.messages);
}

/// A shadowed scene with a sky: several techniques are made before `forward`.
const SHADOWED: &str = r#"
[scene]
name = "leaks"
[sky]
exr = "/usr/share/blender/datafiles/studiolights/world/courtyard.exr"
[[mesh]]
name = "ground"
plane = { size = 4.0 }
[[mesh]]
name = "ring"
torus = { major = 0.5, minor = 0.15 }
[[instance]]
mesh = "ground"
[[instance]]
mesh = "ring"
translation = [0.0, 0.6, 0.0]
[[camera]]
name = "c"
position = [0.0, 1.0, 3.0]
target = [0.0, 0.4, 0.0]
[shadow]
kind = "spot"
position = [1.0, 3.0, 1.0]
target = [0.0, 0.0, 0.0]
color = [1.0, 1.0, 1.0]
intensity = 10.0
fov_deg = 40.0
near = 0.5
far = 8.0
size = 256
"#;

fn scene(text: &str) -> Scene {
    Scene::parse("leaks.toml", text, Path::new(".")).unwrap()
}

#[test]
fn an_allocation_failing_part_way_through_the_executor_set_up_leaks_nothing() {
    let ctx = gpu();
    let objects = SceneObjects::new(&ctx, &scene(SHADOWED)).unwrap();
    let (mut graph, _) = objects.build(Target::Capture, Default::default(), 320, 180);
    let plan = compile(&ctx, &graph).unwrap();
    assert!(plan.memory.heaps.len() >= 2, "the budget must fail at a later heap, not the first");
    let budget = plan.memory.heaps[0].size;
    let before = held(&ctx);
    let err = Executor::within_budget(&ctx.gpu(), &mut ctx.allocator(), &mut graph, plan, Some(budget)).err().expect("the budget must be exceeded");
    assert!(err.to_string().contains("budget"), "{err}");
    assert_eq!(held(&ctx), before, "the executor leaked what it made before the failure");
    objects.destroy(&ctx);
    assert_final_report_clean(ctx);
}

#[test]
fn a_missing_shader_include_fails_the_scene_and_leaks_nothing() {
    let ctx = gpu();
    let before = held(&ctx);
    // The sources without forward.glsl: forward's shadowed permutation cannot compile, after
    // the shadow, sky and other techniques before it were made.
    let tree = whiteout_spirv::embedded_tree();
    let files: Vec<(String, String)> = tree.files().filter(|(n, _)| !n.ends_with("include/forward.glsl")).map(|(n, t)| (n.to_string(), t.to_string())).collect();
    assert!(files.len() < tree.files().count(), "include/forward.glsl must exist to be removed");
    ctx.set_shader_sources(Some(whiteout_spirv::SourceTree::from_sources("glsl", files.iter().map(|(n, t)| (n.as_str(), t.as_str())))));
    let err = SceneObjects::new(&ctx, &scene(SHADOWED)).err().expect("a missing include must fail").to_string();
    assert!(err.contains("forward.glsl"), "the error names the include: {err}");
    assert_eq!(held(&ctx), before, "objects leaked: {err}");
    ctx.set_shader_sources(None);
    assert_final_report_clean(ctx);
}

#[test]
fn a_scene_whose_second_technique_fails_leaks_nothing() {
    // [hair] on a mesh with no skinned part: `shadow` (the first technique) is made, then
    // `hair` fails.
    let hair = "[hair]\ncharacter = \"ring\"\nseed = 1\ncards = 10\nlength = 0.1\nwidth = 0.02\nscalp = 0.1\nalbedo = [0.3, 0.2, 0.1]\ndensity = 50.0\ncard_thickness = 0.004\n";
    let text = format!("{SHADOWED}\n{hair}");
    let ctx = gpu();
    let before = held(&ctx);
    let err = SceneObjects::new(&ctx, &scene(&text)).err().expect("hair on a static mesh must fail").to_string();
    assert!(err.contains("[hair]"), "{err}");
    assert_eq!(held(&ctx), before, "objects leaked: {err}");
    assert_final_report_clean(ctx);
}

#[test]
fn the_final_report_shows_a_buffer_leaked_on_purpose() {
    let ctx = gpu();
    let leaked = Buffer::new(&ctx, "leaked_on_purpose", 256, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly).unwrap();
    std::mem::forget(leaked);
    let report = ctx.finish();
    assert!(report.counts.errors > 0, "a buffer never destroyed must be reported at vkDestroyDevice");
    assert!(report.messages.iter().any(|m| m.contains("VkBuffer") || m.contains("leaked_on_purpose")), "{:#?}", report.messages);
}

/// gpu-allocator's leak report is in the final report too: memory allocated and never freed
/// (no Vulkan object involved, so only the allocator can tell) is an error naming it.
#[test]
fn the_final_report_shows_gpu_memory_leaked_on_purpose() {
    let ctx = gpu();
    let requirements = vk::MemoryRequirements { size: 256, alignment: 256, memory_type_bits: u32::MAX };
    let desc = gpu_allocator::vulkan::AllocationCreateDesc { name: "memory_leaked_on_purpose", requirements, location: MemoryLocation::GpuOnly, linear: true, allocation_scheme: gpu_allocator::vulkan::AllocationScheme::GpuAllocatorManaged };
    let leaked = ctx.allocator().allocate(&desc).unwrap();
    std::mem::forget(leaked);
    let report = ctx.finish();
    assert_eq!(report.counts.errors, 1, "{:#?}", report.messages);
    assert!(report.messages.iter().any(|m| m.contains("gpu-allocator: 1 allocations still live at shutdown: memory_leaked_on_purpose")), "{:#?}", report.messages);
}

/// GPU objects free themselves: a scene's objects and a renderer dropped without `destroy`
/// leave no allocation behind, and what the context owns (pipelines, samplers) it frees at
/// teardown, so the final report is clean.
#[test]
fn dropped_scene_objects_and_renderers_free_their_memory() {
    let ctx = gpu();
    let allocations = ctx.allocator().generate_report().allocations.len();
    {
        let objects = SceneObjects::new(&ctx, &scene(SHADOWED)).unwrap();
        let r = whiteout_engine::renderer::Renderer::new(&ctx, &objects, Target::Capture, Default::default(), (64, 36), &mut rendergraph::PlanCache::new()).unwrap();
        assert!(ctx.allocator().generate_report().allocations.len() > allocations);
        drop(r);
        drop(objects);
    }
    assert_eq!(ctx.allocator().generate_report().allocations.len(), allocations, "dropping left allocations behind");
    assert_final_report_clean(ctx);
}
