//! Where R32_SFLOAT cannot blend, the scatter histogram falls back to the compute path. This
//! test pretends so with WHITEOUT_NO_FLOAT32_BLEND=1; it is a binary of its own because the
//! variable is process-wide.
mod support;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::rendergraph;
use whiteout_engine::techniques::tonemap::histogram::{BinLayout, Histogram, HistogramPath};

#[test]
fn without_float32_blending_the_histogram_uses_atomics() {
    std::env::set_var("WHITEOUT_NO_FLOAT32_BLEND", "1");
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(!ctx.can_blend(ash::vk::Format::R32_SFLOAT));
    let h = Histogram::new(&ctx, BinLayout::default(), HistogramPath::Scatter).unwrap();
    assert_eq!(h.path, HistogramPath::Compute);
    let mut g = whiteout_engine::frame_state::FrameGraph::typed();
    let hdr = g.create_image("hdr", rendergraph::ImageDesc::new_2d(ash::vk::Format::R16G16B16A16_SFLOAT, 8, 8));
    let counts = h.add_passes(&mut g, &hdr, 8, 8);
    let names: Vec<_> = (0..g.pass_count()).map(|p| g.pass_name(rendergraph::PassId(p as u32)).to_string()).collect();
    assert_eq!(names, ["histogram_clear", "histogram_compute"]);
    assert!(h.add_scatter_rows(&mut g, &hdr, 8, 8, 1).is_none(), "no scatter pipeline was made");
    let _ = counts;
    h.destroy(&ctx);
    support::finish_clean(ctx);
}
