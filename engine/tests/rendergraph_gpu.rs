//! The render graph's executor on the GPU, under validation with synchronization validation:
//! every test fails on any validation message. The graphs here use test-only shaders from
//! `engine/tests/glsl`, compiled at run time.
mod support;
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::{Binding, Executor};
use rendergraph::{Access, BufferDesc, BufferImport, Graph, ImageDesc, ImageImport, LoadOp, PassKind, ResourceId, Stage};
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc, GraphicsDesc, Pipeline, SlotDesc};
use whiteout_engine::memory::{Buffer, Image};
use whiteout_engine::renderer::compile;
use whiteout_spirv::SourceTree;

const W: u32 = 64;
const H: u32 = 32;
const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

struct Gpu {
    ctx: Context,
    tree: SourceTree,
}

impl Gpu {
    fn new() -> Self {
        let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
        let tree = SourceTree::read_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/glsl"), "engine/tests/glsl").unwrap();
        Gpu { ctx, tree }
    }

    fn spirv(&self, name: &str) -> Vec<u32> {
        self.tree.compile(name, &[]).unwrap()
    }

    fn pattern_pipeline(&self) -> Pipeline {
        let slots = [SlotDesc { binding: 0, ty: vk::DescriptorType::STORAGE_IMAGE, stages: vk::ShaderStageFlags::COMPUTE }];
        self.ctx.compute_pipeline("test.pattern", &self.spirv("pattern.comp"), &slots, 4).unwrap()
    }

    fn fullscreen(&self, frag: &str, slots: &[SlotDesc], push: u32) -> Pipeline {
        let (vert, frag_words) = (self.spirv("fullscreen.vert"), self.spirv(frag));
        let desc = GraphicsDesc { color_formats: &[RGBA32F], slots, push_constant_bytes: push, ..GraphicsDesc::new(&vert, &frag_words) };
        self.ctx.graphics_pipeline(frag, &desc).unwrap()
    }

    fn readback(&self, name: &str) -> Buffer {
        Buffer::new(&self.ctx, name, (W * H * 16) as u64, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap()
    }

    /// Compiles, executes one frame with `bind` binding the imports, and waits.
    fn execute(&self, mut graph: Graph, bind: impl FnOnce(&mut Executor)) -> rendergraph::Plan {
        let plan = compile(&self.ctx, &graph).unwrap();
        let kept = plan.clone();
        let gpu = self.ctx.gpu();
        let mut exec = Executor::new(&gpu, &mut self.ctx.allocator(), &mut graph, plan).unwrap();
        bind(&mut exec);
        let slot = self.ctx.frame_slot("test").unwrap();
        self.ctx.begin_frame(&slot).unwrap();
        exec.record(&gpu, slot.cmd, &()).unwrap();
        self.ctx.submit_frame(&slot, None, None).unwrap();
        self.ctx.wait_frame(&slot).unwrap();
        self.ctx.destroy_frame_slot(slot);
        exec.destroy(&gpu, &mut self.ctx.allocator());
        kept
    }

    /// Tears down and asserts the final validation report (teardown messages included).
    fn finish_clean(self) {
        support::finish_clean(self.ctx);
    }
}

fn floats(b: &Buffer) -> Vec<f32> {
    b.read_bytes().unwrap().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// The f64 twin of `pattern.comp`.
fn pattern_f64(x: u32, y: u32) -> [f64; 4] {
    [x as f64, y as f64, (x * y) as f64 / 64.0, 1.0]
}

fn readback_import() -> BufferImport {
    BufferImport { initial: None, final_access: Access::HostRead, read_only: false }
}

fn add_pattern(g: &mut Graph, p: Pipeline, img: &mut rendergraph::ImageHandle, nan: bool) {
    let id = img.id();
    let mut pass = g.add_pass(if nan { "canary_nan" } else { "pattern" }, PassKind::Compute);
    pass.write_image(img, Access::StorageWrite(Stage::Compute));
    pass.record(move |ctx| {
        ctx.bind_pipeline(&p);
        ctx.push_bindings(&p, &[Binding::StorageImage { binding: 0, image: id }]);
        ctx.push_constants(&p, vk::ShaderStageFlags::COMPUTE, &(nan as u32));
        ctx.dispatch(W.div_ceil(8), H.div_ceil(8), 1);
    });
}

fn add_copy_out(g: &mut Graph, name: &str, img: &rendergraph::ImageHandle) -> ResourceId {
    let mut buf = g.import_buffer(name, BufferDesc { size: (W * H * 16) as u64, usage: vk::BufferUsageFlags::empty() }, readback_import());
    let (i, b) = (img.id(), buf.id());
    let mut pass = g.add_pass(&format!("copy_{name}"), PassKind::Transfer);
    pass.read_image(img, Access::TransferSrc);
    pass.write_buffer(&mut buf, Access::TransferDst);
    pass.record(move |ctx| ctx.copy_image_to_buffer(i, b));
    g.export_buffer(&buf);
    b
}

#[test]
fn compute_then_fragment_sampling_then_transfer_is_hazard_free() {
    let gpu = Gpu::new();
    let (pattern, sampler) = (gpu.pattern_pipeline(), gpu.ctx.sampler(false).unwrap());
    let sample = gpu.fullscreen("sample.frag", &[SlotDesc { binding: 0, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT }], 0);
    let mut g = Graph::new();
    let mut a = g.create_image("pattern_img", ImageDesc::new_2d(RGBA32F, W, H));
    add_pattern(&mut g, pattern, &mut a, false);
    let mut b = g.create_image("doubled", ImageDesc::new_2d(RGBA32F, W, H));
    let a_id = a.id();
    let mut pass = g.add_pass("sample", PassKind::Raster);
    pass.read_image(&a, Access::SampledRead(Stage::Fragment));
    pass.color_attachment(&mut b, LoadOp::Clear([0.0; 4]));
    pass.record(move |ctx| {
        ctx.bind_pipeline(&sample);
        ctx.push_bindings(&sample, &[Binding::Sampled { binding: 0, image: a_id, sampler }]);
        ctx.draw(3, 1);
    });
    let rb_id = add_copy_out(&mut g, "out", &b);
    let rb = gpu.readback("out");
    let plan = gpu.execute(g, |e| e.bind_buffer(rb_id, rb.buffer));
    assert_eq!(plan.passes.len(), 3);
    let got = floats(&rb);
    for y in 0..H {
        for x in 0..W {
            let want = pattern_f64(x, y).map(|v| 2.0 * v);
            let px = &got[((y * W + x) * 4) as usize..][..4];
            // Every value is exactly representable in f32, so the chain must be exact.
            assert_eq!(px.iter().map(|&v| v as f64).collect::<Vec<_>>(), want, "at ({x},{y})");
        }
    }
    rb.destroy(&gpu.ctx);
    gpu.finish_clean();
}

#[test]
fn aliased_image_pair_with_nan_canary_shows_no_nan() {
    let gpu = Gpu::new();
    let pattern = gpu.pattern_pipeline();
    let half = gpu.fullscreen("left_half.frag", &[], 4);
    let mut g = Graph::new();
    // X is filled with NaN and consumed; Y, created later, may alias X's memory. Y's first
    // use clears it (from UNDEFINED), so none of X's NaNs may survive into Y.
    let mut x = g.create_image("canary", ImageDesc::new_2d(RGBA32F, W, H));
    add_pattern(&mut g, pattern, &mut x, true);
    let rb_x_id = add_copy_out(&mut g, "canary_out", &x);
    let mut y = g.create_image("second", ImageDesc::new_2d(RGBA32F, W, H));
    let mut pass = g.add_pass("left_half", PassKind::Raster);
    pass.color_attachment(&mut y, LoadOp::Clear([0.0; 4]));
    pass.record(move |ctx| {
        ctx.bind_pipeline(&half);
        ctx.push_constants(&half, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &(W as f32));
        ctx.draw(3, 1);
    });
    let rb_y_id = add_copy_out(&mut g, "second_out", &y);
    let (rb_x, rb_y) = (gpu.readback("canary_out"), gpu.readback("second_out"));
    let plan = gpu.execute(g, |e| {
        e.bind_buffer(rb_x_id, rb_x.buffer);
        e.bind_buffer(rb_y_id, rb_y.buffer);
    });
    let (px, py) = (plan.memory.placements[x.id().0 as usize].unwrap(), plan.memory.placements[y.id().0 as usize].unwrap());
    assert_eq!(px.heap, py.heap, "the pair must share a heap");
    assert!(px.offset < py.offset + py.size && py.offset < px.offset + px.size, "the pair must overlap in memory: {px:?} {py:?}");
    assert!(floats(&rb_x).iter().all(|v| v.is_nan()), "the canary must really be NaN");
    let second = floats(&rb_y);
    assert!(second.iter().all(|v| v.is_finite()), "NaN leaked through aliased memory");
    for yy in 0..H {
        for xx in 0..W {
            let want = if xx < W / 2 { 0.5 } else { 0.0 };
            assert_eq!(second[((yy * W + xx) * 4) as usize], want, "at ({xx},{yy})");
        }
    }
    rb_x.destroy(&gpu.ctx);
    rb_y.destroy(&gpu.ctx);
    gpu.finish_clean();
}

#[test]
fn imported_image_is_left_in_its_requested_layout() {
    let gpu = Gpu::new();
    let pattern = gpu.pattern_pipeline();
    let desc = ImageDesc::new_2d(RGBA32F, W, H);
    let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
    let history = Image::new(&gpu.ctx, "history", &desc, usage).unwrap();
    // Frame 1 writes the history and must leave it SHADER_READ_ONLY_OPTIMAL.
    let mut g = Graph::new();
    let import = ImageImport { initial: None, final_access: Access::SampledRead(Stage::Fragment), read_only: false };
    let mut h = g.import_image("history", desc.clone(), import);
    add_pattern(&mut g, pattern, &mut h, false);
    g.export_image(&h);
    let plan = gpu.execute(g, |e| e.bind_image(h.id(), history.image, history.view));
    let last = plan.final_barriers.image(h.id()).expect("a final transition");
    assert_eq!(last.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    // Frame 2 declares that layout as its starting state; the validation layer tracks the real
    // layout across submissions and reports any mismatch.
    let mut g = Graph::new();
    let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
    let h2 = g.import_image("history", desc, import);
    let rb_id = add_copy_out(&mut g, "history_out", &h2);
    let rb = gpu.readback("history_out");
    gpu.execute(g, |e| {
        e.bind_image(h2.id(), history.image, history.view);
        e.bind_buffer(rb_id, rb.buffer);
    });
    let got = floats(&rb);
    assert_eq!(got[((3 * W + 5) * 4) as usize..][..4].iter().map(|&v| v as f64).collect::<Vec<_>>(), pattern_f64(5, 3));
    rb.destroy(&gpu.ctx);
    history.destroy(&gpu.ctx);
    gpu.finish_clean();
}

/// Records one frame of `graph` (never submitted) and returns what recording said.
fn record_only(gpu: &Gpu, mut graph: Graph, bind: impl FnOnce(&mut Executor)) -> Result<(), rendergraph::executor::ExecError> {
    let plan = compile(&gpu.ctx, &graph).unwrap();
    let g = gpu.ctx.gpu();
    let mut exec = Executor::new(&g, &mut gpu.ctx.allocator(), &mut graph, plan).unwrap();
    bind(&mut exec);
    let slot = gpu.ctx.frame_slot("test").unwrap();
    gpu.ctx.begin_frame(&slot).unwrap();
    let result = exec.record(&g, slot.cmd, &());
    gpu.ctx.destroy_frame_slot(slot);
    exec.destroy(&g, &mut gpu.ctx.allocator());
    result
}

/// A pattern image and a copy pass built to be wrong: it declares the image with `declared`
/// (or not at all) and copies it out anyway.
fn wrong_copy_graph(gpu: &Gpu, declared: Option<Access>) -> (Graph, ResourceId) {
    let mut g = Graph::new();
    let mut img = g.create_image("pattern_img", ImageDesc::new_2d(RGBA32F, W, H));
    add_pattern(&mut g, gpu.pattern_pipeline(), &mut img, false);
    let mut buf = g.import_buffer("out", BufferDesc { size: (W * H * 16) as u64, usage: vk::BufferUsageFlags::empty() }, readback_import());
    let (i, b) = (img.id(), buf.id());
    let mut pass = g.add_pass("wrong_copy", PassKind::Compute);
    if let Some(a) = declared {
        pass.read_image(&img, a);
    }
    pass.write_buffer(&mut buf, Access::TransferDst);
    pass.record(move |ctx| ctx.copy_image_to_buffer(i, b));
    g.export_buffer(&buf);
    // Keep the pattern pass live when the copy does not declare its image.
    add_copy_out(&mut g, "kept", &img);
    (g, b)
}

/// An import no pass uses still gets its final transition; left unbound, recording fails with
/// `Unbound` instead of a barrier on a null handle.
#[test]
fn an_unused_import_with_a_final_transition_must_be_bound() {
    let gpu = Gpu::new();
    let out = gpu.readback("out");
    let mut g = Graph::new();
    let mut img = g.create_image("pattern_img", ImageDesc::new_2d(RGBA32F, W, H));
    add_pattern(&mut g, gpu.pattern_pipeline(), &mut img, false);
    let out_id = add_copy_out(&mut g, "out", &img);
    let import = ImageImport { initial: None, final_access: Access::SampledRead(Stage::Fragment), read_only: false };
    let unused = g.import_image("unused_import", ImageDesc::new_2d(RGBA32F, W, H), import);
    g.export_image(&unused);
    let err = record_only(&gpu, g, |e| e.bind_buffer(out_id, out.buffer)).expect_err("an unbound import with a final transition must fail the frame");
    assert!(matches!(err, rendergraph::executor::ExecError::Unbound(_)), "{err}");
    out.destroy(&gpu.ctx);
    gpu.finish_clean();
}

#[test]
fn a_binding_that_was_not_declared_fails_the_frame_with_the_pass_and_resource_names() {
    let gpu = Gpu::new();
    let out = gpu.readback("out");
    let kept = gpu.readback("kept");
    let check = |declared: Option<Access>, why: &str| {
        let (g, b) = wrong_copy_graph(&gpu, declared);
        let kept_id = ResourceId(b.0 + 1);
        let err = record_only(&gpu, g, |e| {
            e.bind_buffer(b, out.buffer);
            e.bind_buffer(kept_id, kept.buffer);
        })
        .expect_err("the wrong copy must fail the frame");
        let msg = err.to_string();
        assert!(msg.contains("\"wrong_copy\"") && msg.contains("\"pattern_img\"") && msg.contains("transfer source image") && msg.contains(why), "{msg}");
    };
    check(None, "did not declare it");
    check(Some(Access::StorageRead(Stage::Compute)), "another access");
    // The same pass declared correctly records.
    let (g, b) = wrong_copy_graph(&gpu, Some(Access::TransferSrc));
    record_only(&gpu, g, |e| {
        e.bind_buffer(b, out.buffer);
        e.bind_buffer(ResourceId(b.0 + 1), kept.buffer);
    })
    .expect("a declared copy records");
    out.destroy(&gpu.ctx);
    kept.destroy(&gpu.ctx);
    gpu.finish_clean();
}
