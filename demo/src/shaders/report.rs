//! `whiteout shaders`' outputs: the Markdown report, the JSON, and the ISA files.
use super::{Compiled, FamilyRun, IsaCounts, StageFigures, OCCUPANCY_FLOOR};
use anyhow::{Context as _, Result};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;

/// The seed's figures (the 2007 demo on a Radeon HD 2900, from the talk; `shared/notes/radeon.md`).
const SEED_PIXEL_SHADERS: u32 = 210;
const SEED_MEAN_INSTRUCTIONS: u32 = 142;
const SEED_ALU_TEX: f64 = 13.0;

/// How the ALU:Tex ratio is weighted, said wherever it is shown.
const WEIGHTING: &str = "given two ways: unweighted (every fragment permutation counts once), and weighted by each pass's fragment invocations in one 640×360 frame of each scene on the counting device (lavapipe in CI), a pass's fragment pipelines sharing its invocations equally and every permutation of a name averaged; both count static instructions (a loop once)";

/// One family's headline figures.
pub struct Summary {
    pub pipelines: usize,
    pub fragment_permutations: usize,
    pub mean_fragment_instructions: f64,
    pub max_fragment_instructions: Option<(f64, String)>,
    pub alu_tex: Option<f64>,
    pub weighted_alu_tex: Option<f64>,
    pub spilled_registers: f64,
    pub spilling: Vec<String>,
    pub scratch: Vec<String>,
    /// The fragment or compute executable with the fewest waves per SIMD.
    pub lowest_occupancy: Option<(f64, String)>,
    pub below_floor: Vec<(String, f64)>,
}

fn label(c: &Compiled, s: &StageFigures) -> String {
    format!("{} ({})", c.id, s.stage)
}

fn executables(run: &FamilyRun) -> impl Iterator<Item = (&Compiled, &whiteout_engine::context::Executable, &StageFigures)> {
    run.pipelines.iter().flat_map(|c| c.report.executables.iter().zip(&c.stages).map(move |(e, s)| (c, e, s)))
}

pub fn summary(run: &FamilyRun) -> Summary {
    let frag: Vec<_> = executables(run).filter(|(_, _, s)| s.stage == "frag").collect();
    let instructions: Vec<f64> = frag.iter().map(|(_, e, _)| e.stat("Instructions")).collect();
    let mean = if frag.is_empty() { 0.0 } else { instructions.iter().sum::<f64>() / frag.len() as f64 };
    let max = frag.iter().map(|(c, e, s)| (e.stat("Instructions"), label(c, s))).max_by(|a, b| a.0.total_cmp(&b.0));
    let mut counts = IsaCounts::default();
    frag.iter().for_each(|(_, _, s)| counts.add(&s.counts));
    let spilled = |e: &whiteout_engine::context::Executable| e.stat("Spilled VGPRs") + e.stat("Spilled SGPRs");
    let shaded: Vec<_> = executables(run).filter(|(_, _, s)| s.stage == "frag" || s.stage == "comp").collect();
    Summary {
        pipelines: run.pipelines.len(),
        fragment_permutations: frag.len(),
        mean_fragment_instructions: mean,
        max_fragment_instructions: max,
        alu_tex: counts.alu_tex(),
        weighted_alu_tex: run.weighted_alu_tex,
        spilled_registers: executables(run).map(|(_, e, _)| spilled(e)).sum(),
        spilling: executables(run).filter(|(_, e, _)| spilled(e) > 0.0).map(|(c, _, s)| label(c, s)).collect(),
        scratch: executables(run).filter(|(_, e, _)| e.stat("Scratch size") > 0.0).map(|(c, _, s)| label(c, s)).collect(),
        lowest_occupancy: shaded.iter().map(|(c, _, s)| (s.waves, label(c, s))).min_by(|a, b| a.0.total_cmp(&b.0)),
        below_floor: shaded.iter().filter(|(_, _, s)| s.waves < OCCUPANCY_FLOOR).map(|(c, _, s)| (label(c, s), s.waves)).collect(),
    }
}

fn ratio(r: Option<f64>) -> String {
    r.map_or("–".into(), |r| format!("{r:.1}:1"))
}

fn or_none(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

/// The summary table: the seed's column, then one per family.
fn summary_table(runs: &[FamilyRun], md: &mut String) {
    let sums: Vec<Summary> = runs.iter().map(summary).collect();
    let _ = writeln!(md, "| | seed (Radeon HD 2900, 2007) |{}", runs.iter().map(|r| format!(" {} |", r.family)).collect::<String>());
    let _ = writeln!(md, "|---|---|{}", "---|".repeat(runs.len()));
    let mut row = |what: &str, seed: &str, f: &dyn Fn(&Summary) -> String| {
        let _ = writeln!(md, "| {what} | {seed} |{}", sums.iter().map(|s| format!(" {} |", f(s))).collect::<String>());
    };
    row("pipelines", "–", &|s| s.pipelines.to_string());
    row("fragment-shader permutations", &format!("{SEED_PIXEL_SHADERS} pixel shaders"), &|s| s.fragment_permutations.to_string());
    row("mean instructions per fragment shader", &SEED_MEAN_INSTRUCTIONS.to_string(), &|s| format!("{:.0}", s.mean_fragment_instructions));
    row("most instructions (fragment)", "–", &|s| s.max_fragment_instructions.as_ref().map_or("–".into(), |(n, w)| format!("{n:.0}: {w}")));
    row("ALU:Tex, fragment (VALU ÷ texture, unweighted)", &ratio(Some(SEED_ALU_TEX)), &|s| ratio(s.alu_tex));
    row("ALU:Tex, fragment, weighted by each pass's fragment invocations", "–", &|s| ratio(s.weighted_alu_tex));
    row("spilled registers", "–", &|s| format!("{:.0} ({})", s.spilled_registers, or_none(&s.spilling)));
    row("scratch memory", "–", &|s| or_none(&s.scratch));
    row("lowest occupancy (fragment, compute)", "–", &|s| s.lowest_occupancy.as_ref().map_or("–".into(), |(w, n)| format!("{w} waves/SIMD: {n}")));
    row(&format!("below {OCCUPANCY_FLOOR} waves/SIMD"), "–", &|s| {
        if s.below_floor.is_empty() {
            "none".into()
        } else {
            s.below_floor.iter().map(|(n, w)| format!("{n} {w}")).collect::<Vec<_>>().join(", ")
        }
    });
}

fn pipeline_rows(run: &FamilyRun, md: &mut String) {
    let _ = writeln!(md, "| pipeline | stage | shader | scenes | VGPRs | SGPRs | spilled V/S | LDS B | scratch B | waves/SIMD | instr. | code B | latency | inv. thr. | VALU | SALU | trans. | tex | mem | exp | ALU:Tex |");
    let _ = writeln!(md, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for c in &run.pipelines {
        for (e, s) in c.report.executables.iter().zip(&c.stages) {
            let files: Vec<String> = c
                .report
                .shaders
                .iter()
                .filter(|sh| s.stage.split('+').any(|st| st == sh.stage))
                .map(|sh| if sh.defines.is_empty() { sh.file.clone() } else { format!("{} [{}]", sh.file, sh.defines.join(" ")) })
                .collect();
            let n = &s.counts;
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                c.id,
                s.stage,
                files.join(", "),
                c.scenes.len(),
                e.stat("VGPRs"),
                e.stat("SGPRs"),
                e.stat("Spilled VGPRs"),
                e.stat("Spilled SGPRs"),
                e.stat("LDS size"),
                e.stat("Scratch size"),
                s.waves,
                e.stat("Instructions"),
                e.stat("Code size"),
                e.stat("Latency"),
                e.stat("Inverse Throughput"),
                n.valu,
                n.salu,
                n.transcendental,
                n.texture,
                n.memory,
                n.exports,
                ratio(n.alu_tex())
            );
        }
    }
}

pub fn markdown(runs: &[FamilyRun]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Shaders as ACO compiles them for Radeon families\n");
    let _ = writeln!(md, "Every pipeline the scenes' set-up creates, compiled on RADV's compile-only device (`whiteout shaders`, docs/radeon.md). Figures are the compiler's static ones, not measurements on hardware.\n");
    let _ = writeln!(md, "## Summary\n");
    summary_table(runs, &mut md);
    let _ = writeln!(md, "\nALU:Tex is {WEIGHTING}. Waves/SIMD are waves of the shader's own size (RDNA: of {} slots per SIMD). The seed's figures are the talk's, for the 2007 demo.\n", 16);
    for run in runs {
        let _ = writeln!(md, "## {} ({})\n", run.family, run.device);
        pipeline_rows(run, &mut md);
        let _ = writeln!(md, "\nPipelines per scene:\n");
        for s in &run.scenes {
            let _ = writeln!(md, "- {} ({}): {}", s.scene, s.ids.len(), s.ids.join(", "));
        }
        let _ = writeln!(md);
    }
    md
}

fn summary_json(s: &Summary) -> Value {
    json!({
        "pipelines": s.pipelines,
        "fragment_permutations": s.fragment_permutations,
        "mean_fragment_instructions": s.mean_fragment_instructions,
        "max_fragment_instructions": s.max_fragment_instructions.as_ref().map(|(n, w)| json!({"instructions": n, "shader": w})),
        "alu_tex": s.alu_tex,
        "alu_tex_weighted": s.weighted_alu_tex,
        "alu_tex_weighting": WEIGHTING,
        "spilled_registers": s.spilled_registers,
        "spilling": s.spilling,
        "scratch": s.scratch,
        "lowest_occupancy": s.lowest_occupancy.as_ref().map(|(w, n)| json!({"waves_per_simd": w, "shader": n})),
        "below_occupancy_floor": s.below_floor.iter().map(|(n, w)| json!({"shader": n, "waves_per_simd": w})).collect::<Vec<_>>(),
    })
}

fn pipeline_json(run: &FamilyRun, c: &Compiled) -> Value {
    let executables: Vec<Value> = c
        .report
        .executables
        .iter()
        .zip(&c.stages)
        .map(|(e, s)| {
            json!({
                "name": e.name,
                "stage": s.stage,
                "subgroup_size": e.subgroup_size,
                "waves_per_simd": s.waves,
                "statistics": e.statistics,
                "isa_counts": s.counts,
                "alu_tex": s.counts.alu_tex(),
                "isa_file": isa_path(&run.family, c, s),
            })
        })
        .collect();
    json!({"id": c.id, "name": c.report.name, "bind_point": c.report.bind_point, "scenes": c.scenes, "shaders": c.report.shaders, "executables": executables})
}

pub fn json(runs: &[FamilyRun]) -> Value {
    let families: Vec<Value> = runs
        .iter()
        .map(|r| {
            json!({
                "family": r.family,
                "device": r.device,
                "summary": summary_json(&summary(r)),
                "scenes": r.scenes.iter().map(|s| json!({"scene": s.scene, "pipelines": s.ids, "pipeline_names": s.names})).collect::<Vec<_>>(),
                "pipelines": r.pipelines.iter().map(|c| pipeline_json(r, c)).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "what": "ACO's static figures for every pipeline the scenes create, on RADV's compile-only device; not measurements",
        "seed": {"pixel_shaders": SEED_PIXEL_SHADERS, "mean_instructions": SEED_MEAN_INSTRUCTIONS, "alu_tex": SEED_ALU_TEX},
        "occupancy_floor_waves_per_simd": OCCUPANCY_FLOOR,
        "families": families,
    })
}

/// `isa/<family>/<pipeline id>-<stage>.s`, relative to the output directory.
fn isa_path(family: &str, c: &Compiled, s: &StageFigures) -> String {
    format!("isa/{family}/{}-{}.s", c.id, s.stage)
}

/// Writes the three outputs; each family's ISA folder is replaced, so that a pipeline that
/// is gone leaves no file behind.
pub fn write_dir(out: &Path, runs: &[FamilyRun], markdown: &str, json: &Value) -> Result<()> {
    let write = |path: &Path, text: &str| std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()));
    for run in runs {
        let dir = out.join("isa").join(&run.family);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).with_context(|| format!("{}: cannot replace", dir.display()))?;
        }
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
        for c in &run.pipelines {
            for (e, s) in c.report.executables.iter().zip(&c.stages) {
                write(&out.join(isa_path(&run.family, c, s)), &e.isa)?;
            }
        }
    }
    write(&out.join("shaders.md"), markdown)?;
    write(&out.join("shaders.json"), &(serde_json::to_string_pretty(json)? + "\n"))
}
