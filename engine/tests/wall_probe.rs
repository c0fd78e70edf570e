//! The wall probe (`wall_probe`): a pass's time from the wall clock, as the difference of a
//! graph of k instances and one of 2k, over k. Under validation with synchronization
//! validation.
mod support;
use ash::vk;
use rendergraph::{Access, Stage};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame_state::{FrameGraph, FrameParams};
use whiteout_engine::memory::{Buffer, Image};
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas};
use whiteout_engine::techniques::prt::sh_project::ShProject;
use whiteout_engine::techniques::tonemap::run::upload_rgba;
use whiteout_engine::wall_probe::{copies, import_input, keep, per_instance, MAX_INSTANCES, MIN_DIFFERENCE_MS};

const HELD: Access = Access::SampledRead(Stage::Fragment);

fn image(ctx: &Context, w: u32, h: u32) -> (Image, Image) {
    let px: Vec<[f32; 4]> = (0..w * h).map(|i| [i as f32, 1.0, 2.0, 1.0]).collect();
    let src = upload_rgba(ctx, w, h, vk::Format::R32G32B32A32_SFLOAT, &px).unwrap();
    let dst = Image::new(ctx, "copy_target", &src.desc, vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED).unwrap();
    (src, dst)
}

/// A family of copies is measured: its k and 2k graphs differ by at least the floor, and one
/// instance is that difference over k. Speed itself is the bench's (`whiteout bench` notes the
/// ratios); here the check is that the probe reads what the device spends per instance and
/// not ~0, as llvmpipe's timestamps around transfers and dispatches do.
#[test]
fn a_copy_family_is_measured_from_the_difference_of_k_and_2k_instances() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let state = FrameParams::default().into();
    let (src, dst) = image(&ctx, 1024, 1024);
    let r = per_instance(&ctx, state, 3, &|n| Ok(copies(&src, HELD, &dst, n))).unwrap();
    eprintln!("16 MB copies: {r:?}");
    assert!(r.measured && r.wall_2k_ms - r.wall_k_ms >= MIN_DIFFERENCE_MS, "a 16 MB copy must be measurable within {MAX_INSTANCES} instances: {r:?}");
    assert!(r.instances.is_power_of_two() && r.instances <= MAX_INSTANCES, "{r:?}");
    assert!(r.per_instance_ms > 0.0 && (r.per_instance_ms * r.instances as f64 - (r.wall_2k_ms - r.wall_k_ms)).abs() < 1e-9, "{r:?}");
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
