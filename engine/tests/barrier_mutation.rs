//! Mutation test of the barrier planner: for the smoke frame (MSAA raster + resolve, compute,
//! transfers, host readback), delete each planned barrier in turn and run two frames under
//! validation with synchronization validation. Every barrier must be caught by some message
//! (a SYNC-HAZARD, or a layout error when it carried a transition) unless it is one the
//! specification requires but sync validation does not track; those are listed with the
//! reason. The report goes to stderr and to target/barrier-mutation.txt.
use rendergraph::{Access, Plan};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{FrameParams, Target, HDR_BYTES, LDR_BYTES};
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
        Kind::Memory(k) => format!("memory barrier {k}"),
    };
    format!("{place}: {what}")
}

/// Why a barrier that no message catches is still required, or None if it must be caught.
fn untracked_reason(plan: &Plan, at: Where, kind: Kind) -> Option<&'static str> {
    let mut p = plan.clone();
    let b = batch_mut(&mut p, at);
    match kind {
        Kind::Buffer(k) if b.buffers[k].dst_access.contains(Access::HostRead.info().access) => {
            Some("host visibility of a readback (HOST/HOST_READ): the spec requires it before the host reads, but sync validation does not track host accesses")
        }
        Kind::Buffer(k) if crosses_frames(plan, at, b.buffers[k].buffer) => {
            Some("orders a persistent import (the tone map's adaptation state) against its use by the previous or next frame, which is another queue submission: sync validation 1.3.239 finds hazards within a submission only")
        }
        Kind::Image(k) if b.images[k].old_layout == ash::vk::ImageLayout::UNDEFINED && discarded_clear(plan, at, b.images[k].image) => {
            Some("layout transition of a cleared, discarded (store DONT_CARE) attachment out of UNDEFINED: the spec requires the attachment to be in VkRenderingAttachmentInfo::imageLayout, but validation 1.3.239 does not report such an attachment left in UNDEFINED")
        }
        _ => None,
    }
}

/// Whether a buffer barrier at `at` pairs this frame's access with another frame's: the
/// end-of-frame transition of a buffer that frames read and write (not a host readback), or
/// the first barrier of such a buffer in the frame.
fn crosses_frames(plan: &Plan, at: Where, buffer: rendergraph::ResourceId) -> bool {
    let persistent = plan.final_barriers.buffers.iter().any(|b| b.buffer == buffer && !b.dst_access.contains(Access::HostRead.info().access));
    match at {
        Where::Final => persistent,
        Where::Pass(i) => persistent && !plan.passes[..i].iter().any(|p| p.barriers.buffers.iter().any(|b| b.buffer == buffer)),
    }
}

/// Whether `image` is an attachment of the pass at `at` that is cleared and not stored.
fn discarded_clear(plan: &Plan, at: Where, image: rendergraph::ResourceId) -> bool {
    let Where::Pass(i) = at else { return false };
    let Some(r) = &plan.passes[i].rendering else { return false };
    let dont_care = ash::vk::AttachmentStoreOp::DONT_CARE;
    let clear = |l: &rendergraph::LoadOp| matches!(l, rendergraph::LoadOp::Clear(_) | rendergraph::LoadOp::ClearDepth(_));
    r.color.iter().any(|c| c.image == image && c.store == dont_care && clear(&c.load))
        || r.depth.as_ref().is_some_and(|d| d.image == image && d.store == dont_care && clear(&d.load))
}

/// Runs two frames with `mutate` applied to the compiled plan; returns the validation messages.
fn run(mutate: impl FnOnce(&mut Plan)) -> (Plan, Vec<String>) {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut objects = SceneObjects::new(&ctx, &smoke_scene()).unwrap();
    let (mut graph, outputs) = objects.build(Target::Capture, Default::default(), W, H);
    let mut plan = compile(&ctx, &graph).unwrap();
    let original = plan.clone();
    mutate(&mut plan);
    let gpu = ctx.gpu();
    let mut exec = rendergraph::executor::Executor::new(&gpu, &mut ctx.allocator(), &mut graph, plan).unwrap();
    let (usage, loc) = (ash::vk::BufferUsageFlags::TRANSFER_DST, gpu_allocator::MemoryLocation::GpuToCpu);
    let ldr = Buffer::new(&ctx, "ldr_readback", (W * H) as u64 * LDR_BYTES, usage, loc).unwrap();
    let hdr = Buffer::new(&ctx, "hdr_readback", (W * H) as u64 * HDR_BYTES, usage, loc).unwrap();
    objects.bind_static(&mut exec, &outputs);
    exec.bind_buffer(outputs.ldr_readback.unwrap(), ldr.buffer);
    exec.bind_buffer(outputs.hdr_readback.unwrap(), hdr.buffer);
    let slot = ctx.frame_slot("mutation").unwrap();
    for k in 0..2 {
        ctx.begin_frame(&slot).unwrap();
        let params = FrameParams { time: k as f64 / 30.0, width: W, height: H, ..Default::default() };
        let state = objects.prepare_frame(&params).unwrap();
        exec.record(&gpu, slot.cmd, &state).unwrap();
        ctx.submit_frame(&slot, None, None).unwrap();
        ctx.wait_frame(&slot).unwrap();
    }
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    ldr.destroy(&ctx);
    hdr.destroy(&ctx);
    objects.destroy(&ctx);
    (original, ctx.validation_messages())
}

fn message_id(m: &str) -> String {
    m.split_whitespace().nth(1).unwrap_or(m).trim_end_matches(':').to_string()
}

#[test]
fn every_planned_barrier_is_needed_and_caught_when_deleted() {
    let (plan, clean) = run(|_| {});
    assert!(clean.is_empty(), "the unmutated frame must be clean: {clean:#?}");
    let barriers = all_barriers(&plan);
    assert!(barriers.len() >= 5, "the smoke frame plans {} barriers", barriers.len());
    let mut report = String::from("barrier mutation report (smoke frame, 2 frames per mutation)\n");
    let mut uncaught = Vec::new();
    for &(at, kind) in &barriers {
        let (_, messages) = run(|p| {
            let b = batch_mut(p, at);
            match kind {
                Kind::Image(k) => drop(b.images.remove(k)),
                Kind::Buffer(k) => drop(b.buffers.remove(k)),
                Kind::Memory(k) => drop(b.memory.remove(k)),
            }
        });
        let what = describe(&plan, at, kind);
        match (messages.first(), untracked_reason(&plan, at, kind)) {
            (Some(m), _) => report += &format!("caught  {what}\n        by {}\n", message_id(m)),
            (None, Some(why)) => report += &format!("kept    {what}\n        uncaught: {why}\n"),
            (None, None) => {
                report += &format!("MISSED  {what}\n");
                uncaught.push(what);
            }
        }
    }
    eprintln!("{report}");
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/barrier-mutation.txt");
    let _ = std::fs::create_dir_all(out.parent().unwrap());
    let _ = std::fs::write(&out, &report);
    assert!(uncaught.is_empty(), "barriers nobody catches (redundant, or a missing reason): {uncaught:#?}\n{report}");
}

fn smoke_scene() -> whiteout_engine::scene::Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/smoke.toml");
    whiteout_engine::scene::Scene::load(&p).unwrap()
}
