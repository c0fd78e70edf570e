//! Command-line surface (clap). See shared/design.md for the full list of commands.
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "whiteout", version, about = "Whiteout: the techniques of AMD's \"Ruby: Whiteout\" on Vulkan, around an explicit render graph")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open a window and render a scene (Esc or close quits).
    Run(RunArgs),
    /// Render headless and write DIR/<scene>.png, DIR/<scene>.exr and DIR/stats.json.
    Capture(CaptureArgs),
    /// Print the compiled render graph as DOT, or its JSON summary with --json.
    Graph(GraphArgs),
    /// Tone-map an EXR (taken as the resolved HDR image) through the GPU passes into a PNG.
    Tonemap(TonemapArgs),
    /// Accuracy against the f64 twins beside GPU time, per knob: DIR/bench.csv and bench.md.
    Bench(BenchArgs),
    /// Project an equirectangular EXR onto SH through the GPU path (EXR → cube → sh_project).
    Sh(ShArgs),
    /// Bake per-vertex PRT transfer vectors of a glTF file's meshes into a .prt file.
    BakePrt(BakePrtArgs),
    /// Compile every pipeline of the scenes with AMD's compiler (RADV's compile-only device, no
    /// GPU needed): registers, occupancy, spills, instructions and ISA per stage.
    Shaders(crate::shaders::ShadersArgs),
    /// A lower bound on a Radeon's frame time, from a model (not a measurement): per pass,
    /// the invocations a capture counts, ACO's inverse throughput and the declared bytes.
    GpuModel(crate::gpu_model::GpuModelArgs),
}

#[derive(Args, Debug)]
pub struct ShArgs {
    /// The environment: an equirectangular (longitude–latitude) EXR, projected as it is (no
    /// sun extraction).
    #[arg(long)]
    pub env: PathBuf,
    /// SH order (bands): 1 to 4.
    #[arg(long)]
    pub order: usize,
    /// Cube face size in texels.
    #[arg(long, default_value_t = 64)]
    pub face_size: u32,
    /// Project with the f64 CPU twin instead of the GPU.
    #[arg(long)]
    pub cpu: bool,
    /// Print conventions.md's JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub device: Option<String>,
}

#[derive(Args, Debug)]
pub struct BakePrtArgs {
    /// The mesh: a .glb or .gltf. Every triangle of its meshes, in world space; skinned
    /// meshes in their bind pose.
    #[arg(long)]
    pub mesh: PathBuf,
    /// SH order (bands): 2, 3 or 4 (4, 9 or 16 coefficients per vertex).
    #[arg(long)]
    pub order: u32,
    /// Interreflection bounces after the direct (shadowed) pass.
    #[arg(long, default_value_t = 1)]
    pub bounces: u32,
    /// Ray directions per vertex and pass.
    #[arg(long, default_value_t = 256)]
    pub samples: u32,
    /// Seeds every vertex's directions (the same seed gives the same file).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Diffuse albedo of the surfaces light bounces off, 0..=1.
    #[arg(long, default_value_t = 0.8)]
    pub albedo: f32,
    /// The .prt file to write (atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar (it is hidden anyway when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Only knobs whose name contains this (bins, histogram, curve, tone_input, scene_colour,
    /// sh_project, prt, particle, min_max).
    #[arg(long)]
    pub filter: Option<String>,
    #[arg(long)]
    pub out: PathBuf,
    /// The whole whiteout frame instead of the knobs: DIR/frame.json and DIR/frame.md.
    #[arg(long, conflicts_with = "filter")]
    pub frame: bool,
    /// Frames per configuration; the median is reported.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    #[arg(long)]
    pub device: Option<String>,
}

#[derive(Args, Debug)]
pub struct TonemapArgs {
    /// The HDR images (linear, scene-referred EXR): one, or several with --out-dir (one
    /// Vulkan start-up for them all).
    #[arg(long, num_args = 1.., required = true)]
    pub input: Vec<PathBuf>,
    /// The PNG to write (sRGB, same size), for a single input.
    #[arg(long, conflicts_with = "out_dir", required_unless_present = "out_dir")]
    pub output: Option<PathBuf>,
    /// Writes DIR/<input stem>.png for each input.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// ward, curve or ward+curve.
    #[arg(long, default_value = "ward+curve")]
    pub operator: String,
    /// Regular histogram bins (1..=2048).
    #[arg(long, default_value_t = 128)]
    pub bins: u32,
    #[arg(long, default_value_t = -12.0, allow_hyphen_values = true)]
    pub log2_min: f32,
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    pub log2_max: f32,
    /// cd/m² per unit of scene radiance (conventions.md).
    #[arg(long, default_value_t = 100.0, value_parser = positive_f32)]
    pub luminance_scale: f32,
    /// Exposure bias in stops before the curve.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Histogram path: scatter (point scatter, the seed's) or compute (atomics).
    #[arg(long, default_value = "scatter")]
    pub histogram: String,
    /// Draw the histogram, ceilings, map, curve and exposure marker into the image.
    #[arg(long)]
    pub overlay: bool,
    /// Print the histogram and the map as JSON on stdout (conventions.md).
    #[arg(long)]
    pub json: bool,
    /// Ward's trimming loop: strict (the final map keeps its ceiling) or radiance (pcond3.c's).
    #[arg(long, value_enum, default_value_t = WardLoopArg::Strict)]
    pub ward_loop: WardLoopArg,
    #[arg(long)]
    pub device: Option<String>,
}

/// `--ward-loop` (engine::techniques::tonemap::ward::WardLoop).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WardLoopArg {
    Strict,
    Radiance,
}

impl WardLoopArg {
    pub fn engine(self) -> whiteout_engine::techniques::tonemap::ward::WardLoop {
        use whiteout_engine::techniques::tonemap::ward::WardLoop;
        match self {
            WardLoopArg::Strict => WardLoop::Strict,
            WardLoopArg::Radiance => WardLoop::Radiance,
        }
    }
}

fn positive_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive number, got {s:?}")),
    }
}

#[derive(Args, Debug, Clone)]
pub struct Common {
    /// A built-in scene (`demo/scenes/<name>.toml`) or a path to a scene file.
    #[arg(long, default_value = "smoke")]
    pub scene: String,
    /// Start at shot N (0-based); shots then play in order and loop.
    #[arg(long, default_value_t = 0)]
    pub shot: usize,
    /// A Vulkan device: a substring of its name, or its index. Default: a discrete GPU if
    /// there is one, else lavapipe.
    #[arg(long)]
    pub device: Option<String>,
    /// Simulated frames per second (time is frame / fps, never the clock).
    #[arg(long, default_value_t = 30.0, value_parser = positive_f64)]
    pub fps: f64,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub common: Common,
    /// Quit after N presented frames.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    /// With --frames: write the last frame to this PNG.
    #[arg(long, requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Stress test: resize the window every N frames (exercises swapchain re-creation).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub resize_every: Option<u32>,
    /// Write a JSON report (frames, validation counts, device) here on exit.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Frames recorded ahead of the GPU (each in-flight frame has its own transients, command
    /// buffer and per-frame uniform copies).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=2))]
    pub frames_in_flight: u32,
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Which path computes the cloth's wrinkle weights: gs (the geometry shader) or compute
    /// (the fallback for devices without one). Default: the scene's `[cloth] path`.
    #[arg(long, value_enum)]
    pub wrinkle_path: Option<WrinklePathArg>,
    /// Shader hot reload from this GLSL tree (laid out as glsl/ is). Default: the source
    /// tree's glsl/, when it is there.
    #[arg(long, conflicts_with = "no_shader_watch")]
    pub shader_dir: Option<PathBuf>,
    /// No shader hot reload.
    #[arg(long)]
    pub no_shader_watch: bool,
    /// Quit as --frames does (writing --screenshot and --stats) when stdin closes: a script
    /// ends the run once it has seen what it waits for.
    #[arg(long)]
    pub quit_on_stdin_close: bool,
}

#[derive(Args, Debug)]
pub struct CaptureArgs {
    #[command(flatten)]
    pub common: Common,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Frames to render; the last one is captured.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub frames: u32,
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Simulated time of the captured frame, in seconds from the start of --shot.
    #[arg(long, value_parser = non_negative_f64)]
    pub time: Option<f64>,
    /// A debug view to draw into the capture: shadow_frustum (the shadow light's frustum), hair-shadow (hair and particles show their self-shadowing term alone).
    #[arg(long = "view")]
    pub views: Vec<String>,
    /// Draw the tone-map overlay (histogram, ceilings, map, curve, exposure) into the capture.
    #[arg(long)]
    pub overlay: bool,
    /// Capture the measured (last) frame through RenderDoc's in-app API; run under
    /// `renderdoccmd capture -c PREFIX`.
    #[arg(long)]
    pub renderdoc: bool,
    /// Which path computes the cloth's wrinkle weights: gs (the geometry shader) or compute
    /// (the fallback for devices without one). Default: the scene's `[cloth] path`.
    #[arg(long, value_enum)]
    pub wrinkle_path: Option<WrinklePathArg>,
}

/// `--wrinkle-path` (engine::techniques::cloth).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrinklePathArg {
    Gs,
    Compute,
}

impl WrinklePathArg {
    pub fn engine(self) -> whiteout_engine::scene::WrinklePath {
        match self {
            WrinklePathArg::Gs => whiteout_engine::scene::WrinklePath::Gs,
            WrinklePathArg::Compute => whiteout_engine::scene::WrinklePath::Compute,
        }
    }
}

#[derive(Args, Debug)]
pub struct GraphArgs {
    #[command(flatten)]
    pub common: Common,
    /// Print the JSON summary of the compiled plan instead of DOT.
    #[arg(long)]
    pub json: bool,
    /// A debug view to include: shadow_frustum.
    #[arg(long = "view")]
    pub views: Vec<String>,
    /// Include the tone-map overlay pass.
    #[arg(long)]
    pub overlay: bool,
    /// Write the DOT here instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Which DOT: `passes` (passes left to right by stage, resources and barriers on the
    /// edges) or `resources` (every resource version, clustered by alias slot).
    #[arg(long = "dot-view", value_enum, default_value_t = DotViewArg::Passes)]
    pub dot_view: DotViewArg,
    /// Also write an SVG timeline: passes along x, transients as bars over their lifetimes in
    /// the rows of their alias slots, barrier batches as ticks, bytes per heap. Without -o,
    /// no DOT is printed.
    #[arg(long, value_name = "FILE.svg")]
    pub timeline: Option<PathBuf>,
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DotViewArg {
    Passes,
    Resources,
}

impl DotViewArg {
    pub fn rendergraph(self) -> rendergraph::DotView {
        match self {
            DotViewArg::Passes => rendergraph::DotView::Passes,
            DotViewArg::Resources => rendergraph::DotView::Resources,
        }
    }
}

fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive number, got {s:?}")),
    }
}

fn non_negative_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a non-negative number of seconds, got {s:?}")),
    }
}
