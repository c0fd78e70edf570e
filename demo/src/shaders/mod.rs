//! `whiteout shaders`: every pipeline the chosen scenes' frames create, compiled by ACO on
//! RADV's compile-only device for AMD families with no GPU present (`docs/radeon.md`).
//!
//! The pipelines come from the engine's own set-up (`SceneObjects::new` on a compile-only
//! context), not from a list of shaders: what a capture creates is what is compiled.
mod isa;
mod report;

use anyhow::{Context as _, Result};
use std::path::PathBuf;
use whiteout_engine::context::{Context, PipelineReport};
use whiteout_engine::renderer::SceneObjects;

pub use isa::IsaCounts;

#[derive(clap::Args, Debug)]
pub struct ShadersArgs {
    /// AMD GPU families, comma-separated: navi21 (RX 6800/6900, RDNA2), gfx1100 (RX 7900,
    /// RDNA3), polaris10 (RX 480/580, GCN4) … (an unknown one lists them all).
    #[arg(long, value_delimiter = ',', required = true)]
    pub family: Vec<String>,
    /// Scenes whose pipelines to compile: built-in names or paths to .toml files.
    #[arg(long, num_args = 1.., required_unless_present = "all", conflicts_with = "all")]
    pub scene: Vec<String>,
    /// Every built-in scene.
    #[arg(long)]
    pub all: bool,
    /// Print the JSON report on stdout instead of the Markdown one.
    #[arg(long)]
    pub json: bool,
    /// Also write DIR/shaders.md, DIR/shaders.json and DIR/isa/<family>/<pipeline>-<stage>.s.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Fragment and compute shaders should keep at least this many waves on a SIMD (RDNA2 and
/// RDNA3 hold 16): half the slots, enough to hide a texture fetch's latency behind other waves'
/// ALU work at this project's ALU:Tex ratios (`docs/radeon.md`, "Occupancy floor").
pub const OCCUPANCY_FLOOR: f64 = 8.0;

/// One executable (a stage, or merged stages) of a compiled pipeline, with what the ISA holds.
#[derive(Clone, Debug)]
pub struct StageFigures {
    /// `vert`, `frag`, `comp`, or merged stages joined by `+` (`vert+geom`).
    pub stage: String,
    pub counts: IsaCounts,
    /// Waves of this executable's own size that fit on one SIMD (see [`waves_per_simd`]).
    pub waves: f64,
}

/// One distinct pipeline of one family: its report, the scenes that create it, and a name
/// unique in the family (`id`: the debug name, with the permutation's defines where the
/// same name is compiled more than one way).
#[derive(Clone, Debug)]
pub struct Compiled {
    pub id: String,
    pub report: PipelineReport,
    pub scenes: Vec<String>,
    pub stages: Vec<StageFigures>,
}

/// Everything compiled for one family.
#[derive(Clone, Debug)]
pub struct FamilyRun {
    pub family: String,
    pub device: String,
    /// Per scene, in the order asked: the pipelines its set-up created, in order.
    pub scenes: Vec<SceneRun>,
    pub pipelines: Vec<Compiled>,
    /// ALU:Tex of the fragment stages weighted by each pass's fragment invocations, over the
    /// scenes' passes together (`gpu_model::weighted_alu_tex`, one frame each at
    /// [`WEIGHTING_SIZE`]).
    pub weighted_alu_tex: Option<f64>,
}

/// What one scene's set-up created: pipeline ids (unique in the family) and debug names,
/// both in creation order.
#[derive(Clone, Debug)]
pub struct SceneRun {
    pub scene: String,
    pub ids: Vec<String>,
    pub names: Vec<String>,
}

/// Whether a family is RDNA (GFX10 and later), where RADV counts occupancy in wave32 slots.
fn rdna(family: &str) -> bool {
    family.starts_with("navi") || family.starts_with("gfx1") || matches!(family, "vangogh" | "rembrandt")
}

/// Waves per SIMD from RADV's "Subgroups per SIMD": on GFX10+ RADV reports it in wave32
/// units (`radv_get_max_waves` multiplies by wave_size / 32), so a wave64 shader's figure is
/// halved back into waves of its own size; GCN reports waves directly.
pub fn waves_per_simd(family: &str, subgroups: f64, subgroup_size: u32) -> f64 {
    if rdna(family) && subgroup_size == 64 {
        subgroups / 2.0
    } else {
        subgroups
    }
}

pub fn shaders_cmd(a: ShadersArgs) -> Result<()> {
    for f in &a.family {
        whiteout_engine::context::compile_only::check_family(f)?;
    }
    let names = if a.all { crate::commands::built_in() } else { a.scene.clone() };
    let scenes = names.iter().map(|n| crate::commands::scene_by_name(n)).collect::<Result<Vec<_>>>()?;
    if let Some(out) = &a.out {
        crate::commands::out_dir_flag(out, "--out")?;
    }
    let validation = std::env::var("WHITEOUT_VALIDATION").is_ok_and(|v| v == "1");
    let mut runs = Vec::new();
    for family in &a.family {
        runs.push(compile_family(family, &scenes, validation)?);
    }
    weigh(&mut runs, &scenes)?;
    let json = report::json(&runs);
    let markdown = report::markdown(&runs);
    if let Some(out) = &a.out {
        report::write_dir(out, &runs, &markdown, &json)?;
        eprintln!("wrote {}/shaders.md, shaders.json and isa/", out.display());
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else if a.out.is_none() {
        print!("{markdown}");
    }
    Ok(())
}

/// The frame size whose fragment invocations weight the ALU:Tex ratio (the capture default).
pub const WEIGHTING_SIZE: (u32, u32) = (640, 360);

/// Counts every scene's passes' work once on the default device and weights each family's
/// fragment ALU:Tex by it.
fn weigh(runs: &mut [FamilyRun], scenes: &[(String, whiteout_engine::scene::Scene)]) -> Result<()> {
    let mut passes = Vec::new();
    for (name, scene) in scenes {
        let stats = crate::gpu_model::measure(scene, WEIGHTING_SIZE.0, WEIGHTING_SIZE.1, None).with_context(|| format!("{name}: counting fragment invocations to weight ALU:Tex"))?;
        passes.extend(crate::gpu_model::inputs(&stats)?);
    }
    for run in runs.iter_mut() {
        run.weighted_alu_tex = crate::gpu_model::weighted_alu_tex(run, &passes);
    }
    Ok(())
}

/// Compiles every scene's pipelines for `family` on one compile-only context.
pub(crate) fn compile_family(family: &str, scenes: &[(String, whiteout_engine::scene::Scene)], validation: bool) -> Result<FamilyRun> {
    let ctx = Context::compile_only(family, validation)?;
    let family = ctx.compile_family().unwrap_or(family).to_string();
    let mut run = FamilyRun { family: family.clone(), device: ctx.device_name.clone(), scenes: Vec::new(), pipelines: Vec::new(), weighted_alu_tex: None };
    let mut raw: Vec<(String, PipelineReport)> = Vec::new();
    for (name, scene) in scenes {
        let made = SceneObjects::new(&ctx, scene).with_context(|| format!("{family}: scene {name}"));
        let reports = ctx.take_pipeline_reports();
        made?.destroy(&ctx);
        eprintln!("{family}: {name}: {} pipelines", reports.len());
        raw.extend(reports.into_iter().map(|r| (name.clone(), r)));
    }
    let per_scene = dedupe(&family, raw, &mut run.pipelines);
    for (n, _) in scenes {
        let made: Vec<&(String, String, String)> = per_scene.iter().filter(|(s, _, _)| s == n).collect();
        let (ids, names) = (made.iter().map(|m| m.1.clone()).collect(), made.iter().map(|m| m.2.clone()).collect());
        run.scenes.push(SceneRun { scene: n.clone(), ids, names });
    }
    crate::commands::finish_validated(ctx).with_context(|| format!("{family}: the compile-only device"))?;
    Ok(run)
}

/// The identity of a compiled pipeline: its name, its stages' files and defines, and the ISA.
fn same(a: &PipelineReport, b: &PipelineReport) -> bool {
    let shaders = |r: &PipelineReport| r.shaders.iter().map(|s| (s.stage, s.file.clone(), s.defines.clone())).collect::<Vec<_>>();
    let isa = |r: &PipelineReport| r.executables.iter().map(|e| e.isa.clone()).collect::<Vec<_>>();
    a.name == b.name && shaders(a) == shaders(b) && isa(a) == isa(b)
}

/// Folds the scenes' reports into distinct pipelines; returns (scene, id, name) in creation
/// order.
fn dedupe(family: &str, raw: Vec<(String, PipelineReport)>, out: &mut Vec<Compiled>) -> Vec<(String, String, String)> {
    let mut order = Vec::new();
    for (scene, r) in raw {
        let k = match out.iter().position(|c| same(&c.report, &r)) {
            Some(k) => k,
            None => {
                out.push(Compiled { id: String::new(), stages: figures(family, &r), report: r, scenes: Vec::new() });
                out.len() - 1
            }
        };
        if !out[k].scenes.contains(&scene) {
            out[k].scenes.push(scene.clone());
        }
        order.push((scene, k));
    }
    assign_ids(out);
    order.into_iter().map(|(s, k)| (s, out[k].id.clone(), out[k].report.name.clone())).collect()
}

/// The debug name when it is compiled one way; with the defines (`forward.lit+SHADOW=1`), and
/// then a counter, where one name has several permutations.
fn assign_ids(out: &mut [Compiled]) {
    let defines = |c: &Compiled| {
        let mut d: Vec<String> = c.report.shaders.iter().flat_map(|s| s.defines.iter().cloned()).collect();
        d.dedup();
        d
    };
    let ids: Vec<String> = (0..out.len())
        .map(|i| {
            let name = &out[i].report.name;
            let twins: Vec<usize> = (0..out.len()).filter(|&j| out[j].report.name == *name).collect();
            if twins.len() == 1 {
                return name.clone();
            }
            let mine = defines(&out[i]);
            let mut id = std::iter::once(name.clone()).chain(mine.iter().cloned()).collect::<Vec<_>>().join("+");
            let same_defines: Vec<usize> = twins.iter().copied().filter(|&j| defines(&out[j]) == mine).collect();
            if same_defines.len() > 1 {
                id.push_str(&format!("~{}", same_defines.iter().position(|&j| j == i).unwrap_or(0) + 1));
            }
            id
        })
        .collect();
    for (c, id) in out.iter_mut().zip(ids) {
        c.id = id.chars().map(|ch| if ch.is_ascii_alphanumeric() || "._+=~-".contains(ch) { ch } else { '_' }).collect();
    }
}

fn figures(family: &str, r: &PipelineReport) -> Vec<StageFigures> {
    r.executables
        .iter()
        .map(|e| StageFigures {
            stage: e.stages.join("+"),
            counts: isa::count(&e.isa),
            waves: waves_per_simd(family, e.stat("Subgroups per SIMD"), e.subgroup_size),
        })
        .collect()
}
