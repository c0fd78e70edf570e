//! Mutation test of the barrier planner, over every built-in scene's frame: delete each planned
//! barrier in turn and run two frames under validation with synchronization validation, on a
//! fresh context (so no message of one mutation, and no duplicate-message limit, leaks into
//! the next). A barrier is caught only by a synchronization message (SYNC-HAZARD-*) that names
//! the deleted barrier's resource by its debug name, or by a layout message that names the
//! resource or one of the barrier's image layouts; any other message does not count. A barrier
//! no message catches must be one the specification requires but validation does not track,
//! by one of the rules of `untracked_reason`; those are kept with the reason and counted.
//!
//! The rules are not trusted alone: each case's exempt barriers, as `pass | resource | reason`
//! lines, must be exactly (as a multiset) those of its committed list,
//! `engine/tests/data/barrier-exemptions/<case>.txt`, so a new barrier a rule happens to fit
//! fails until it is listed, and a listed one no longer planned (or now caught) fails as
//! stale. Only `ci/update-goldens.sh SCENE` (`WHITEOUT_UPDATE_GOLDENS=1`) writes the lists
//! (`support/expected_list.rs`). Reports go to stderr and to
//! `target/barrier-mutation/<case>.txt`.
//!
//! The cases: every built-in scene on the capture target without debug views (what CI
//! captures), and a representative few of the other frames, each costing as much again as its
//! scene: the window target for `smoke` and `whiteout` (see `cases!`), with a stand-in image as
//! the swapchain image (`TargetObjects`); every debug view at once for `hair` and `particles`.
mod support;
#[path = "support/expected_list.rs"]
mod expected_list;
use rendergraph::executor::Executor;
use rendergraph::{Access, Plan};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Outputs, Target, Views, LDR_BYTES};
use whiteout_engine::frame_state::FrameState;
use whiteout_engine::memory::{Buffer, Image};
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;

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

fn batch(plan: &Plan, at: Where) -> &rendergraph::BarrierBatch {
    match at {
        Where::Pass(i) => &plan.passes[i].barriers,
        Where::Final => &plan.final_barriers,
    }
}

/// The pass a barrier is recorded before, as the exemption lists name it: `final` for the
/// end-of-frame batch.
fn pass_name(plan: &Plan, at: Where) -> &str {
    match at {
        Where::Pass(i) => &plan.passes[i].name,
        Where::Final => "final",
    }
}

/// The debug name of the resource a barrier is for (an aliasing memory barrier: the resource
/// taking the memory over).
fn resource_name(plan: &Plan, at: Where, kind: Kind) -> &str {
    let b = batch(plan, at);
    let id = match kind {
        Kind::Image(k) => b.images[k].image,
        Kind::Buffer(k) => b.buffers[k].buffer,
        Kind::Memory(k) => b.memory[k].resource,
    };
    &plan.resources[id.0 as usize].name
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
    let b = batch(plan, at);
    let name = resource_name(plan, at, kind);
    let what = match kind {
        Kind::Image(k) => {
            let x = &b.images[k];
            format!("image {name} {:?}->{:?} {:?}/{:?} -> {:?}/{:?}", x.old_layout, x.new_layout, x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
        Kind::Buffer(k) => {
            let x = &b.buffers[k];
            format!("buffer {name} {:?}/{:?} -> {:?}/{:?}", x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
        Kind::Memory(k) => {
            let x = &b.memory[k];
            format!("memory barrier (aliasing) for {name} {:?}/{:?} -> {:?}/{:?}", x.src_stage, x.src_access, x.dst_stage, x.dst_access)
        }
    };
    format!("{place}: {what}")
}

/// Why a deleted barrier the specification requires goes uncaught: a short label (the report's
/// counts and the exemption lists use it) and the reason whole.
#[derive(Debug, PartialEq)]
struct Reason {
    label: &'static str,
    why: &'static str,
}

/// Why validation 1.3.239 cannot catch a deleted barrier that the specification requires.
const HOST_READBACK: Reason = Reason { label: "host readback", why: "host visibility of a readback (HOST/HOST_READ): the spec requires it before the host reads, but sync validation does not track host accesses" };
const CROSS_FRAME: Reason = Reason { label: "across frames", why: "orders a persistent import (state a previous or next frame also reads or writes) against that other frame's use, another queue submission: sync validation 1.3.239 finds hazards within a submission only" };
const DYNAMIC_RENDERING: Reason = Reason { label: "dynamic-rendering attachment", why: "orders an access as a dynamic-rendering attachment (vkCmdBeginRendering's load, the draws' attachment writes, its store) with no layout change to check: synchronization validation 1.3.239 does not track dynamic-rendering attachments (Vulkan-ValidationLayers added that in PR #6860, late 2023), and core validation does not check an attachment's current layout against VkRenderingAttachmentInfo::imageLayout" };
const COVERED: Reason = Reason { label: "covered by an aliasing barrier", why: "a global memory barrier in the same batch (another buffer's first use in aliased memory) orders the same stages and makes the same writes available, but makes them visible only to its own destination accesses, not to this read: the spec still requires this barrier, and sync validation 1.3.239 accepts a read ordered that way" };
const SORT: Reason = Reason { label: "bitonic sort", why: "orders particle_keys' writes of particle_order before the bitonic sort's dispatches: validation 1.3.239 reports no hazard on the sort shaders' storage-buffer accesses (deleting the sort's own barriers between its dispatches is not reported either; `particles::sort` checks those on the command list)" };
const OVERLAY: Reason = Reason { label: "overlay read-write", why: "orders tonemap's compute writes of display before the overlay's dispatch, which reads and writes it (imageLoad, then imageStore): validation 1.3.239 reports nothing when it is deleted, as with the bitonic sort, the other pass that reads and writes a storage resource after a compute pass wrote it (a transfer write before one, morph's cleared morph_visits, is caught); why the layer misses this class is not established" };
const REASONS: [&Reason; 6] = [&HOST_READBACK, &CROSS_FRAME, &DYNAMIC_RENDERING, &COVERED, &SORT, &OVERLAY];

/// Why a barrier that no message catches is still required, or None if it must be caught.
/// Each rule is as narrow as what it names; the exemption lists (`exemption_list_path`) hold
/// what the rules exempt, so a new barrier a rule fits fails until it is listed.
fn untracked_reason(plan: &Plan, at: Where, kind: Kind) -> Option<&'static Reason> {
    let b = batch(plan, at);
    let attachment = ash::vk::AccessFlags2::COLOR_ATTACHMENT_READ
        | ash::vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | ash::vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
        | ash::vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE;
    match kind {
        Kind::Buffer(k) if b.buffers[k].dst_access.contains(Access::HostRead.info().access) => Some(&HOST_READBACK),
        Kind::Buffer(k) if crosses_frames(plan, at, b.buffers[k].buffer) => Some(&CROSS_FRAME),
        Kind::Buffer(_) if pass_name(plan, at) == "particles_sort" && resource_name(plan, at, kind) == "particle_order" => Some(&SORT),
        Kind::Buffer(k) if covered_by_memory_barrier(b, &b.buffers[k]) => Some(&COVERED),
        Kind::Image(_) if pass_name(plan, at) == "overlay" && resource_name(plan, at, kind) == "display" => Some(&OVERLAY),
        Kind::Image(k) => {
            let x = &b.images[k];
            let same_layout = x.old_layout == x.new_layout;
            let touches_attachment = (x.src_access | x.dst_access).intersects(attachment);
            let from_undefined_into_attachment = x.old_layout == ash::vk::ImageLayout::UNDEFINED && attachment_of(plan, at, x.image);
            let extends_an_attachment_write = same_layout && x.src_access.is_empty() && last_writer_drew_it(plan, at, x.image);
            ((same_layout && touches_attachment) || from_undefined_into_attachment || extends_an_attachment_write).then_some(&DYNAMIC_RENDERING)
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

/// Which frame of a scene is mutated: its target and its debug views.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Variant {
    /// `Target::Capture`, no debug view (what `whiteout capture` renders by default).
    Capture,
    /// `Target::Window` without a screenshot, a stand-in image bound as the swapchain image.
    Window,
    /// `Target::Capture` with every debug view the scene's techniques offer on at once.
    EveryView,
}

/// The format a window's swapchain most often has (`context::swapchain` prefers it).
const SWAPCHAIN_FORMAT: ash::vk::Format = ash::vk::Format::B8G8R8A8_UNORM;

impl Variant {
    /// What its file names add to the scene's: `smoke`, `smoke.window`, `hair.views`.
    fn suffix(self) -> &'static str {
        match self {
            Variant::Capture => "",
            Variant::Window => ".window",
            Variant::EveryView => ".views",
        }
    }

    /// `smoke frame {describe}`.
    fn describe(self) -> &'static str {
        match self {
            Variant::Capture => "on the capture target, no debug view",
            Variant::Window => "on the window target (a stand-in swapchain image), no debug view",
            Variant::EveryView => "on the capture target, every debug view the scene offers on",
        }
    }

    fn target(self) -> Target {
        match self {
            Variant::Window => Target::Window { format: SWAPCHAIN_FORMAT, screenshot: false },
            Variant::Capture | Variant::EveryView => Target::Capture,
        }
    }

    fn views(self, objects: &SceneObjects) -> Views {
        let mut views = Views::default();
        if self == Variant::EveryView {
            objects.views().iter().for_each(|v| views.set(v.name, true));
        }
        views
    }
}

/// The host objects the target's imports are bound to: the capture's readbacks, or the
/// window's swapchain image. That stand-in is an image of the swapchain's format and usage,
/// named `swapchain` as the graph names it (so a message about it names it too), bound with
/// no view as `window.rs` binds a swapchain image; it is never presented (see `present`).
struct TargetObjects {
    readbacks: Vec<Buffer>,
    swapchain: Option<Image>,
}

impl TargetObjects {
    fn bind(ctx: &Context, exec: &mut Executor<FrameState>, outputs: &Outputs, scene: &Scene) -> TargetObjects {
        let (usage, loc) = (ash::vk::BufferUsageFlags::TRANSFER_DST, gpu_allocator::MemoryLocation::GpuToCpu);
        let pixels = u64::from(W * H);
        let hdr_bytes = pixels * whiteout_engine::color::bytes(scene.scene_colour);
        let sh = outputs.sh_readback.map(|(id, size)| (id, "sh_readback", size));
        let wanted = [outputs.ldr_readback.map(|id| (id, "ldr_readback", pixels * LDR_BYTES)), outputs.hdr_readback.map(|id| (id, "hdr_readback", hdr_bytes)), sh];
        let mut readbacks = Vec::new();
        for (id, name, size) in wanted.into_iter().flatten() {
            let b = Buffer::new(ctx, name, size, usage, loc).unwrap();
            exec.bind_buffer(id, b.buffer);
            readbacks.push(b);
        }
        let swapchain = outputs.swapchain.map(|id| {
            let usage = ash::vk::ImageUsageFlags::TRANSFER_DST | ash::vk::ImageUsageFlags::COLOR_ATTACHMENT;
            let image = Image::new(ctx, "swapchain", &rendergraph::ImageDesc::new_2d(SWAPCHAIN_FORMAT, W, H), usage).unwrap();
            exec.bind_image(id, image.image, ash::vk::ImageView::null());
            image
        });
        TargetObjects { readbacks, swapchain }
    }

    /// Stands in for vkQueuePresentKHR's check that the swapchain image is in
    /// PRESENT_SRC_KHR (VUID-VkPresentInfoKHR-pImageIndices-01430), which a stand-in never
    /// presented does not get: after the frame, a barrier on it from PRESENT_SRC_KHR to
    /// PRESENT_SRC_KHR (no layout change, no stage, no access: it orders nothing), whose
    /// `oldLayout` validation checks against the layout the frame left it in
    /// (VUID-VkImageMemoryBarrier2-oldLayout-01197).
    fn present(&self, ctx: &Context, cmd: ash::vk::CommandBuffer) {
        let Some(image) = &self.swapchain else { return };
        let range = ash::vk::ImageSubresourceRange { aspect_mask: ash::vk::ImageAspectFlags::COLOR, base_mip_level: 0, level_count: 1, base_array_layer: 0, layer_count: 1 };
        let barrier = [ash::vk::ImageMemoryBarrier2::default()
            .old_layout(ash::vk::ImageLayout::PRESENT_SRC_KHR)
            .new_layout(ash::vk::ImageLayout::PRESENT_SRC_KHR)
            .src_queue_family_index(ash::vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(ash::vk::QUEUE_FAMILY_IGNORED)
            .image(image.image)
            .subresource_range(range)];
        // SAFETY: `cmd` is recording (between begin_frame and submit_frame) and the image lives
        // until `destroy`, after the frame's fence.
        unsafe { ctx.device.cmd_pipeline_barrier2(cmd, &ash::vk::DependencyInfo::default().image_memory_barriers(&barrier)) };
    }

    fn destroy(self, ctx: &Context) {
        self.readbacks.into_iter().for_each(|b| b.destroy(ctx));
        if let Some(i) = self.swapchain {
            i.destroy(ctx);
        }
    }
}

/// Runs two frames of `scene`'s `variant` with `mutate` applied to the compiled plan, on a
/// fresh context; returns the unmutated plan and every validation message, teardown's included.
fn run(scene: &Scene, variant: Variant, mutate: impl FnOnce(&mut Plan)) -> (Plan, Vec<String>) {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut objects = SceneObjects::new(&ctx, scene).unwrap();
    let (mut graph, outputs) = objects.build(variant.target(), variant.views(&objects), W, H);
    let mut plan = compile(&ctx, &graph).unwrap();
    let original = plan.clone();
    mutate(&mut plan);
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut graph, plan).unwrap();
    objects.bind_static(&mut exec, &outputs);
    let targets = TargetObjects::bind(&ctx, &mut exec, &outputs, scene);
    let slot = ctx.frame_slot("mutation").unwrap();
    let mut prev: Option<FrameParams> = None;
    for k in 0..2 {
        ctx.begin_frame(&slot).unwrap();
        let params = FrameParams::at(scene, k as f64 / 30.0, W, H, prev.as_ref());
        prev = Some(params);
        let state = objects.prepare_frame(&params).unwrap();
        exec.record(&gpu, slot.cmd, &state).unwrap();
        targets.present(&ctx, slot.cmd);
        ctx.submit_frame(&slot, None, None).unwrap();
        ctx.wait_frame(&slot).unwrap();
    }
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    targets.destroy(&ctx);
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
    let layouts = match kind {
        Kind::Image(k) => {
            let x = &batch(plan, at).images[k];
            [x.old_layout, x.new_layout].iter().map(|l| layout_name(*l)).collect()
        }
        Kind::Buffer(_) | Kind::Memory(_) => Vec::new(),
    };
    Named { resource: resource_name(plan, at, kind), layouts }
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

/// One mutated frame: a built-in scene and its variant.
#[derive(Clone, Copy, Debug)]
struct Case {
    scene: &'static str,
    variant: Variant,
}

impl Case {
    /// `smoke`, `smoke.window`: its report's and its exemption list's file name, less `.txt`.
    fn name(self) -> String {
        format!("{}{}", self.scene, self.variant.suffix())
    }

    /// Its committed exemption list.
    fn exemption_list_path(self) -> std::path::PathBuf {
        exemption_dir().join(format!("{}.txt", self.name()))
    }
}

fn exemption_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/barrier-exemptions")
}

/// The mutation report of one case.
#[derive(Default)]
struct Report {
    text: String,
    barriers: usize,
    caught: usize,
    /// Each exempt barrier as its exemption list lists it: `pass | resource | reason`.
    exempt: Vec<String>,
    reasons: Vec<&'static Reason>,
    missed: Vec<String>,
}

impl Report {
    /// Files one deletion's outcome: caught by `m`, kept with `why`, or missed.
    fn add(&mut self, plan: &Plan, (at, kind): (Where, Kind), messages: &[String]) {
        let what = describe(plan, at, kind);
        let t = named(plan, at, kind);
        match (messages.iter().find(|m| catches(m, &t)), untracked_reason(plan, at, kind)) {
            (Some(m), _) => {
                self.caught += 1;
                self.text += &format!("caught  {what}\n        by {}\n", message_id(m));
            }
            (None, Some(why)) => {
                self.text += &format!("kept    {what}\n        uncaught ({}): {}\n", why.label, why.why);
                self.exempt.push(format!("{} | {} | {}", pass_name(plan, at), resource_name(plan, at, kind), why.label));
                self.reasons.push(why);
            }
            (None, None) => {
                // MUTATION_VERBOSE=1 writes the messages whole.
                let others: Vec<String> = messages.iter().map(|m| if std::env::var_os("MUTATION_VERBOSE").is_some() { m.clone() } else { message_id(m) }).collect();
                self.text += &format!("MISSED  {what}\n        messages that do not name it: {others:?}\n");
                self.missed.push(what);
            }
        }
    }

    fn totals(&mut self) {
        self.text += &format!("{} barriers: {} caught, {} exempt, {} missed\n", self.barriers, self.caught, self.exempt.len(), self.missed.len());
        for why in REASONS {
            self.text += &format!("  exempt, {}: {}\n", why.label, self.reasons.iter().filter(|r| **r == why).count());
        }
    }
}

fn mutate_every_barrier(case: Case) -> Report {
    let (dir, _) = support::built_in_scenes();
    let scene = Scene::load(&dir.join(format!("{}.toml", case.scene))).unwrap();
    let (plan, clean) = run(&scene, case.variant, |_| {});
    assert!(clean.is_empty(), "{}: the unmutated frame must be clean: {clean:#?}", case.name());
    let barriers = all_barriers(&plan);
    let mut r = Report { barriers: barriers.len(), ..Default::default() };
    r.text = format!("barrier mutation report ({} frame {}, {W}x{H}, 2 frames per mutation)\n", case.scene, case.variant.describe());
    for &(at, kind) in &barriers {
        let (_, messages) = run(&scene, case.variant, |p| {
            let b = batch_mut(p, at);
            match kind {
                Kind::Image(k) => drop(b.images.remove(k)),
                Kind::Buffer(k) => drop(b.buffers.remove(k)),
                Kind::Memory(k) => drop(b.memory.remove(k)),
            }
        });
        r.add(&plan, (at, kind), &messages);
    }
    r.totals();
    r
}

/// The header of a case's exemption list.
fn exemption_header(case: Case) -> String {
    format!(
        "{} frame {}:\n\
         the barriers no validation message catches when deleted, each kept for a reason\n\
         (engine/tests/barrier_mutation.rs gives each reason whole). One per line, sorted:\n\
         pass | resource | reason (pass `final`: the end-of-frame batch). The test fails on an\n\
         exempt barrier this list lacks and on a line it does not produce.\n\
         Written only by ci/update-goldens.sh {} (WHITEOUT_UPDATE_GOLDENS=1); say why in the commit.",
        case.scene,
        case.variant.describe(),
        case.scene
    )
}

fn check_case(case: Case) {
    let r = mutate_every_barrier(case);
    eprintln!("{}", r.text);
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../target/barrier-mutation/{}.txt", case.name()));
    let _ = std::fs::create_dir_all(out.parent().unwrap());
    let _ = std::fs::write(&out, &r.text);
    let name = case.name();
    assert!(r.barriers >= 5, "{name}: the frame plans only {} barriers", r.barriers);
    assert!(r.missed.is_empty(), "{name}: barriers nobody catches (redundant, or a missing reason): {:#?}\n{}", r.missed, r.text);
    if let Err(e) = expected_list::check(&case.exemption_list_path(), case.scene, &exemption_header(case), &r.exempt) {
        panic!("{name}: the exempt barriers are not the listed ones: {e}");
    }
}

macro_rules! cases {
    ($($test:ident => $scene:literal $variant:ident),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_case(Case { scene: $scene, variant: Variant::$variant });
            }
        )*

        /// Every built-in scene has its mutation test above.
        #[test]
        fn every_built_in_scene_is_mutated() {
            let (_, names) = support::built_in_scenes();
            let tested = [$(($scene, Variant::$variant)),*];
            for n in &names {
                assert!(tested.contains(&(n.as_str(), Variant::Capture)), "no barrier mutation test for scene {n}");
            }
        }

        /// Every exemption list belongs to a case above (a case's list that is gone fails
        /// its case).
        #[test]
        fn every_exemption_list_is_a_case() {
            let cases: Vec<String> = [$(Case { scene: $scene, variant: Variant::$variant }),*].iter().map(|c| format!("{}.txt", c.name())).collect();
            for e in std::fs::read_dir(exemption_dir()).unwrap() {
                let file = e.unwrap().file_name().to_string_lossy().into_owned();
                assert!(cases.contains(&file), "{} is no case's exemption list", exemption_dir().join(file).display());
            }
        }
    };
}

// The window target for `smoke` (its graph without readbacks: the present blit and the
// swapchain's final transition) and `whiteout` (the most passes, where a different end of
// frame moves the most lifetimes and aliasing); every debug view for `hair` and `particles`,
// the two scenes that offer all three (overlay, shadow_frustum, hair-shadow) and each a
// different user of hair-shadow. `whiteout` offers all three too but is the slowest scene
// to mutate, and its window case already doubles it.
cases! {
    smoke_barriers_are_each_caught_when_deleted => "smoke" Capture,
    face_barriers_are_each_caught_when_deleted => "face" Capture,
    cloth_barriers_are_each_caught_when_deleted => "cloth" Capture,
    materials_barriers_are_each_caught_when_deleted => "materials" Capture,
    ice_barriers_are_each_caught_when_deleted => "ice" Capture,
    lighting_barriers_are_each_caught_when_deleted => "lighting" Capture,
    lightmap_barriers_are_each_caught_when_deleted => "lightmap" Capture,
    tonemap_barriers_are_each_caught_when_deleted => "tonemap" Capture,
    terrain_barriers_are_each_caught_when_deleted => "terrain" Capture,
    height_fog_barriers_are_each_caught_when_deleted => "height_fog" Capture,
    prt_barriers_are_each_caught_when_deleted => "prt" Capture,
    particles_barriers_are_each_caught_when_deleted => "particles" Capture,
    hair_barriers_are_each_caught_when_deleted => "hair" Capture,
    whiteout_barriers_are_each_caught_when_deleted => "whiteout" Capture,
    smoke_barriers_are_each_caught_when_deleted_on_the_window_target => "smoke" Window,
    whiteout_barriers_are_each_caught_when_deleted_on_the_window_target => "whiteout" Window,
    hair_barriers_are_each_caught_when_deleted_with_every_view => "hair" EveryView,
    particles_barriers_are_each_caught_when_deleted_with_every_view => "particles" EveryView,
}
