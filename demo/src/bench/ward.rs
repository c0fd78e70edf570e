//! `ward_loop` rows of `whiteout bench`: Ward's strict and Radiance trimming loops
//! (`tonemap::ward::WardLoop`) on a peaky image, a log-normal image and Blender's
//! `sunrise.exr`. The error is the final map's `ceiling_excess` (its largest slope over the
//! slope its own ceiling allows; ≤ 1 keeps Ward's promise), computed by the f64 twin on the
//! GPU's histogram; the time is the `ward_adjust` pass, which runs the loop.
use super::common::{default_shot, measure_format, Group, Knob, Output, Row, Setup};
use anyhow::Result;
use ash::vk;
use whiteout_engine::assets::load_exr_rgb;
use whiteout_engine::scene::ToneOperator;
use whiteout_engine::techniques::tonemap::histogram::{BinLayout, HistogramPath};
use whiteout_engine::techniques::tonemap::run::RunnerOptions;
use whiteout_engine::techniques::tonemap::ward::{peaky_image, ward_f64, WardLoop, WardSettings};
use whiteout_engine::techniques::tonemap::Tonemap;

pub(super) const GROUP: Group = Group {
    name: "ward_loop",
    words: &["ward_loop"],
    knobs: &[Knob { name: "ward_loop", technique: "tonemap", reference: "f64 twin" }],
    run: ward_loop_rows,
};

/// Blender's sunrise sky (Debian's blender-data), the real HDR image of the rows.
pub(crate) const SUNRISE: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";

struct Input {
    name: &'static str,
    width: u32,
    height: u32,
    rgba: Vec<[f32; 4]>,
}

fn grey(name: &'static str, width: u32, height: u32, lum: Vec<f32>) -> Input {
    Input { name, width, height, rgba: lum.into_iter().map(|l| [l, l, l, 1.0]).collect() }
}

/// Log-normal luminance: log2 L normal around 0 with σ = 3 stops (Box–Muller).
fn lognormal(n: usize) -> Vec<f32> {
    let mut rng = whiteout_engine::rng::XorShift64(0x2545F4914F6CDD1D);
    (0..n)
        .map(|_| {
            let (u, v) = (1.0 - rng.next_f64(), rng.next_f64());
            let z = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            (3.0 * z).exp2() as f32
        })
        .collect()
}

fn inputs() -> Result<Vec<Input>> {
    let layout = BinLayout::default();
    let (w, h) = (320u32, 180u32);
    let n = (w * h) as usize;
    let sky = load_exr_rgb(std::path::Path::new(SUNRISE))?;
    let rgba = sky.data.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect();
    Ok(vec![
        // 90 % of the pixels in two adjacent bins, the rest over 16 stops.
        grey("peaky", w, h, peaky_image(n, layout.centre_log2(64), layout.width(), 0.9, 16.0, 3)),
        grey("lognormal", w, h, lognormal(n)),
        Input { name: "sunrise.exr", width: sky.width as u32, height: sky.height as u32, rgba },
    ])
}

fn ward_loop_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, mut out) = (setup.ctx, setup.runs, Output::default());
    let layout = BinLayout::default();
    for input in inputs()? {
        for ward_loop in [WardLoop::Strict, WardLoop::Radiance] {
            let mut s = default_shot(ToneOperator::Ward, 0);
            s.ward.ward_loop = ward_loop;
            let tone = Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, vec![s])?;
            let size = (input.width, input.height, vk::Format::R32G32B32A32_SFLOAT);
            let measured = measure_format(ctx, &tone, &input.rgba, size, RunnerOptions::default(), runs, &|n| n == "ward_adjust");
            tone.destroy(ctx);
            let (run, ms, _) = measured?;
            let twin = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
            let name = format!("{ward_loop:?}").to_lowercase();
            let (error, metric) = match twin.ceiling_excess {
                Some(e) => (e, format!("{}: final map slope / its ceiling ({} passes)", input.name, twin.iterations)),
                None => anyhow::bail!("bench: {} fell back to the linear map under the {name} loop; it has no ceiling to measure", input.name),
            };
            let default = ward_loop == WardSettings::default().ward_loop;
            out.rows.push(Row { knob: "ward_loop", value: format!("{name}/{}", input.name), error, metric, time: ms, default });
        }
    }
    Ok(out)
}
