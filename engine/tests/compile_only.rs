//! RADV's compile-only device (`context::compile_only`): pipelines compiled by ACO for AMD
//! families with no GPU present, read back through VK_KHR_pipeline_executable_properties.
//! Under CI=1 a missing RADV driver fails these tests; elsewhere they say so and pass.
use std::path::Path;
use whiteout_engine::context::compile_only::RADV_ICD;
use whiteout_engine::context::{Context, PipelineReport, SlotDesc};

fn radv_present() -> bool {
    whiteout_ci::radv_present(RADV_ICD)
}

fn test_shader(name: &str, defines: &[(&str, &str)]) -> Vec<u32> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/glsl");
    let tree = whiteout_spirv::SourceTree::read_dir(&dir, "engine/tests/glsl").unwrap();
    tree.compile(name, defines).unwrap()
}

fn compile(ctx: &Context, name: &str, words: &[u32]) -> PipelineReport {
    let slot = SlotDesc { binding: 0, ty: ash::vk::DescriptorType::STORAGE_BUFFER, stages: ash::vk::ShaderStageFlags::COMPUTE };
    ctx.compute_pipeline(name, words, &[slot], 4).unwrap();
    let mut reports = ctx.take_pipeline_reports();
    assert_eq!(reports.len(), 1);
    reports.remove(0)
}

/// (scratch bytes, spilled VGPRs + SGPRs, waves per SIMD) of a one-executable compute pipeline.
fn cost(r: &PipelineReport) -> (f64, f64, f64) {
    let e = &r.executables[0];
    (e.stat("Scratch size"), e.stat("Spilled VGPRs") + e.stat("Spilled SGPRs"), e.stat("Subgroups per SIMD"))
}

/// The report can fail: a shader with large dynamically indexed local arrays needs scratch
/// (the 256-float one) and fits fewer waves on a SIMD (the 48 floats kept in registers) than
/// the same loads without them. With FAR=NEAR=4 both assertions fail (seen).
#[test]
fn a_large_dynamically_indexed_local_array_reports_scratch_and_lower_occupancy() {
    if !radv_present() {
        return;
    }
    for family in ["navi21", "gfx1100"] {
        let ctx = Context::compile_only(family, true).unwrap();
        assert!(ctx.is_compile_only() && ctx.is_null(), "{family}: not a compile-only context");
        let array = compile(&ctx, "local_array", &test_shader("compile_only/local_array.comp", &[("FAR", "256"), ("NEAR", "48")]));
        let small = compile(&ctx, "small", &test_shader("compile_only/small.comp", &[]));
        let (scratch, spills, waves) = cost(&array);
        let (small_scratch, small_spills, small_waves) = cost(&small);
        eprintln!("{family}: local_array scratch {scratch} B, spills {spills}, {waves} waves; small {small_scratch} B, {small_spills}, {small_waves} waves");
        assert!(scratch > 0.0 || spills > 0.0, "{family}: a 256-float dynamically indexed array should need scratch or spills ({scratch} B, {spills} spilled)");
        assert!(waves < small_waves, "{family}: the array's occupancy {waves} should be below the small shader's {small_waves}");
        assert_eq!((small_scratch, small_spills), (0.0, 0.0), "{family}: the small shader should need neither scratch nor spills");
        assert_eq!(array.shaders[0].file, "engine/tests/glsl/compile_only/local_array.comp");
        assert!(array.executables[0].isa.contains("s_endpgm"), "{family}: no ISA came back");
        let report = ctx.finish();
        assert!(report.is_clean(), "{family}: {:#?}", report.messages);
    }
}

/// An unknown family is one error that lists the known ones.
#[test]
fn an_unknown_family_lists_the_known_ones() {
    let e = Context::compile_only("navi31", false).err().expect("navi31 is not a family this Mesa knows").to_string();
    assert!(e.contains("unknown AMD GPU family \"navi31\"") && e.contains("navi21") && e.contains("gfx1100"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

