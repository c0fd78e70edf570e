//! Mutation test of the barrier planner, over every built-in scene's frame: delete each planned
//! barrier in turn and run two frames under validation with synchronization validation, on a
//! fresh context (so no message of one mutation, and no duplicate-message limit, leaks into
//! the next). A barrier is caught only by a synchronization message (SYNC-HAZARD-*) that names
//! the deleted barrier's resource by its debug name, or by a layout message that names the
//! resource or one of the barrier's image layouts; any other message does not count. A barrier
//! no message catches must be one the specification requires but validation does not track;
//! those are kept with the reason, counted, and listed. Reports go to stderr and to
//! target/barrier-mutation/<scene>.txt.
mod support;
use rendergraph::{Access, Plan};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Target, LDR_BYTES};
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::{compile, SceneObjects};

const W: u32 = 96;
const H: u32 = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Where {
    Pass(usize),
    Final,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Image(usize),
    Buffer(usize),
    Memory(usize),
}

fn batch_mut(plan: &mut Plan, at: Where) -> &mut rendergraph::BarrierBatch {
    match at {
        Where::Pass(i) => &mut plan.passes[i].barriers,
        Where::Final => &mut plan.final_barriers,
    }
}

fn all_barriers(plan: &Plan) -> Vec<(Where, Kind)> {
    let mut out = Vec::new();
    let batches = plan.passes.iter().enumerate().map(|(i, p)| (Where::Pass(i), &p.barriers)).chain([(Where::Final, &plan.final_barriers)]);
    for (at, b) in batches {
        out.extend((0..b.images.len()).map(|k| (at, Kind::Image(k))));
        out.extend((0..b.buffers.len()).map(|k| (at, Kind::Buffer(k))));
        out.extend((0..b.memory.len()).map(|k| (at, Kind::Memory(k))));
    }
    out
}

fn describe(plan: &Plan, at: Where, kind: Kind) -> String {
    let place = match at {
        Where::Pass(i) => format!("before {}", plan.passes[i].name),
        Where::Final => "end of frame".to_string(),
    };
    let mut p = plan.clone();
    let b = batch_mut(&mut p, at);
    let what = match kind {
        Kind::Image(k) => {
            let x = &b.images[k];
            format!("image {} {:?}->{:?} {:?}/{:?} -> {:?}/{:?}", plan.resources[x.image.0 as usize].name, x.old_layout, x.new_layout, x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
        Kind::Buffer(k) => {
            let x = &b.buffers[k];
            format!("buffer {} {:?}/{:?} -> {:?}/{:?}", plan.resources[x.buffer.0 as usize].name, x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
        Kind::Memory(k) => {
            let x = &b.memory[k];
            format!("memory barrier (aliasing) for {} {:?}/{:?} -> {:?}/{:?}", plan.resources[x.resource.0 as usize].name, x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
    };
    format!("{place}: {what}")
}

/// Why validation 1.3.239 cannot catch a deleted barrier that the specification requires.
const HOST_READBACK: &str = "host visibility of a readback (HOST/HOST_READ): the spec requires it before the host reads, but sync validation does not track host accesses";
const CROSS_FRAME: &str = "orders a persistent import (state a previous or next frame also reads or writes) against that other frame's use, another queue submission: sync validation 1.3.239 finds hazards within a submission only";
const DYNAMIC_RENDERING: &str = "orders an access as a dynamic-rendering attachment (vkCmdBeginRendering's load, the draws' attachment writes, its store) with no layout change to check: synchronization validation 1.3.239 does not track dynamic-rendering attachments (Vulkan-ValidationLayers added that in PR #6860, late 2023), and core validation does not check an attachment's current layout against VkRenderingAttachmentInfo::imageLayout";
const COVERED: &str = "a global memory barrier in the same batch (another buffer's first use in aliased memory) orders the same stages and makes the same writes available, but makes them visible only to its own destination accesses, not to this read: the spec still requires this barrier, and sync validation 1.3.239 accepts a read ordered that way";
const SORT: &str = "orders particle_keys' writes of particle_order before the bitonic sort's dispatches: validation 1.3.239 reports no hazard on the sort shaders' storage-buffer accesses (deleting the sort's own barriers between its dispatches is not reported either; `particles::sort` checks those on the command list)";

/// Why a barrier that no message catches is still required, or None if it must be caught.
fn untracked_reason(plan: &Plan, at: Where, kind: Kind) -> Option<&'static str> {
    let b = match at {
        Where::Pass(i) => &plan.passes[i].barriers,
        Where::Final => &plan.final_barriers,
    };
    let attachment = ash::vk::AccessFlags2::COLOR_ATTACHMENT_READ
        | ash::vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | ash::vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
        | ash::vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE;
    match kind {
        Kind::Buffer(k) if b.buffers[k].dst_access.contains(Access::HostRead.info().access) => Some(HOST_READBACK),
        Kind::Buffer(k) if crosses_frames(plan, at, b.buffers[k].buffer) => Some(CROSS_FRAME),
        Kind::Buffer(_) if matches!(at, Where::Pass(i) if plan.passes[i].name == "particles_sort") => Some(SORT),
        Kind::Buffer(k) if covered_by_memory_barrier(b, &b.buffers[k]) => Some(COVERED),
        Kind::Image(k) => {
            let x = &b.images[k];
            let same_layout = x.old_layout == x.new_layout;
            let touches_attachment = (x.src_access | x.dst_access).intersects(attachment);
            let from_undefined_into_attachment = x.old_layout == ash::vk::ImageLayout::UNDEFINED && attachment_of(plan, at, x.image);
            let extends_an_attachment_write = same_layout && x.src_access.is_empty() && last_writer_drew_it(plan, at, x.image);
            ((same_layout && touches_attachment) || from_undefined_into_attachment || extends_an_attachment_write).then_some(DYNAMIC_RENDERING)
        }
        _ => None,
    }
}

/// Whether a global memory barrier of the same batch orders `x`'s stages and makes its writes
/// available (its destination accesses may differ).
fn covered_by_memory_barrier(batch: &rendergraph::BarrierBatch, x: &rendergraph::BufferBarrier) -> bool {
    batch.memory.iter().any(|m| m.src_stage.contains(x.src_stage) && m.src_access.contains(x.src_access) && m.dst_stage.contains(x.dst_stage))
}

/// Whether the barrier at `at` orders an imported, written buffer's first use in the frame
/// (no earlier pass of the frame uses it) or is the frame's last: its other side is the
/// previous (or next) frame. A barrier between two passes of the frame is not (a counter
/// cleared and then accumulated into, say).
fn crosses_frames(plan: &Plan, at: Where, buffer: rendergraph::ResourceId) -> bool {
    let r = &plan.resources[buffer.0 as usize];
    let written = plan.passes.iter().any(|p| p.uses.iter().any(|u| u.resource == buffer && u.writes.is_some()));
    if !(r.imported && written) {
        return false;
    }
    match at {
        Where::Final => true,
        Where::Pass(i) => !plan.passes[..i].iter().any(|p| p.uses.iter().any(|u| u.resource == buffer)),
    }
}

/// Whether `image` is a colour, resolve or depth attachment of the pass at `at`.
fn attachment_of(plan: &Plan, at: Where, image: rendergraph::ResourceId) -> bool {
    let Where::Pass(i) = at else { return false };
    let Some(r) = &plan.passes[i].rendering else { return false };
    r.color.iter().any(|c| c.image == image || c.resolve == Some(image)) || r.depth.as_ref().is_some_and(|d| d.image == image)
}

/// Whether the last pass before `at` that wrote `image` wrote it as an attachment (a write
/// sync validation 1.3.239 does not see, so a later read without the barrier is no hazard to it).
fn last_writer_drew_it(plan: &Plan, at: Where, image: rendergraph::ResourceId) -> bool {
    let end = match at {
        Where::Pass(i) => i,
        Where::Final => plan.passes.len(),
    };
    let writer = (0..end).rev().find(|&j| plan.passes[j].uses.iter().any(|u| u.resource == image && u.writes.is_some()));
    writer.is_some_and(|j| attachment_of(plan, Where::Pass(j), image))
}

/// Runs two frames of `scene` with `mutate` applied to the compiled plan, on a fresh context;
/// returns the unmutated plan and every validation message, teardown's included.
fn run(scene: &whiteout_engine::scene::Scene, mutate: impl FnOnce(&mut Plan)) -> (Plan, Vec<String>) {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut objects = SceneObjects::new(&ctx, scene).unwrap();
    let (mut graph, outputs) = objects.build(Target::Capture, Default::default(), W, H);
    let mut plan = compile(&ctx, &graph).unwrap();
    let original = plan.clone();
    mutate(&mut plan);
    let gpu = ctx.gpu();
    let mut exec = rendergraph::executor::Executor::new(&gpu, &mut ctx.allocator(), &mut graph, plan).unwrap();
    let (usage, loc) = (ash::vk::BufferUsageFlags::TRANSFER_DST, gpu_allocator::MemoryLocation::GpuToCpu);
    let ldr = Buffer::new(&ctx, "ldr_readback", (W * H) as u64 * LDR_BYTES, usage, loc).unwrap();
    let hdr = Buffer::new(&ctx, "hdr_readback", (W * H) as u64 * whiteout_engine::color::bytes(scene.scene_colour), usage, loc).unwrap();
    let sh = outputs.sh_readback.map(|(_, size)| Buffer::new(&ctx, "sh_readback", size, usage, loc).unwrap());
    objects.bind_static(&mut exec, &outputs);
    exec.bind_buffer(outputs.ldr_readback.unwrap(), ldr.buffer);
    exec.bind_buffer(outputs.hdr_readback.unwrap(), hdr.buffer);
    if let (Some((id, _)), Some(b)) = (outputs.sh_readback, &sh) {
        exec.bind_buffer(id, b.buffer);
    }
    let slot = ctx.frame_slot("mutation").unwrap();
    let mut prev: Option<FrameParams> = None;
    for k in 0..2 {
        ctx.begin_frame(&slot).unwrap();
        let params = FrameParams::at(scene, k as f64 / 30.0, W, H, prev.as_ref());
        prev = Some(params);
        let state = objects.prepare_frame(&params).unwrap();
        exec.record(&gpu, slot.cmd, &state).unwrap();
        ctx.submit_frame(&slot, None, None).unwrap();
        ctx.wait_frame(&slot).unwrap();
    }
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    ldr.destroy(&ctx);
    hdr.destroy(&ctx);
    if let Some(b) = sh {
        b.destroy(&ctx);
    }
    objects.destroy(&ctx);
    (original, ctx.finish().messages)
}

fn message_id(m: &str) -> String {
    m.split_whitespace().nth(1).unwrap_or(m).trim_end_matches(':').to_string()
}

/// What a deleted barrier's catching message must name: its resource's debug name and, for
/// an image, its layouts.
struct Named<'a> {
    resource: &'a str,
    layouts: Vec<String>,
}

fn named<'a>(plan: &'a Plan, at: Where, kind: Kind) -> Named<'a> {
    let b = match at {
        Where::Pass(i) => &plan.passes[i].barriers,
        Where::Final => &plan.final_barriers,
    };
    match kind {
        Kind::Image(k) => {
            let x = &b.images[k];
            let layouts = [x.old_layout, x.new_layout].iter().map(|l| layout_name(*l)).collect();
            Named { resource: &plan.resources[x.image.0 as usize].name, layouts }
        }
        Kind::Buffer(k) => Named { resource: &plan.resources[b.buffers[k].buffer.0 as usize].name, layouts: Vec::new() },
        Kind::Memory(k) => Named { resource: &plan.resources[b.memory[k].resource.0 as usize].name, layouts: Vec::new() },
    }
}

/// `VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL` for COLOR_ATTACHMENT_OPTIMAL, as the layer
/// writes layouts.
fn layout_name(l: ash::vk::ImageLayout) -> String {
    format!("VK_IMAGE_LAYOUT_{l:?}")
}

/// Whether `m` catches the deletion: a synchronization hazard on the resource (named in the
/// layer's `[name]` form), or a layout message naming the resource or one of its layouts.
fn catches(m: &str, t: &Named) -> bool {
    let id = message_id(m);
    let names_resource = !t.resource.is_empty() && m.contains(&format!("[{}]", t.resource));
    let sync = id.starts_with("SYNC-HAZARD-");
    let layout = id.contains("Layout") || id.contains("layout");
    (sync && names_resource) || (layout && (names_resource || t.layouts.iter().any(|l| m.contains(l.as_str()))))
}

/// The mutation report of one scene.
#[derive(Default)]
struct Report {
    text: String,
    barriers: usize,
    caught: usize,
    exempt: Vec<&'static str>,
    missed: Vec<String>,
}

fn mutate_every_barrier(name: &str) -> Report {
    let (dir, _) = support::built_in_scenes();
    let scene = whiteout_engine::scene::Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
    let (plan, clean) = run(&scene, |_| {});
    assert!(clean.is_empty(), "{name}: the unmutated frame must be clean: {clean:#?}");
    let barriers = all_barriers(&plan);
    let mut r = Report { barriers: barriers.len(), ..Default::default() };
    r.text = format!("barrier mutation report ({name} frame, {W}x{H}, 2 frames per mutation)\n");
    for &(at, kind) in &barriers {
        let (_, messages) = run(&scene, |p| {
            let b = batch_mut(p, at);
            match kind {
                Kind::Image(k) => drop(b.images.remove(k)),
                Kind::Buffer(k) => drop(b.buffers.remove(k)),
                Kind::Memory(k) => drop(b.memory.remove(k)),
            }
        });
        let what = describe(&plan, at, kind);
        let t = named(&plan, at, kind);
        match (messages.iter().find(|m| catches(m, &t)), untracked_reason(&plan, at, kind)) {
            (Some(m), _) => {
                r.caught += 1;
                r.text += &format!("caught  {what}\n        by {}\n", message_id(m));
            }
            (None, Some(why)) => {
                r.text += &format!("kept    {what}\n        uncaught: {why}\n");
                r.exempt.push(why);
            }
            (None, None) => {
                // MUTATION_VERBOSE=1 writes the messages whole.
                let others: Vec<String> = messages.iter().map(|m| if std::env::var_os("MUTATION_VERBOSE").is_some() { m.clone() } else { message_id(m) }).collect();
                r.text += &format!("MISSED  {what}\n        messages that do not name it: {others:?}\n");
                r.missed.push(what);
            }
        }
    }
    r.text += &format!("{} barriers: {} caught, {} exempt, {} missed\n", r.barriers, r.caught, r.exempt.len(), r.missed.len());
    for (why, label) in [(HOST_READBACK, "host readback"), (CROSS_FRAME, "across frames"), (DYNAMIC_RENDERING, "dynamic-rendering attachment"), (COVERED, "covered by an aliasing barrier"), (SORT, "bitonic sort")] {
        r.text += &format!("  exempt, {label}: {}\n", r.exempt.iter().filter(|w| **w == why).count());
    }
    r
}

fn check_scene(name: &str) {
    let r = mutate_every_barrier(name);
    eprintln!("{}", r.text);
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../target/barrier-mutation/{name}.txt"));
    let _ = std::fs::create_dir_all(out.parent().unwrap());
    let _ = std::fs::write(&out, &r.text);
    assert!(r.barriers >= 5, "{name}: the frame plans only {} barriers", r.barriers);
    assert!(r.missed.is_empty(), "{name}: barriers nobody catches (redundant, or a missing reason): {:#?}\n{}", r.missed, r.text);
}

macro_rules! scene_tests {
    ($($test:ident => $scene:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_scene($scene);
            }
        )*

        /// Every built-in scene has its mutation test above.
        #[test]
        fn every_built_in_scene_is_mutated() {
            let (_, names) = support::built_in_scenes();
            let tested = [$($scene),*];
            for n in &names {
                assert!(tested.contains(&n.as_str()), "no barrier mutation test for scene {n}");
            }
        }
    };
}

scene_tests! {
    smoke_barriers_are_each_caught_when_deleted => "smoke",
    face_barriers_are_each_caught_when_deleted => "face",
    cloth_barriers_are_each_caught_when_deleted => "cloth",
    materials_barriers_are_each_caught_when_deleted => "materials",
    ice_barriers_are_each_caught_when_deleted => "ice",
    lighting_barriers_are_each_caught_when_deleted => "lighting",
    lightmap_barriers_are_each_caught_when_deleted => "lightmap",
    tonemap_barriers_are_each_caught_when_deleted => "tonemap",
    terrain_barriers_are_each_caught_when_deleted => "terrain",
    height_fog_barriers_are_each_caught_when_deleted => "height_fog",
    prt_barriers_are_each_caught_when_deleted => "prt",
    particles_barriers_are_each_caught_when_deleted => "particles",
    hair_barriers_are_each_caught_when_deleted => "hair",
    whiteout_barriers_are_each_caught_when_deleted => "whiteout",
}
