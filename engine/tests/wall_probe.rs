//! The wall probe (`wall_probe`): a pass's time from the wall clock, as the difference of a
//! graph of k instances and one of 2k, over k. Under validation with synchronization
//! validation. No assertion here reads a time against a fixed figure.
mod support;
use ash::vk;
use rendergraph::{Access, Stage};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame_state::{FrameGraph, FrameParams};
use whiteout_engine::memory::{Buffer, Image};
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas};
use whiteout_engine::techniques::prt::sh_project::ShProject;
use whiteout_engine::techniques::tonemap::run::upload_rgba;
use whiteout_engine::wall_probe::{at, copies, import_input, keep, per_instance, MAX_INSTANCES};

const HELD: Access = Access::SampledRead(Stage::Fragment);

fn image(ctx: &Context, w: u32, h: u32) -> (Image, Image) {
    let px: Vec<[f32; 4]> = (0..w * h).map(|i| [i as f32, 1.0, 2.0, 1.0]).collect();
    let src = upload_rgba(ctx, w, h, vk::Format::R32G32B32A32_SFLOAT, &px).unwrap();
    let dst = Image::new(ctx, "copy_target", &src.desc, vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED).unwrap();
    (src, dst)
}

/// A family of copies is read the same at k and at 2k instances: the two per-instance figures
/// agree within the scatter the probe states for each (its runs' ranges), and a 16 MB copy
/// costs something. What the probe itself decides from readings (the floor, the caps) is
/// tested on made-up devices in `wall_probe`'s unit tests; speed is the bench's.
#[test]
fn a_copy_reads_the_same_per_instance_at_k_and_2k_within_the_stated_scatter() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let state = FrameParams::default().into();
    let (src, dst) = image(&ctx, 1024, 1024);
    let build = |n| Ok(copies(&src, HELD, &dst, n));
    let r = per_instance(&ctx, state, 3, &build).unwrap();
    let twice = at(&ctx, state, 3, &build, 2 * r.instances).unwrap();
    eprintln!("16 MB copies: {r:?}\n at 2k: {twice:?}");
    assert!(r.instances.is_power_of_two() && r.instances <= MAX_INSTANCES, "{r:?}");
    assert!(r.per_instance_ms > 0.0 && twice.per_instance_ms > 0.0, "a 16 MB copy read as free: {r:?} {twice:?}");
    let apart = (r.per_instance_ms - twice.per_instance_ms).abs();
    assert!(apart <= r.scatter_ms + twice.scatter_ms, "k and 2k read {apart:.4} ms apart a copy, beyond the stated scatter: {r:?} {twice:?}");
    src.destroy(&ctx);
    dst.destroy(&ctx);
    support::finish_clean(ctx);
}

/// `keep` holds every instance live: without it the graph would cull instances whose results
/// nobody reads (here: all of them).
#[test]
fn keep_holds_every_instance_of_a_family_live() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let face = 16u32;
    let atlas = upload_atlas(&ctx, face, &stored_atlas(&vec![[0.5, 0.25, 1.0]; 6 * 16 * 16])).unwrap();
    let project = ShProject::new(&ctx, 2, face).unwrap();
    let sink = Buffer::new(&ctx, "sink", 4, vk::BufferUsageFlags::STORAGE_BUFFER, gpu_allocator::MemoryLocation::GpuOnly).unwrap();
    let mut g = FrameGraph::typed();
    let (input, bind) = import_input(&mut g, "atlas", &atlas, Access::SampledRead(Stage::Compute));
    let outputs: Vec<_> = (0..3).map(|_| project.add_passes(&mut g, &input, None)).collect();
    let kept = keep(&mut g, &outputs, sink.buffer);
    let runs = whiteout_engine::graph_run::run_graph(&ctx, g, &[bind, kept], 1, &mut |_| Ok(FrameParams::default().into())).unwrap();
    let count = |name: &str| runs.names.iter().filter(|n| *n == name).count();
    assert_eq!((count("sh_project"), count("wall_probe_keep")), (3, 1), "live passes: {:?}", runs.names);
    assert!(runs.execute_ms[0] > 0.0 && runs.execute_ms[0] <= runs.wall_ms[0], "{runs:?}");
    project.destroy(&ctx);
    sink.destroy(&ctx);
    atlas.destroy(&ctx);
    support::finish_clean(ctx);
}
