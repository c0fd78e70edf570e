//! Pipeline-statistics queries, one per pass, against counts known from the scene's own
//! definition, under validation: the forward pass assembles exactly the tori's triangles (a
//! torus of r rings and s sides is r·s quads, 2·r·s triangles) and shades each of their
//! vertices at least once and at most once an index; `encode_srgb` runs one invocation per
//! thread of its 8 × 8 groups over the frame; transfers count nothing; `triangles` in the
//! stats is the frame's clipped primitives, the same every frame of a static scene.
mod support;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;

#[test]
fn passes_count_the_primitives_and_invocations_their_scene_defines() {
    let (rings, sides, instances) = (12u64, 7u64, 3u64);
    let mut text = format!(
        "[scene]\nname = \"count\"\n[[mesh]]\nname = \"t\"\ntorus = {{ major = 0.5, minor = 0.2, rings = {rings}, sides = {sides} }}\n\
         [[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 60.0\n"
    );
    // Three tori side by side, all in view.
    for x in [-1.5, 0.0, 1.5] {
        text += &format!("[[instance]]\nmesh = \"t\"\ntranslation = [{x}, 0.0, 0.0]\n");
    }
    let scene = Scene::parse("count.toml", &text, std::path::Path::new(".")).unwrap();
    // Not multiples of 8: the dispatch rounds up to whole groups.
    let (w, h, frames) = (100u32, 60u32, 3u32);
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.has_pipeline_statistics(), "lavapipe counts pipeline statistics");
    let (_, stats) = render_frames(&ctx, &CaptureRequest { frames, ..CaptureRequest::new(scene, w, h) }).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings), (0, 0), "{:#?}", ctx.validation_messages());
    let inv = stats.invocations.as_ref().expect("invocations are counted");
    let tri = stats.triangles.as_ref().expect("triangles are counted");
    eprintln!("{:#?}\n{:#?}", tri, inv);
    let triangles = 2 * rings * sides * instances;
    let forward = inv["forward"];
    assert_eq!(forward.input_primitives, triangles as f64, "forward's assembled triangles");
    // Each index the draws reference is a distinct vertex of its instance ((r+1)(s+1) of them:
    // the seams repeat a row and a column); a vertex cache may shade it once, none may shade it
    // more than once an index (6 indices a quad).
    let (distinct, indices) = ((rings + 1) * (sides + 1) * instances, 6 * rings * sides * instances);
    assert!(forward.vertex >= distinct as f64 && forward.vertex <= indices as f64, "forward's vertex invocations {} not in [{distinct}, {indices}]", forward.vertex);
    assert_eq!(forward.compute, 0.0);
    let groups = u64::from(w.div_ceil(8) * h.div_ceil(8));
    assert_eq!(inv["encode_srgb"].compute, (64 * groups) as f64, "encode_srgb's invocations");
    assert_eq!(inv["encode_srgb"].fragment + inv["encode_srgb"].input_primitives, 0.0);
    for pass in ["readback_ldr", "readback_hdr"] {
        let r = inv[pass];
        assert_eq!([r.input_primitives, r.vertex, r.fragment, r.compute], [0.0; 4], "{pass} is a transfer");
    }
    // The frame's triangles are the primitives that reached the clipper in passes that draw
    // triangles: forward's alone. The histogram scatters one point a pixel: points, not
    // triangles.
    assert_eq!(tri.per_pass["forward"].peak, triangles, "forward's clipped primitives");
    assert_eq!((tri.average, tri.peak), (triangles as f64, triangles), "a static scene's triangles a frame");
    assert!(!tri.per_pass.contains_key("histogram_scatter"));
    assert_eq!(inv["histogram_scatter"].input_primitives, f64::from(w * h), "one point a pixel");
    assert_eq!(tri.points_and_lines.peak, u64::from(w * h), "the histogram's points");
    support::finish_clean(ctx);
}
