//! One test per error and per compiler phase, each named after the case it proves.

use rendergraph::vk;
use rendergraph::*;

const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

fn hdr(w: u32, h: u32) -> ImageDesc {
    ImageDesc::new_2d(HDR, w, h)
}

fn swapchain(g: &mut Graph) -> ImageHandle {
    let out = g.import_image(
        "swapchain",
        ImageDesc::new_2d(vk::Format::B8G8R8A8_UNORM, 64, 64),
        ImageImport { initial: None, final_access: Access::Present, read_only: false },
    );
    g.export_image(&out);
    out
}

/// A raster pass that samples `inputs` and writes the swapchain.
fn present(g: &mut Graph, out: &mut ImageHandle, inputs: &[&ImageHandle]) -> PassId {
    let mut p = g.add_pass("present", PassKind::Raster);
    for i in inputs {
        p.read_image(i, Access::SampledRead(Stage::Fragment));
    }
    p.color_attachment(out, LoadOp::DontCare);
    p.id()
}

fn compile(g: &Graph) -> Result<Plan, GraphError> {
    g.compile(&NullDevice)
}

fn pass<'p>(plan: &'p Plan, name: &str) -> &'p PlannedPass {
    plan.passes.iter().find(|p| p.name == name).unwrap_or_else(|| panic!("no live pass {name}"))
}

// ---------------------------------------------------------------- errors, one per variant

#[test]
fn cycle_when_a_pass_samples_the_image_it_writes() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("feedback", hdr(64, 64));
    {
        let mut p = g.add_pass("loop", PassKind::Compute);
        p.write_image(&mut img, Access::StorageWrite(Stage::Compute));
        p.read_image(&img, Access::StorageRead(Stage::Compute));
    }
    present(&mut g, &mut out, &[&img]);
    let err = compile(&g).unwrap_err();
    assert_eq!(err, GraphError::Cycle { passes: vec!["loop".into()] });
    assert!(err.to_string().contains("loop"));
}

#[test]
fn read_before_write_of_a_transient_names_pass_and_resource() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let never_written = g.create_image("gbuffer", hdr(64, 64));
    present(&mut g, &mut out, &[&never_written]);
    let err = compile(&g).unwrap_err();
    assert_eq!(err, GraphError::ReadBeforeWrite { pass: "present".into(), resource: "gbuffer".into() });
    let text = err.to_string();
    assert!(text.contains("'present'") && text.contains("'gbuffer'"), "{text}");
}

#[test]
fn read_before_write_of_an_import_whose_contents_are_undefined() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let history = g.import_image(
        "history",
        hdr(64, 64),
        ImageImport { initial: None, final_access: Access::SampledRead(Stage::Fragment), read_only: true },
    );
    present(&mut g, &mut out, &[&history]);
    assert!(matches!(compile(&g), Err(GraphError::ReadBeforeWrite { .. })));
}

#[test]
fn double_write_when_two_passes_write_from_the_same_version() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("hdr", hdr(64, 64));
    let forged = ImageHandle { id: img.id(), version: 0 };
    g.add_pass("first", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    let mut again = forged;
    g.add_pass("second", PassKind::Compute).write_image(&mut again, Access::StorageWrite(Stage::Compute));
    present(&mut g, &mut out, &[&img]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::DoubleWrite {
            pass: "second".into(),
            other_pass: "first".into(),
            resource: "hdr".into(),
            version: 1
        }
    );
}

#[test]
fn write_to_read_only_import_is_rejected() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut lut = g.import_image(
        "lut",
        hdr(16, 16),
        ImageImport {
            initial: Some(Access::SampledRead(Stage::Fragment)),
            final_access: Access::SampledRead(Stage::Fragment),
            read_only: true,
        },
    );
    g.add_pass("bake", PassKind::Compute).write_image(&mut lut, Access::StorageWrite(Stage::Compute));
    present(&mut g, &mut out, &[&lut]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::WriteToReadOnlyImport { pass: "bake".into(), resource: "lut".into() }
    );
}

fn unsupported_reason(g: &Graph) -> (String, String, Access, String) {
    match compile(g) {
        Err(GraphError::UnsupportedAccess { pass, resource, access, reason }) => (pass, resource, access, reason),
        other => panic!("expected UnsupportedAccess, got {other:?}"),
    }
}

#[test]
fn unsupported_access_depth_attachment_on_a_color_format() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut color = g.create_image("color", hdr(64, 64));
    g.add_pass("depth_pass", PassKind::Raster).depth_attachment(&mut color, LoadOp::ClearDepth(1.0));
    present(&mut g, &mut out, &[&color]);
    let (pass, resource, access, reason) = unsupported_reason(&g);
    assert_eq!((pass.as_str(), resource.as_str(), access), ("depth_pass", "color", Access::DepthAttachmentWrite));
    assert!(reason.contains("depth"), "{reason}");
}

#[test]
fn unsupported_access_color_attachment_on_a_depth_format() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut depth = g.create_image("depth", ImageDesc::new_2d(vk::Format::D32_SFLOAT, 64, 64));
    g.add_pass("draw", PassKind::Raster).color_attachment(&mut depth, LoadOp::Clear([0.0; 4]));
    present(&mut g, &mut out, &[&depth]);
    assert_eq!(unsupported_reason(&g).2, Access::ColorAttachmentWrite);
}

#[test]
fn unsupported_access_vertex_buffer_on_an_image() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("img", hdr(64, 64));
    g.add_pass("fill", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.read_image(&img, Access::VertexBuffer);
        p.color_attachment(&mut out, LoadOp::DontCare);
    }
    let (pass, _, access, reason) = unsupported_reason(&g);
    assert_eq!((pass.as_str(), access), ("draw", Access::VertexBuffer));
    assert!(reason.contains("buffer-only"), "{reason}");
}

#[test]
fn unsupported_access_host_read_inside_a_pass() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut buf = g.create_buffer("buf", BufferDesc::new(256));
    g.add_pass("fill", PassKind::Compute).write_buffer(&mut buf, Access::StorageWrite(Stage::Compute));
    g.add_pass("peek", PassKind::Compute).read_buffer(&buf, Access::HostRead);
    present(&mut g, &mut out, &[]);
    assert_eq!(unsupported_reason(&g).2, Access::HostRead);
}

#[test]
fn unsupported_access_attachment_in_a_compute_pass() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    g.add_pass("not_raster", PassKind::Compute).color_attachment(&mut out, LoadOp::DontCare);
    assert_eq!(unsupported_reason(&g).0, "not_raster");
}

#[test]
fn unsupported_access_sampled_and_color_attachment_of_one_image_in_one_pass() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("img", hdr(64, 64));
    g.add_pass("fill", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("feedback", PassKind::Raster);
        p.read_image(&img, Access::SampledRead(Stage::Fragment));
        p.color_attachment(&mut img, LoadOp::Load);
    }
    present(&mut g, &mut out, &[&img]);
    let (_, _, _, reason) = unsupported_reason(&g);
    assert!(reason.contains("conflicts"), "{reason}");
}

#[test]
fn resolve_not_attachment_when_source_is_not_a_color_attachment_of_the_pass() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut msaa = g.create_image("msaa", hdr(64, 64).samples(vk::SampleCountFlags::TYPE_4));
    let mut target = g.create_image("resolved", hdr(64, 64));
    g.add_pass("draw", PassKind::Raster).color_attachment(&mut msaa, LoadOp::Clear([0.0; 4]));
    {
        let mut p = g.add_pass("resolve_elsewhere", PassKind::Raster);
        p.resolve_into(&msaa, &mut target);
    }
    present(&mut g, &mut out, &[&target]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::ResolveNotAttachment { pass: "resolve_elsewhere".into(), resource: "msaa".into() }
    );
}

#[test]
fn resolve_sample_mismatch_when_source_is_single_sampled() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut single = g.create_image("single", hdr(64, 64));
    let mut target = g.create_image("resolved", hdr(64, 64));
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.color_attachment(&mut single, LoadOp::Clear([0.0; 4]));
        p.resolve_into(&single, &mut target);
    }
    present(&mut g, &mut out, &[&target]);
    match compile(&g) {
        Err(GraphError::ResolveSampleMismatch { pass, source_image, target, reason }) => {
            assert_eq!((pass.as_str(), source_image.as_str(), target.as_str()), ("draw", "single", "resolved"));
            assert!(reason.contains("1 sample"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn resolve_sample_mismatch_when_formats_differ() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut msaa = g.create_image("msaa", hdr(64, 64).samples(vk::SampleCountFlags::TYPE_4));
    let mut target = g.create_image("ldr", ImageDesc::new_2d(vk::Format::R8G8B8A8_UNORM, 64, 64));
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.color_attachment(&mut msaa, LoadOp::Clear([0.0; 4]));
        p.resolve_into(&msaa, &mut target);
    }
    present(&mut g, &mut out, &[&target]);
    assert!(matches!(compile(&g), Err(GraphError::ResolveSampleMismatch { .. })));
}

#[test]
fn attachment_extent_mismatch_between_color_and_depth() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut color = g.create_image("color", hdr(64, 64));
    let mut depth = g.create_image("depth", ImageDesc::new_2d(vk::Format::D32_SFLOAT, 32, 32));
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.color_attachment(&mut color, LoadOp::Clear([0.0; 4]));
        p.depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
    }
    present(&mut g, &mut out, &[&color]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::AttachmentExtentMismatch {
            pass: "draw".into(),
            resource: "depth".into(),
            width: 64,
            height: 64,
            found_width: 32,
            found_height: 32
        }
    );
}

#[test]
fn attachment_sample_mismatch_between_color_and_depth() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut color = g.create_image("color", hdr(64, 64));
    let mut depth = g.create_image(
        "depth",
        ImageDesc::new_2d(vk::Format::D32_SFLOAT, 64, 64).samples(vk::SampleCountFlags::TYPE_4),
    );
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.color_attachment(&mut color, LoadOp::Clear([0.0; 4]));
        p.depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
    }
    present(&mut g, &mut out, &[&color]);
    assert!(matches!(compile(&g), Err(GraphError::AttachmentSampleMismatch { expected: 1, found: 4, .. })));
}

#[test]
fn export_not_imported_for_a_transient_output() {
    let mut g = Graph::new();
    let mut img = g.create_image("transient", hdr(64, 64));
    g.add_pass("fill", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    g.export_image(&img);
    assert_eq!(compile(&g).unwrap_err(), GraphError::ExportNotImported { resource: "transient".into() });
}

#[test]
fn no_outputs_when_nothing_is_exported() {
    let mut g = Graph::new();
    let mut img = g.create_image("img", hdr(64, 64));
    g.add_pass("fill", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    assert_eq!(compile(&g).unwrap_err(), GraphError::NoOutputs);
}

#[test]
fn stale_read_of_an_overwritten_version() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("hdr", hdr(64, 64));
    g.add_pass("first", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    let v1 = ImageHandle { id: img.id(), version: img.version };
    g.add_pass("second", PassKind::Compute).write_image(&mut img, Access::StorageReadWrite(Stage::Compute));
    present(&mut g, &mut out, &[&v1]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::StaleRead { pass: "present".into(), resource: "hdr".into(), read_version: 1, current_version: 2 }
    );
}

#[test]
fn unknown_resource_from_a_forged_handle() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let ghost = ImageHandle { id: ResourceId(99), version: 0 };
    present(&mut g, &mut out, &[&ghost]);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::UnknownResource { pass: "present".into(), resource: ResourceId(99) }
    );
}

// ---------------------------------------------------------------- cull

#[test]
fn cull_drops_a_pass_whose_output_nobody_reads_and_reports_it_by_name() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut used = g.create_image("used", hdr(64, 64));
    let mut debug = g.create_image("debug", hdr(64, 64));
    g.add_pass("scene", PassKind::Compute).write_image(&mut used, Access::StorageWrite(Stage::Compute));
    let dbg = {
        let mut p = g.add_pass("debug_view", PassKind::Compute);
        p.read_image(&used, Access::SampledRead(Stage::Compute));
        p.write_image(&mut debug, Access::StorageWrite(Stage::Compute));
        p.id()
    };
    present(&mut g, &mut out, &[&used]);
    let plan = compile(&g).unwrap();
    assert_eq!(plan.culled, vec![dbg]);
    assert_eq!(plan.summary().culled_passes, vec!["debug_view".to_string()]);
    assert_eq!(plan.passes.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(), ["scene", "present"]);
    assert!(!plan.resources[debug.id().0 as usize].live);
    assert!(plan.memory.placements[debug.id().0 as usize].is_none());
}

#[test]
fn cull_keeps_the_writer_of_a_version_a_live_pass_loads() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("accum", hdr(64, 64));
    g.add_pass("clear", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    g.add_pass("accumulate", PassKind::Compute).write_image(&mut img, Access::StorageReadWrite(Stage::Compute));
    present(&mut g, &mut out, &[&img]);
    let plan = compile(&g).unwrap();
    assert!(plan.culled.is_empty());
}

// ---------------------------------------------------------------- order

#[test]
fn order_is_stable_with_ties_in_declaration_order() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut imgs: Vec<ImageHandle> = (0..4).map(|i| g.create_image(&format!("i{i}"), hdr(8, 8))).collect();
    for (i, img) in imgs.iter_mut().enumerate() {
        g.add_pass(&format!("independent{i}"), PassKind::Compute)
            .write_image(img, Access::StorageWrite(Stage::Compute));
    }
    let refs: Vec<&ImageHandle> = imgs.iter().collect();
    present(&mut g, &mut out, &refs);
    let plan = compile(&g).unwrap();
    let names: Vec<&str> = plan.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["independent0", "independent1", "independent2", "independent3", "present"]);
}

#[test]
fn war_orders_a_writer_after_the_readers_of_the_previous_version() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("shared", hdr(8, 8));
    let mut a = g.create_image("a", hdr(8, 8));
    let mut b = g.create_image("b", hdr(8, 8));
    g.add_pass("write1", PassKind::Compute).write_image(&mut img, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("reader", PassKind::Compute);
        p.read_image(&img, Access::StorageRead(Stage::Compute));
        p.write_image(&mut a, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("write2", PassKind::Compute);
        p.write_image(&mut img, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("reader2", PassKind::Compute);
        p.read_image(&img, Access::SampledRead(Stage::Compute));
        p.write_image(&mut b, Access::StorageWrite(Stage::Compute));
    }
    present(&mut g, &mut out, &[&a, &b]);
    let plan = compile(&g).unwrap();
    let at = |n: &str| plan.passes.iter().position(|p| p.name == n).unwrap();
    assert!(at("reader") < at("write2"));
    assert!(at("write1") < at("write2"));
    // Same layout (GENERAL), so the WAR hazard is an execution dependency only.
    let war = pass(&plan, "write2").barriers.image(img.id()).copied().expect("WAR barrier");
    assert_eq!(war.src_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
    assert_eq!(war.src_access, vk::AccessFlags2::NONE);
    assert_eq!(war.old_layout, war.new_layout);
}

// ---------------------------------------------------------------- lifetimes

#[test]
fn lifetimes_are_first_and_last_use_indices_in_plan_passes() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut a = g.create_image("a", hdr(8, 8));
    let mut b = g.create_image("b", hdr(8, 8));
    g.add_pass("make_a", PassKind::Compute).write_image(&mut a, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("a_to_b", PassKind::Compute);
        p.read_image(&a, Access::SampledRead(Stage::Compute));
        p.write_image(&mut b, Access::StorageWrite(Stage::Compute));
    }
    present(&mut g, &mut out, &[&b]);
    let plan = compile(&g).unwrap();
    let ra = &plan.resources[a.id().0 as usize];
    let rb = &plan.resources[b.id().0 as usize];
    assert_eq!((ra.first_use, ra.last_use), (Some(0), Some(1)));
    assert_eq!((rb.first_use, rb.last_use), (Some(1), Some(2)));
    assert!(ra.image_usage.contains(vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED));
    let sc = &plan.resources[out.id().0 as usize];
    assert!(sc.imported && plan.memory.placements[out.id().0 as usize].is_none());
}

// ---------------------------------------------------------------- aliasing

#[test]
fn aliasing_places_images_with_disjoint_lifetimes_at_the_same_offset() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut a = g.create_image("a", hdr(64, 64));
    let mut b = g.create_image("b", hdr(64, 64));
    let mut c = g.create_image("c", hdr(64, 64));
    g.add_pass("make_a", PassKind::Compute).write_image(&mut a, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("a_to_b", PassKind::Compute);
        p.read_image(&a, Access::SampledRead(Stage::Compute));
        p.write_image(&mut b, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("b_to_c", PassKind::Compute);
        p.read_image(&b, Access::SampledRead(Stage::Compute));
        p.write_image(&mut c, Access::StorageWrite(Stage::Compute));
    }
    present(&mut g, &mut out, &[&c]);
    let plan = compile(&g).unwrap();
    let place = |h: &ImageHandle| plan.memory.placements[h.id().0 as usize].unwrap();
    // a lives [0,1], b [1,2], c [2,3]: a and c never overlap, a and b do.
    assert_eq!((place(&a).heap, place(&a).offset), (place(&c).heap, place(&c).offset));
    assert_ne!(place(&a).offset, place(&b).offset);
    let size = 64 * 64 * 8;
    let t = plan.memory.transient_bytes;
    assert_eq!((t.unaliased, t.aliased, t.peak_live), (3 * size, 2 * size, 2 * size));
}

#[test]
fn aliasing_keeps_images_and_buffers_in_separate_heaps() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("img", hdr(64, 64));
    let mut buf = g.create_buffer("buf", BufferDesc::new(1024));
    {
        let mut p = g.add_pass("make", PassKind::Compute);
        p.write_image(&mut img, Access::StorageWrite(Stage::Compute));
        p.write_buffer(&mut buf, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("present", PassKind::Raster);
        p.read_image(&img, Access::SampledRead(Stage::Fragment));
        p.read_buffer(&buf, Access::UniformRead(Stage::Fragment));
        p.color_attachment(&mut out, LoadOp::DontCare);
    }
    let plan = compile(&g).unwrap();
    let hi = plan.memory.placements[img.id().0 as usize].unwrap().heap;
    let hb = plan.memory.placements[buf.id().0 as usize].unwrap().heap;
    assert_ne!(hi, hb);
    assert_eq!(plan.memory.heaps[hi].kind, HeapKind::Images);
    assert_eq!(plan.memory.heaps[hb].kind, HeapKind::Buffers);
    assert!(plan.resources[buf.id().0 as usize]
        .buffer_usage
        .contains(vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER));
}

#[test]
fn synthetic_deferred_frame_meets_the_memory_targets() {
    let plan = synthetic::deferred_frame(1920, 1080).compile(&NullDevice).unwrap();
    let t = plan.memory.transient_bytes;
    eprintln!(
        "deferred 1080p f16 4xMSAA: unaliased {} MiB, aliased {} MiB, peak_live {} MiB",
        t.unaliased >> 20,
        t.aliased >> 20,
        t.peak_live >> 20
    );
    assert!(t.aliased as f64 <= 0.6 * t.unaliased as f64, "{t:?}");
    assert!(t.aliased as f64 <= 1.05 * t.peak_live as f64, "{t:?}");
}

// ---------------------------------------------------------------- barriers

#[test]
fn raw_color_attachment_to_sampled_read_barrier() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("lit", hdr(64, 64));
    g.add_pass("draw", PassKind::Raster).color_attachment(&mut img, LoadOp::Clear([0.0; 4]));
    present(&mut g, &mut out, &[&img]);
    let plan = compile(&g).unwrap();
    let b = *pass(&plan, "present").barriers.image(img.id()).expect("RAW barrier");
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(b.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
    assert_eq!(b.dst_access, vk::AccessFlags2::SHADER_SAMPLED_READ);
    assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(b.aspect, vk::ImageAspectFlags::COLOR);
}

#[test]
fn second_sampled_read_in_the_same_layout_gets_no_barrier() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut img = g.create_image("lit", hdr(64, 64));
    let mut blur = g.create_image("blur", hdr(64, 64));
    g.add_pass("draw", PassKind::Raster).color_attachment(&mut img, LoadOp::Clear([0.0; 4]));
    {
        let mut p = g.add_pass("blur", PassKind::Raster);
        p.read_image(&img, Access::SampledRead(Stage::Fragment));
        p.color_attachment(&mut blur, LoadOp::DontCare);
    }
    present(&mut g, &mut out, &[&img, &blur]);
    let plan = compile(&g).unwrap();
    assert!(pass(&plan, "blur").barriers.image(img.id()).is_some());
    assert!(pass(&plan, "present").barriers.image(img.id()).is_none());
}

#[test]
fn all_barriers_before_a_pass_are_one_batch() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut imgs: Vec<ImageHandle> = (0..3).map(|i| g.create_image(&format!("in{i}"), hdr(64, 64))).collect();
    for (i, img) in imgs.iter_mut().enumerate() {
        g.add_pass(&format!("make{i}"), PassKind::Compute).write_image(img, Access::StorageWrite(Stage::Compute));
    }
    let refs: Vec<&ImageHandle> = imgs.iter().collect();
    present(&mut g, &mut out, &refs);
    let plan = compile(&g).unwrap();
    // Three inputs plus the swapchain's transition, all in the batch before "present".
    assert_eq!(pass(&plan, "present").barriers.images.len(), 4);
    assert_eq!(plan.summary().barriers, plan.passes.len() + 1);
}

#[test]
fn aliased_image_first_use_starts_undefined_and_waits_on_the_previous_occupant() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut a = g.create_image("a", hdr(64, 64));
    let mut b = g.create_image("b", hdr(64, 64));
    let mut c = g.create_image("c", hdr(64, 64));
    g.add_pass("make_a", PassKind::Compute).write_image(&mut a, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("a_to_b", PassKind::Compute);
        p.read_image(&a, Access::SampledRead(Stage::Compute));
        p.write_image(&mut b, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("b_to_c", PassKind::Raster);
        p.read_image(&b, Access::SampledRead(Stage::Fragment));
        p.color_attachment(&mut c, LoadOp::Clear([0.0; 4]));
    }
    present(&mut g, &mut out, &[&c]);
    let plan = compile(&g).unwrap();
    let pa = plan.memory.placements[a.id().0 as usize].unwrap();
    let pc = plan.memory.placements[c.id().0 as usize].unwrap();
    assert_eq!((pa.heap, pa.offset), (pc.heap, pc.offset), "c must alias a");
    let first_a = *pass(&plan, "make_a").barriers.image(a.id()).unwrap();
    assert_eq!(first_a.old_layout, vk::ImageLayout::UNDEFINED);
    assert_eq!(first_a.src_stage, vk::PipelineStageFlags2::NONE, "nothing used a's memory before");
    let first_c = *pass(&plan, "b_to_c").barriers.image(c.id()).unwrap();
    assert_eq!(first_c.old_layout, vk::ImageLayout::UNDEFINED);
    assert_eq!(first_c.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    // a was last sampled by compute: c's transition must wait for that.
    assert!(first_c.src_stage.contains(vk::PipelineStageFlags2::COMPUTE_SHADER), "{first_c:?}");
}

#[test]
fn msaa_resolve_stores_dont_care_and_resolves_in_color_attachment_output() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut msaa = g.create_image("msaa", hdr(64, 64).samples(vk::SampleCountFlags::TYPE_4));
    let mut resolved = g.create_image("resolved", hdr(64, 64));
    {
        let mut p = g.add_pass("draw", PassKind::Raster);
        p.color_attachment(&mut msaa, LoadOp::Clear([0.0; 4]));
        p.resolve_into(&msaa, &mut resolved);
    }
    present(&mut g, &mut out, &[&resolved]);
    let plan = compile(&g).unwrap();
    let draw = pass(&plan, "draw");
    let info = draw.rendering.as_ref().unwrap();
    assert_eq!(info.extent, vk::Extent2D { width: 64, height: 64 });
    assert_eq!(info.color.len(), 1);
    assert_eq!(info.color[0].store, vk::AttachmentStoreOp::DONT_CARE);
    assert_eq!(info.color[0].resolve, Some(resolved.id()));
    let rb = draw.barriers.image(resolved.id()).unwrap();
    assert_eq!(rb.dst_stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    assert!(!rb.dst_stage.contains(vk::PipelineStageFlags2::RESOLVE));
    assert_eq!(rb.dst_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert_eq!(rb.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    // No TRANSIENT_ATTACHMENT: the heaps are not lazily allocated, so it would buy nothing,
    // and capture tools (GFXReconstruct) add TRANSFER_SRC to every image, which the spec
    // forbids together with TRANSIENT_ATTACHMENT.
    let usage = plan.resources[msaa.id().0 as usize].image_usage;
    assert_eq!(usage, vk::ImageUsageFlags::COLOR_ATTACHMENT, "{usage:?}");
}

#[test]
fn depth_read_only_attachment_loads_and_stores_none() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut depth = g.create_image("depth", ImageDesc::new_2d(vk::Format::D32_SFLOAT, 64, 64));
    let mut color = g.create_image("color", hdr(64, 64));
    g.add_pass("prepass", PassKind::Raster).depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
    {
        let mut p = g.add_pass("shade", PassKind::Raster);
        p.color_attachment(&mut color, LoadOp::Clear([0.0; 4]));
        p.depth_read_only(&depth);
    }
    present(&mut g, &mut out, &[&color]);
    let plan = compile(&g).unwrap();
    let pre = pass(&plan, "prepass").rendering.as_ref().unwrap().depth.clone().unwrap();
    assert_eq!(pre.store, vk::AttachmentStoreOp::STORE, "read by a later pass");
    let shade = pass(&plan, "shade");
    let d = shade.rendering.as_ref().unwrap().depth.clone().unwrap();
    assert!(d.read_only);
    assert_eq!((d.load, d.store), (LoadOp::Load, vk::AttachmentStoreOp::NONE));
    let b = shade.barriers.image(depth.id()).unwrap();
    assert_eq!(b.old_layout, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::DEPTH_READ_ONLY_OPTIMAL);
    assert_eq!(b.aspect, vk::ImageAspectFlags::DEPTH);
}

#[test]
fn imported_swapchain_gets_a_final_barrier_to_present_src() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    present(&mut g, &mut out, &[]);
    let plan = compile(&g).unwrap();
    let first = *plan.passes[0].barriers.image(out.id()).unwrap();
    assert_eq!(first.old_layout, vk::ImageLayout::UNDEFINED);
    // Chains with a swapchain-acquire semaphore wait at the same stage.
    assert_eq!(first.src_stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(plan.wait_stage(out.id()), vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    let last = *plan.final_barriers.image(out.id()).unwrap();
    assert_eq!(last.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(last.new_layout, vk::ImageLayout::PRESENT_SRC_KHR);
    assert_eq!(last.src_stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(last.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert_eq!(last.dst_access, vk::AccessFlags2::NONE);
}

#[test]
fn imported_history_image_is_left_in_its_requested_layout() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let mut history = g.import_image(
        "exposure",
        ImageDesc::new_2d(vk::Format::R32_SFLOAT, 1, 1),
        ImageImport {
            initial: Some(Access::SampledRead(Stage::Compute)),
            final_access: Access::SampledRead(Stage::Compute),
            read_only: false,
        },
    );
    g.export_image(&history);
    g.add_pass("adapt", PassKind::Compute).write_image(&mut history, Access::StorageReadWrite(Stage::Compute));
    present(&mut g, &mut out, &[]);
    let plan = compile(&g).unwrap();
    let first = *pass(&plan, "adapt").barriers.image(history.id()).unwrap();
    assert_eq!(first.old_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(first.new_layout, vk::ImageLayout::GENERAL);
    let last = *plan.final_barriers.image(history.id()).unwrap();
    assert_eq!((last.old_layout, last.new_layout), (vk::ImageLayout::GENERAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL));
    assert_eq!(last.src_access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
}

#[test]
fn readback_buffer_gets_a_host_read_final_barrier() {
    let mut g = Graph::new();
    let mut readback = g.import_buffer(
        "readback",
        BufferDesc::new(4096),
        BufferImport { initial: None, final_access: Access::HostRead, read_only: false },
    );
    g.export_buffer(&readback);
    g.add_pass("copy_out", PassKind::Transfer).write_buffer(&mut readback, Access::TransferDst);
    let plan = compile(&g).unwrap();
    let b = *plan.final_barriers.buffer(readback.id()).expect("HOST_READ barrier");
    assert_eq!((b.src_stage, b.src_access), (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE));
    assert_eq!((b.dst_stage, b.dst_access), (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ));
}

// ---------------------------------------------------------------- declaration, cache, summary

#[test]
fn plan_cache_compiles_an_unchanged_graph_once() {
    let build = |w: u32| {
        let mut g = Graph::new();
        let mut out = swapchain(&mut g);
        let mut img = g.create_image("img", hdr(w, w));
        g.add_pass("fill", PassKind::Compute)
            .record(|_| {});
        g.add_pass("draw", PassKind::Raster).color_attachment(&mut img, LoadOp::Clear([0.0; 4]));
        present(&mut g, &mut out, &[&img]);
        g
    };
    let mut cache = PlanCache::new();
    for _ in 0..3 {
        let g = build(64); // rebuilt every frame, as the engine does
        cache.get_or_compile(&g, &NullDevice).unwrap();
    }
    assert_eq!(cache.compiles(), 1);
    cache.get_or_compile(&build(32), &NullDevice).unwrap();
    assert_eq!(cache.compiles(), 2, "a changed desc changes the shape");
}

#[test]
fn shape_hash_ignores_closures_but_not_clear_values() {
    let build = |clear: f32, with_closure: bool| {
        let mut g = Graph::new();
        let mut out = swapchain(&mut g);
        let mut p = g.add_pass("present", PassKind::Raster);
        p.color_attachment(&mut out, LoadOp::Clear([clear, 0.0, 0.0, 1.0]));
        if with_closure {
            p.record(|_| {});
        }
        g
    };
    assert_eq!(build(0.0, false).shape_hash(), build(0.0, true).shape_hash());
    assert_ne!(build(0.0, false).shape_hash(), build(0.5, false).shape_hash());
}

#[test]
fn take_record_returns_the_closure_once_and_a_dropped_builder_still_adds_its_pass() {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g);
    let dropped = g.add_pass("no_closure", PassKind::Compute).id();
    let recorded = {
        let mut p = g.add_pass("present", PassKind::Raster);
        p.color_attachment(&mut out, LoadOp::DontCare);
        p.record(|_| {})
    };
    assert_eq!(g.pass_count(), 2);
    assert_eq!(g.pass_name(dropped), "no_closure");
    assert!(g.take_record(dropped).is_none());
    assert!(g.take_record(recorded).is_some());
    assert!(g.take_record(recorded).is_none());
}

#[test]
fn summary_json_lists_live_and_culled_passes() {
    let plan = synthetic::deferred_frame(640, 360).compile(&NullDevice).unwrap();
    let json = plan.summary().to_json("ice_lake");
    assert!(json.starts_with(r#"{"scene":"ice_lake","passes":["shadow","gbuffer","#), "{json}");
    assert!(json.contains(r#""culled_passes":["debug_view"],"barriers":"#), "{json}");
    assert!(json.ends_with("}}"), "{json}");
}
