//! What the driver says about a pipeline it compiled (`VK_KHR_pipeline_executable_properties`):
//! per executable (one per stage, or merged stages), its statistics and its ISA. Only RADV's
//! compile-only context asks (`compile_only`); every other context creates pipelines without
//! the capture flags.
use super::device::Context;
use crate::error::{vk_err, Result};
use ash::vk;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// One pipeline as the compiler built it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PipelineReport {
    /// The engine's debug name of the pipeline (`technique.pass`, as RenderDoc shows it).
    pub name: String,
    pub bind_point: &'static str,
    /// The SPIR-V stages it was made from.
    pub shaders: Vec<ShaderSource>,
    /// The driver's executables, in its order.
    pub executables: Vec<Executable>,
}

/// A stage's shader: the file under `glsl/` and the `#define`s of its permutation.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ShaderSource {
    /// `vert`, `frag`, `comp`, `geom`.
    pub stage: &'static str,
    /// The file the SPIR-V names in `OpSource` (debug info), `glsl/` stripped.
    pub file: String,
    /// `NAME=VALUE`, as given to `Context::compile_shader`; empty for the build-time words.
    pub defines: Vec<String>,
}

/// One executable: its stages, the driver's statistics by name, and its ISA.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Executable {
    /// The driver's name ("Fragment Shader", "Vertex + Geometry Shader" …).
    pub name: String,
    /// The stages it runs (`vert`, `geom`, `frag`, `comp`).
    pub stages: Vec<&'static str>,
    pub subgroup_size: u32,
    /// Every statistic the driver returned ("VGPRs", "Subgroups per SIMD", "Latency" …).
    pub statistics: BTreeMap<String, f64>,
    /// The "Assembly" internal representation (empty when the driver gives none).
    pub isa: String,
}

impl Executable {
    /// A statistic by the driver's name, 0 when it did not report it.
    pub fn stat(&self, name: &str) -> f64 {
        self.statistics.get(name).copied().unwrap_or(0.0)
    }
}

/// The short names of a stage mask, in pipeline order.
pub fn stage_names(stages: vk::ShaderStageFlags) -> Vec<&'static str> {
    let table = [
        (vk::ShaderStageFlags::VERTEX, "vert"),
        (vk::ShaderStageFlags::GEOMETRY, "geom"),
        (vk::ShaderStageFlags::FRAGMENT, "frag"),
        (vk::ShaderStageFlags::COMPUTE, "comp"),
    ];
    table.iter().filter(|(f, _)| stages.contains(*f)).map(|(_, n)| *n).collect()
}

/// The main source file a SPIR-V module names (`OpSource … %file` and that `OpString`), from the
/// debug info glslang emits (`spirv` sets it), without the `glsl/` prefix.
pub fn spirv_source_file(words: &[u32]) -> Option<String> {
    const OP_STRING: u32 = 7;
    const OP_SOURCE: u32 = 3;
    let mut strings = BTreeMap::new();
    let mut file = None;
    let mut at = 5;
    while at < words.len() {
        let (count, op) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        if count == 0 || at + count > words.len() {
            break;
        }
        let operands = &words[at + 1..at + count];
        match op {
            OP_STRING if !operands.is_empty() => {
                let bytes: Vec<u8> = operands[1..].iter().flat_map(|w| w.to_le_bytes()).take_while(|b| *b != 0).collect();
                strings.insert(operands[0], String::from_utf8_lossy(&bytes).into_owned());
            }
            OP_SOURCE if operands.len() >= 3 && file.is_none() => file = Some(operands[2]),
            _ => {}
        }
        at += count;
    }
    let name = strings.get(&file?)?.clone();
    Some(name.strip_prefix("glsl/").map(str::to_string).unwrap_or(name))
}

/// A cheap fingerprint of SPIR-V words (FNV-1a), to find a run-time permutation's defines.
pub(crate) fn words_key(words: &[u32]) -> u64 {
    words.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, w| (h ^ u64::from(*w)).wrapping_mul(0x0100_0000_01b3))
}

/// What a compile-only context collects: one report per pipeline it created.
#[derive(Default)]
pub(crate) struct Compiler {
    pub family: String,
    pub executables: Option<ash::khr::pipeline_executable_properties::Device>,
    pub reports: Mutex<Vec<PipelineReport>>,
    /// The defines of each run-time compile, by its words (`executables::words_key`).
    pub permutations: Mutex<std::collections::HashMap<u64, Vec<String>>>,
}

impl Compiler {
    /// Remembers the defines a run-time compile was given, by its words.
    pub(crate) fn note_permutation(&self, words: &[u32], defines: &[(&str, &str)]) {
        let list = defines.iter().map(|(k, v)| format!("{k}={v}")).collect();
        self.permutations.lock().unwrap_or_else(|p| p.into_inner()).insert(words_key(words), list);
    }

    fn source(&self, stage: vk::ShaderStageFlags, words: &[u32]) -> ShaderSource {
        let defines = self.permutations.lock().unwrap_or_else(|p| p.into_inner()).get(&words_key(words)).cloned().unwrap_or_default();
        let stage = stage_names(stage).first().copied().unwrap_or("?");
        ShaderSource { stage, file: spirv_source_file(words).unwrap_or_else(|| "(no debug info)".into()), defines }
    }
}

/// The flags that ask the driver to keep statistics and ISA (compile-only contexts only).
pub(super) fn capture_flags(ctx: &Context) -> vk::PipelineCreateFlags {
    match ctx.compiler {
        Some(_) => vk::PipelineCreateFlags::CAPTURE_STATISTICS_KHR | vk::PipelineCreateFlags::CAPTURE_INTERNAL_REPRESENTATIONS_KHR,
        None => vk::PipelineCreateFlags::empty(),
    }
}

/// Reads a just-created pipeline's executables into the compile-only context's reports.
pub(super) fn record(ctx: &Context, name: &str, pipeline: vk::Pipeline, bind_point: vk::PipelineBindPoint, stages: &[(vk::ShaderStageFlags, &[u32])]) -> Result<()> {
    let Some(compiler) = &ctx.compiler else { return Ok(()) };
    let Some(ext) = &compiler.executables else { return Ok(()) };
    let info = vk::PipelineInfoKHR::default().pipeline(pipeline);
    // SAFETY: `pipeline` was created on this device with the capture flags just now.
    let props = unsafe { ext.get_pipeline_executable_properties(&info) }.map_err(vk_err("vkGetPipelineExecutablePropertiesKHR"))?;
    let mut executables = Vec::with_capacity(props.len());
    for (index, p) in props.iter().enumerate() {
        let info = vk::PipelineExecutableInfoKHR::default().pipeline(pipeline).executable_index(index as u32);
        // SAFETY: as above; `index` is below the count the driver returned.
        let stats = unsafe { ext.get_pipeline_executable_statistics(&info) }.map_err(vk_err("vkGetPipelineExecutableStatisticsKHR"))?;
        let statistics = stats.iter().filter_map(|s| Some((s.name_as_c_str().ok()?.to_string_lossy().into_owned(), value(s)))).collect();
        executables.push(Executable {
            name: p.name_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default(),
            stages: stage_names(p.stages),
            subgroup_size: p.subgroup_size,
            statistics,
            isa: assembly(ext, &info)?,
        });
    }
    let shaders = stages.iter().map(|(s, w)| compiler.source(*s, w)).collect();
    let bind_point = if bind_point == vk::PipelineBindPoint::COMPUTE { "compute" } else { "graphics" };
    let report = PipelineReport { name: name.to_string(), bind_point, shaders, executables };
    compiler.reports.lock().unwrap_or_else(|p| p.into_inner()).push(report);
    Ok(())
}

fn value(s: &vk::PipelineExecutableStatisticKHR) -> f64 {
    // SAFETY: the union member read is the one `format` names.
    unsafe {
        match s.format {
            vk::PipelineExecutableStatisticFormatKHR::BOOL32 => f64::from(s.value.b32),
            vk::PipelineExecutableStatisticFormatKHR::INT64 => s.value.i64 as f64,
            vk::PipelineExecutableStatisticFormatKHR::UINT64 => s.value.u64 as f64,
            _ => s.value.f64,
        }
    }
}

/// The executable's "Assembly" representation. ash's wrapper returns the descriptions only,
/// so the data is fetched with the two-call idiom by hand: count, sizes, then the bytes.
fn assembly(ext: &ash::khr::pipeline_executable_properties::Device, info: &vk::PipelineExecutableInfoKHR) -> Result<String> {
    let get = ext.fp().get_pipeline_executable_internal_representations_khr;
    let device = ext.device();
    let mut count = 0u32;
    // SAFETY: the standard two-call idiom; every buffer handed to the driver is `data_size`
    // bytes long and outlives the call.
    unsafe {
        get(device, info, &mut count, std::ptr::null_mut()).result().map_err(vk_err("vkGetPipelineExecutableInternalRepresentationsKHR"))?;
        let mut reps = vec![vk::PipelineExecutableInternalRepresentationKHR::default(); count as usize];
        get(device, info, &mut count, reps.as_mut_ptr()).result().map_err(vk_err("vkGetPipelineExecutableInternalRepresentationsKHR"))?;
        let mut buffers: Vec<Vec<u8>> = reps.iter().map(|r| vec![0u8; r.data_size]).collect();
        for (r, b) in reps.iter_mut().zip(buffers.iter_mut()) {
            r.p_data = b.as_mut_ptr().cast();
        }
        let r = get(device, info, &mut count, reps.as_mut_ptr());
        if r != vk::Result::SUCCESS && r != vk::Result::INCOMPLETE {
            return Err(vk_err("vkGetPipelineExecutableInternalRepresentationsKHR")(r));
        }
        for (r, b) in reps.iter().zip(buffers) {
            if r.name_as_c_str().is_ok_and(|n| n.to_bytes() == b"Assembly") {
                let text: Vec<u8> = b.into_iter().take_while(|c| *c != 0).collect();
                return Ok(String::from_utf8_lossy(&text).into_owned());
            }
        }
    }
    Ok(String::new())
}
