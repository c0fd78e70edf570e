//! `glsl/include/height_fog.glsl` on the GPU (through `glsl/debug/height_fog_probe.comp`)
//! against its f64 twin (`engine::techniques::height_fog::twin`), under validation: the closed
//! form's optical depth, the midpoint march, Henyey–Greenstein and whole pixels (L_in, T) on the
//! hard cases of the twin's own tests (grazing, level, from below and above, start beyond the
//! surface, deep dense fog, g at ±(1 − 2⁻²⁴)) and on seeded random rays. The tolerance of each
//! comparison is the twin's `f32_bound` for that ray, derived from Vulkan's precision table; the
//! GPU reads f32 inputs, and the twin is evaluated at exactly those values widened to f64.
mod support;
use ash::vk;
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::rng::XorShift64 as Rng;
use whiteout_engine::techniques::height_fog::twin::{f32_bound, f32_phase_bound, fog_pixel, hg_phase, optical_depth, optical_depth_march, Lighting, Medium, Sun, G_LIMIT};

/// One ray and its fog, in the f32 values the GPU reads (height_fog_probe.comp's `Case`).
#[derive(Clone, Copy, Debug)]
struct Case {
    family: &'static str,
    medium: [f32; 4],
    albedo: [f32; 3],
    g: f32,
    sun: Option<[f32; 3]>,
    irradiance: [f32; 3],
    steps: u32,
    ambient: [f32; 3],
    /// The cosθ given to `height_fog_phase` on its own.
    cos: f32,
    eye: [f32; 3],
    dir: [f32; 3],
    distance: f32,
}

const FLOATS: usize = 28;

impl Case {
    fn plain(family: &'static str) -> Case {
        Case {
            family,
            medium: [0.05, 0.2, 3.0, 2.0],
            albedo: [0.9, 0.8, 0.7],
            g: 0.6,
            sun: Some(unit([0.3, 0.8, -0.2])),
            irradiance: [4.0, 3.5, 3.0],
            steps: 0,
            ambient: [0.2, 0.25, 0.3],
            cos: 0.5,
            eye: [1.0, 4.0, -2.0],
            dir: unit([0.6, 0.1, -0.8]),
            distance: 400.0,
        }
    }

    fn pack(&self) -> [f32; FLOATS] {
        let (a, s, e, l, o, d) = (self.albedo, self.sun.unwrap_or([0.0; 3]), self.irradiance, self.ambient, self.eye, self.dir);
        let has_sun = if self.sun.is_some() { 1.0 } else { 0.0 };
        #[rustfmt::skip]
        let packed = [
            self.medium[0], self.medium[1], self.medium[2], self.medium[3],
            a[0], a[1], a[2], self.g,
            s[0], s[1], s[2], has_sun,
            e[0], e[1], e[2], self.steps as f32,
            l[0], l[1], l[2], self.cos,
            o[0], o[1], o[2], 0.0,
            d[0], d[1], d[2], self.distance,
        ];
        packed
    }

    fn medium(&self) -> Medium {
        let m = self.medium.map(f64::from);
        Medium { density: m[0], height_falloff: m[1], base_height: m[2], start: m[3] }
    }

    fn lighting(&self) -> Lighting {
        let w = |v: [f32; 3]| v.map(f64::from);
        let sun = self.sun.map(|s| Sun { dir: w(s), irradiance: w(self.irradiance) });
        Lighting { albedo: w(self.albedo), g: f64::from(self.g), sun, ambient: w(self.ambient) }
    }
}

/// A direction normalised in f64, then rounded to f32 (so it is unit only to f32's rounding).
fn unit(v: [f64; 3]) -> [f32; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| (c / n) as f32)
}

fn hard_cases() -> Vec<Case> {
    let p = Case::plain;
    let mut cases = vec![p("plain")];
    for dy in [1e-7, -1e-7] {
        cases.push(Case { dir: unit([0.6, dy, -0.8]), ..p("grazing") });
    }
    cases.push(Case { dir: [0.0, 0.0, -1.0], ..p("level") });
    cases.push(Case { dir: [1.0, 0.0, 0.0], eye: [0.0, 3.0, 0.0], ..p("level") });
    for d in [[0.0, 1.0, 0.0], [0.3, 0.5, -0.8], [0.9, 0.01, 0.1]] {
        cases.push(Case { eye: [0.0, -20.0, 0.0], dir: unit(d), ..p("below, looking up") });
        cases.push(Case { eye: [0.0, 80.0, 0.0], dir: unit([d[0], -d[1], d[2]]), distance: 150.0, ..p("above, looking down") });
    }
    for distance in [0.0, 1.0, 2.0] {
        cases.push(Case { distance, ..p("start beyond the surface") });
    }
    let dense = [2.0, 0.1, 0.0, 0.0];
    cases.push(Case { medium: dense, eye: [0.0, -20.0, 0.0], dir: unit([1.0, -0.1, 0.0]), distance: 600.0, ..p("deep dense fog") });
    cases.push(Case { medium: [1.0, 1.0, 0.0, 0.0], eye: [0.0, -1000.0, 0.0], dir: unit([1.0, -0.1, 0.0]), distance: 600.0, ..p("deep dense fog") });
    cases.push(Case { medium: [1.0, 1.0, 0.0, 0.0], eye: [0.0, -70.0, 0.0], dir: unit([1.0, 0.2, 0.0]), distance: 1e-3, ..p("deep dense fog") });
    for steps in [1, 4, 16, 64, 256] {
        cases.push(Case { steps, ..p("march") });
        cases.push(Case { steps, eye: [0.0, -20.0, 0.0], dir: unit([0.3, 0.5, -0.8]), ..p("march") });
    }
    // A coarse march of a steep ray into dense fog: one step, |x| ≈ 700.
    for steps in [1, 2] {
        cases.push(Case { steps, medium: [1e-3, 0.5, 0.0, 0.0], eye: [0.0, 50.0, 0.0], dir: unit([0.3, -0.9, 0.1]), distance: 1600.0, ..p("march") });
    }
    let g_limit = G_LIMIT as f32;
    for g in [-g_limit, -0.9999, -0.5, 0.0, 0.5, 0.9999, g_limit] {
        for cos in [-1.0, -0.5, 0.0, 0.5, 0.999, 1.0] {
            cases.push(Case { g, cos, ..p("phase") });
        }
        // The sun straight ahead and straight behind: the peak (or trough) of the pixel's phase.
        let s = unit([0.6, 0.1, -0.8]);
        cases.push(Case { g, sun: Some(s), ..p("phase at the sun") });
        cases.push(Case { g, sun: Some(s.map(|c| -c)), ..p("phase at the sun") });
    }
    cases
}

/// Log-uniform in [lo, hi].
fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f32 {
    (lo * (hi / lo).powf(rng.next_f64())) as f32
}

fn random_case(rng: &mut Rng) -> Case {
    let b = if rng.next_u32() % 10 == 0 { 0.0 } else { log_uniform(rng, 1e-3, 1.0) };
    let h0 = 20.0 * rng.signed_f32();
    let start = if rng.next_u32() % 8 == 0 { 0.0 } else { 30.0 * rng.next_f32() };
    let eye = [100.0 * rng.signed_f32(), h0 - 50.0 + 200.0 * rng.next_f32(), 100.0 * rng.signed_f32()];
    let dir = unit(rng.unit());
    let sun = (rng.next_u32() % 4 != 0).then(|| unit(rng.unit()));
    let steps = [0, 0, 1, 3, 8, 32, 128][rng.next_u32() as usize % 7];
    let colour = |rng: &mut Rng, k: f32| [k * rng.next_f32(), k * rng.next_f32(), k * rng.next_f32()];
    Case {
        family: "random",
        medium: [log_uniform(rng, 1e-4, 1.0), b, h0, start],
        albedo: colour(rng, 1.0),
        g: 0.9999 * rng.signed_f32(),
        sun,
        irradiance: colour(rng, 10.0),
        steps,
        ambient: colour(rng, 1.0),
        cos: rng.signed_f32(),
        eye,
        dir,
        distance: log_uniform(rng, 0.1, 5000.0),
    }
}

/// The probe's results for `cases`: (L_in, T), then (τ closed form, τ march, phase, 0).
fn run_probe(ctx: &Context, cases: &[Case]) -> Vec<[f32; 8]> {
    let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
    let words = whiteout_spirv::get("debug/height_fog_probe.comp").unwrap();
    let pipeline = ctx.compute_pipeline("height_fog_probe", words, &[slot(0), slot(1)], 4).unwrap();
    let packed: Vec<[f32; FLOATS]> = cases.iter().map(Case::pack).collect();
    let input = support::storage(ctx, "height_fog_cases", &packed);
    let n = cases.len() as u32;
    let bytes = support::run_compute(ctx, pipeline, &[(0, input.buffer)], 1, u64::from(n) * 32, n, [n.div_ceil(64), 1, 1]);
    input.destroy(ctx);
    ctx.release_pipeline(&pipeline);
    support::floats(&bytes).chunks_exact(8).map(|c| std::array::from_fn(|i| c[i])).collect()
}

/// The largest error seen, as a fraction of its bound, and the largest bound on T.
#[derive(Default, Debug)]
struct Seen {
    worst_fraction: f64,
    worst_t_bound: f64,
    compared: usize,
    /// Bounds relative to their values (T and L_in), in units of u = 2⁻²⁴, and the largest.
    relative: Vec<f64>,
    worst_relative: (f64, String),
}

impl Seen {
    fn report(&mut self, what: &str) {
        self.relative.sort_by(f64::total_cmp);
        let at = |q: f64| self.relative.get(((self.relative.len() as f64 - 1.0) * q) as usize).copied().unwrap_or(0.0);
        eprintln!("{what}: {} comparisons, worst error {:.3} of its bound; bounds on T and L_in relative to them: median {:.0} u, 90% {:.0} u, max {:.0} u ({}); largest bound on T {:.2e}", self.compared, self.worst_fraction, at(0.5), at(0.9), at(1.0), self.worst_relative.1, self.worst_t_bound);
    }
}

impl Seen {
    fn check(&mut self, what: &str, case: &Case, gpu: f32, twin: f64, bound: f64) {
        let err = (f64::from(gpu) - twin).abs();
        // ∞ only where the twin itself overflows (τ deep below the layer); T and L_in stay bounded.
        assert!(bound.is_finite() || twin.is_infinite(), "{} {what}: bound {bound:e}\n{case:?}", case.family);
        assert!(err <= bound, "{} {what}: GPU {gpu:e}, twin {twin:e}, |error| {err:e} > bound {bound:e}\n{case:?}", case.family);
        // The statistics are of rounding errors: past the shader's saturation of τ at e⁸
        // (HEIGHT_FOG_LN_TAU_MAX) τ's bound is what the clamp changes, and below 2⁻¹⁰² the flush
        // floor (2⁻¹²⁶) is more than u of the value (a T below f32's range is 0, its bound itself).
        let saturated = what.starts_with('τ') && twin >= 8f64.exp();
        if bound > 0.0 && bound.is_finite() && !saturated && twin.abs() >= 2f64.powi(-102) {
            self.worst_fraction = self.worst_fraction.max(err / bound);
            if what == "T" || what == "L_in" {
                let r = bound / twin * 16_777_216.0;
                if r > self.worst_relative.0 {
                    self.worst_relative = (r, format!("{} {what}", case.family));
                }
                self.relative.push(r);
            }
        }
        self.compared += 1;
    }
}

/// Every comparison of one case: all eight outputs finite, and each within its bound.
fn check_case(seen: &mut Seen, case: &Case, got: &[f32; 8]) {
    assert!(got.iter().all(|x| x.is_finite()), "{}: non-finite output {got:?}\n{case:?}", case.family);
    if f64::from(case.g).abs() >= 1.0 {
        return;
    }
    let (m, light) = (case.medium(), case.lighting());
    let (eye, dir, distance) = (case.eye.map(f64::from), case.dir.map(f64::from), f64::from(case.distance));
    let (l, t) = fog_pixel(&m, &light, eye, dir, distance, case.steps);
    let b = f32_bound(&m, &light, eye, dir, distance, case.steps);
    seen.check("T", case, got[3], t, b.transmittance);
    for c in 0..3 {
        seen.check("L_in", case, got[c], l[c], b.in_scatter[c]);
    }
    seen.worst_t_bound = seen.worst_t_bound.max(b.transmittance);
    let closed = f32_bound(&m, &light, eye, dir, distance, 0);
    seen.check("τ (closed form)", case, got[4], optical_depth(&m, eye, dir, distance), closed.optical_depth);
    if case.steps > 0 {
        seen.check("τ (march)", case, got[5], optical_depth_march(&m, eye, dir, distance, case.steps), b.optical_depth);
    }
    let (g, cos) = (f64::from(case.g), f64::from(case.cos));
    seen.check("phase", case, got[6], hg_phase(g, cos), f32_phase_bound(g, cos));
}

#[test]
fn hard_cases_match_the_twin_within_the_f32_bound() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut cases = hard_cases();
    // g = ±1 exactly is outside the scene's (−1, 1): only finiteness is asked of it.
    for g in [-1.0, 1.0] {
        for cos in [-1.0, 1.0] {
            cases.push(Case { g, cos, sun: Some(Case::plain("").dir), ..Case::plain("g = ±1") });
        }
    }
    let got = run_probe(&ctx, &cases);
    let mut seen = Seen::default();
    for (case, got) in cases.iter().zip(&got) {
        check_case(&mut seen, case, got);
    }
    seen.report("hard cases");
    support::finish_clean(ctx);
}

#[test]
fn seeded_random_rays_match_the_twin_within_the_f32_bound() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut rng = Rng(0xf0_9f_8c_ab);
    let cases: Vec<Case> = (0..512).map(|_| random_case(&mut rng)).collect();
    let got = run_probe(&ctx, &cases);
    let mut seen = Seen::default();
    for (case, got) in cases.iter().zip(&got) {
        check_case(&mut seen, case, got);
    }
    seen.report("random rays");
    // A bound too loose to see an error a display would show would prove nothing: on these
    // ordinary rays it must stay under half an 8-bit step.
    assert!(seen.worst_t_bound <= 0.5 / 255.0, "bound on T up to {:e}", seen.worst_t_bound);
    support::finish_clean(ctx);
}
