//! The f64 twin of `height_fog` (the shader side is `glsl/include/height_fog.glsl`; nothing is
//! shared with it): exponential height fog, σ(y) = a·exp(−b·(y − h0)) per metre, along the ray
//! o + t·d from t = s0 (`start`, a negative start counts as 0) to the surface at t = s1, and the
//! sun's single scattering by Henyey–Greenstein (Henyey & Greenstein 1941). The medium's
//! shadowing towards the sun is ignored, the usual real-time approximation (Wenzel, "Real-time
//! atmospheric effects in games", SIGGRAPH 2006 course; Quilez, "better fog").
//!
//! `t` is the ray's parameter: with a direction off unit length by rounding, the twin and the
//! GPU still integrate the same segment. Only the phase angle normalises the directions.
//!
//! [`f32_bound`] bounds how far the GPU's f32 functions can be from this twin for the same
//! inputs. It follows the shader's operations one by one.
#![deny(unsafe_code)]
use std::f64::consts::PI;

/// The fog's medium: `density` a (per metre at the base height), `height_falloff` b (per
/// metre), `base_height` h0 (m), `start` s0 (m along the ray).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    pub density: f64,
    pub height_falloff: f64,
    pub base_height: f64,
    pub start: f64,
}

/// The sun: a unit vector towards it and its irradiance at normal incidence (RGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    pub dir: [f64; 3],
    pub irradiance: [f64; 3],
}

/// What the fog scatters: albedo (RGB), HG anisotropy g in (−1, 1) (g > 0 forward), an
/// optional sun and an isotropic ambient radiance (RGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    pub albedo: [f64; 3],
    pub g: f64,
    pub sun: Option<Sun>,
    pub ambient: [f64; 3],
}

/// The fogged part of a ray, when it is not empty: its length L, the height y0 where it starts,
/// the exponent e0 = −b·(y0 − h0) there and x = b·d_y·L, by how much the exponent drops along it.
struct Segment {
    len: f64,
    y0: f64,
    e0: f64,
    x: f64,
}

fn segment(m: &Medium, eye: [f64; 3], dir: [f64; 3], distance: f64) -> Option<Segment> {
    let s0 = m.start.max(0.0);
    if !(distance > s0 && m.density > 0.0) {
        return None;
    }
    let (len, y0) = (distance - s0, eye[1] + s0 * dir[1]);
    Some(Segment { len, y0, e0: -m.height_falloff * (y0 - m.base_height), x: m.height_falloff * dir[1] * len })
}

/// ln φ(x), φ(x) = (1 − e^(−x))/x = −expm1(−x)/x, φ(0) = 1, for any x: expm1 has no
/// cancellation at small |x|, and for x < 0 φ(x) = e^(−x)·φ(−x) keeps it from overflowing.
fn ln_phi(x: f64) -> f64 {
    let y = x.abs();
    let positive = if y == 0.0 { 0.0 } else { (-(-y).exp_m1() / y).ln() };
    (-x).max(0.0) + positive
}

/// τ = ∫_{s0}^{s1} σ(o_y + t·d_y) dt in closed form: a·L·exp(e0)·φ(x), summed in logarithms, so
/// that a ray deep below the layer gives τ = ∞ (T = 0) and never 0·∞.
pub fn optical_depth(m: &Medium, eye: [f64; 3], dir: [f64; 3], distance: f64) -> f64 {
    segment(m, eye, dir, distance).map_or(0.0, |s| (m.density.ln() + s.len.ln() + s.e0 + ln_phi(s.x)).exp())
}

/// τ by the midpoint rule with `steps` equal steps over [s0, s1] (what the GPU's march
/// computes); 0 steps is the closed form.
pub fn optical_depth_march(m: &Medium, eye: [f64; 3], dir: [f64; 3], distance: f64, steps: u32) -> f64 {
    if steps == 0 {
        return optical_depth(m, eye, dir, distance);
    }
    let Some(s) = segment(m, eye, dir, distance) else { return 0.0 };
    let h = s.len / f64::from(steps);
    let sigma = |t: f64| m.density * (-m.height_falloff * (s.y0 + t * dir[1] - m.base_height)).exp();
    (0..steps).map(|i| sigma((f64::from(i) + 0.5) * h) * h).sum()
}

/// HG from η = 1 − sgn(g)·cosθ: the denominator 1 + g² − 2g·cosθ written as
/// (1 − |g|)² + 2|g|·η, two non-negative terms. No cancellation as g → ±1 on either side.
fn hg_eta(g: f64, eta: f64) -> f64 {
    let ag = g.abs();
    let d = (1.0 - ag) * (1.0 - ag) + 2.0 * ag * eta;
    (1.0 - ag) * (1.0 + ag) / (4.0 * PI * d * d.sqrt())
}

/// Henyey–Greenstein, p = (1 − g²) / (4π (1 + g² − 2g·cosθ)^{3/2}), per steradian, with θ
/// between the view ray and the direction towards the sun (g > 0: brightest towards the sun).
pub fn hg_phase(g: f64, cos: f64) -> f64 {
    hg_eta(g, 1.0 - g.signum() * cos.clamp(-1.0, 1.0))
}

/// η between two directions (normalised here): |d̂ − sgn(g)·ŝ|²/2, which for unit vectors is
/// 1 − sgn(g)·cosθ without cancellation near the peak.
fn eta_between(g: f64, d: [f64; 3], s: [f64; 3]) -> f64 {
    let unit = |v: [f64; 3]| v.map(|c| c / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
    let (d, s, sg) = (unit(d), unit(s), g.signum());
    (0..3).map(|i| (d[i] - sg * s[i]).powi(2)).sum::<f64>() / 2.0
}

/// One pixel: (L_in, T) with T = exp(−τ), L_in = albedo ⊙ (E_sun·p(cosθ) + L_amb)·(1 − T),
/// 1 − T by expm1; `steps` as in [`optical_depth_march`].
pub fn fog_pixel(m: &Medium, light: &Lighting, eye: [f64; 3], dir: [f64; 3], distance: f64, steps: u32) -> ([f64; 3], f64) {
    let tau = optical_depth_march(m, eye, dir, distance, steps);
    let scattered = -(-tau).exp_m1();
    let p = light.sun.map(|s| (hg_eta(light.g, eta_between(light.g, dir, s.dir)), s.irradiance));
    let radiance = |c: usize| light.ambient[c] + p.map_or(0.0, |(p, e)| e[c] * p);
    (std::array::from_fn(|c| light.albedo[c] * radiance(c) * scattered), (-tau).exp())
}

// ---------------------------------------------------------------------------------------------
// The GPU's f32 error, against this twin.
//
// Model: Vulkan's precision table for 32-bit floats (Vulkan specification, "Precision and
// Operation of SPIR-V Instructions"): +, −, × correctly rounded (½ ULP, and a fused a·b + c is
// covered), x/y 2.5 ULP, inversesqrt 2 ULP, exp (3 + 2|x|) ULP, log 3 ULP outside [0.5, 2] and
// absolute 2⁻²¹ inside. One ULP of a result r is at most 2u·|r|, u = 2⁻²⁴. Any result may be
// a flushed denormal, 2⁻¹²⁶ more. The inputs are exact f32 values.
//
// Each shader operation becomes one `R` operation (Wilkinson's running error analysis): the
// exact value, and a bound on the GPU's distance from it, made of the operands' bounds pushed
// through the operation (second-order terms kept) plus its own rounding. Where the shader
// branches on a computed value (the series threshold, the saturating product, T's flush to 0)
// and the value's bound straddles the threshold, either branch may run: both are followed.
//
// Size (engine/tests/height_fog_math.rs, 512 seeded rays on lavapipe): a median of 23 u of the
// value for T and L_in, 90% within 180 u. Where it is larger the problem is: T's relative error
// is τ times τ's (6·10³ u at T ≈ 10⁻²⁰), and exp's 2|x| ULP grows with the exponent. The bound
// on T never passed 2.9·10⁻⁶ absolute, and lavapipe's results came within 0.43 of it at worst.
// The twin's own f64 rounding (ε = 2⁻⁵², a few ε per term) is added.
// ---------------------------------------------------------------------------------------------

const U: f64 = 1.0 / 16_777_216.0;
const FLUSH: f64 = f32::MIN_POSITIVE as f64;
const EPS64: f64 = f64::EPSILON;
/// The shader's branch points and saturation (height_fog.glsl's constants, restated).
const SERIES: f64 = 0.25;
const E_SPLIT: f64 = 64.0;
const M_SPLIT: f64 = 4_294_967_296.0;
const LN_TAU_MAX: f64 = 8.0;
const TAU_ZERO: f64 = 104.0;
/// The f32 next to ±1 (1 − 2⁻²⁴), where the shader clamps g: every f32 in (−1, 1) is within it,
/// and its HG peak (4.4·10¹³) is finite in f32.
pub const G_LIMIT: f64 = 1.0 - U;

/// n ULP of a result of size `mag`, and a denormal flushed. Near 0 one ULP is the spacing there
/// (2⁻¹⁴⁹, or 2⁻¹²⁶ where denormals flush): a (3 + 2|x|)-ULP exp of a large negative x may be
/// that many spacings from 0.
fn ulps(n: f64, mag: f64) -> f64 {
    n * (2.0 * U * mag).max(FLUSH) + FLUSH
}

/// One shader value: `v` its exact value, `e` a bound on the GPU's distance from it.
#[derive(Clone, Copy, Debug)]
struct R {
    v: f64,
    e: f64,
}

impl R {
    fn x(v: f64) -> R {
        R { v, e: 0.0 }
    }
    /// An f32 literal of the exact value `v` (rounded once, maybe from a double).
    fn lit(v: f64) -> R {
        R { v, e: (U + EPS64) * v.abs() }
    }
    /// A correctly rounded result (n_ulp = ½) or one within n_ulp ULP. An unbounded operand
    /// (∞, or 0·∞ from one) leaves the result unbounded, never NaN.
    fn round(v: f64, e: f64, n_ulp: f64) -> R {
        let e = e + ulps(n_ulp, v.abs() + e);
        R { v, e: if e.is_nan() { f64::INFINITY } else { e } }
    }
    fn add(self, o: R) -> R {
        R::round(self.v + o.v, self.e + o.e, 0.5)
    }
    fn sub(self, o: R) -> R {
        self.add(o.neg())
    }
    fn neg(self) -> R {
        R { v: -self.v, e: self.e }
    }
    fn abs(self) -> R {
        R { v: self.v.abs(), e: self.e }
    }
    fn mul(self, o: R) -> R {
        R::round(self.v * o.v, self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e, 0.5)
    }
    fn div(self, o: R) -> R {
        let slack = o.v.abs() - o.e;
        if !(slack > 0.0) {
            return R { v: self.v / o.v, e: f64::INFINITY };
        }
        R::round(self.v / o.v, (self.v.abs() * o.e + o.v.abs() * self.e) / (o.v.abs() * slack), 2.5)
    }
    fn exp(self) -> R {
        let v = self.v.exp();
        // e^(v+e) − e^v, as e^v·expm1(e) unless e^v underflows f64 (0·∞ otherwise).
        let e = if v > 0.0 { v * self.e.exp_m1() } else { (self.v + self.e).exp() };
        R::round(v, e, 3.0 + 2.0 * (self.v.abs() + self.e))
    }
    fn ln(self) -> R {
        if !(self.v > self.e) {
            return R { v: self.v.ln(), e: f64::INFINITY };
        }
        let (v, e) = (self.v.ln(), -(-self.e / self.v).ln_1p());
        R { v, e: e + ulps(3.0, v.abs() + e).max(2f64.powi(-21)) }
    }
    fn inverse_sqrt(self) -> R {
        let v = 1.0 / self.v.sqrt();
        let e = if self.v > self.e { 1.0 / (self.v - self.e).sqrt() - v } else { f64::INFINITY };
        R::round(v, e, 2.0)
    }
    /// Either of two evaluations of the same quantity (branches on either side of a threshold).
    fn either(self, o: R) -> R {
        R { v: self.v, e: worst(self.e, o.e + (o.v - self.v).abs()) }
    }
}

/// The larger bound; NaN (an unbounded one) wins, where f64::max would drop it.
fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::INFINITY } else { a.max(b) }
}

/// Where the GPU branches on `x < at`: `lo` below, `hi` at or above, both where unsure.
fn branch(x: R, at: f64, lo: impl Fn() -> R, hi: impl Fn() -> R) -> R {
    if x.v + x.e < at {
        lo()
    } else if x.v - x.e >= at {
        hi()
    } else {
        lo().either(hi())
    }
}

/// height_fog_phi_series: Horner to x⁶; the first term left out, x⁷/8!, is the truncation.
fn phi_series_f32(x: R) -> R {
    let c = [1.0, -1.0 / 2.0, 1.0 / 6.0, -1.0 / 24.0, 1.0 / 120.0, -1.0 / 720.0, 1.0 / 5040.0];
    let mut p = R::lit(c[6]);
    for &k in c[..6].iter().rev() {
        p = R::lit(k).add(x.mul(p));
    }
    R { v: p.v, e: p.e + (x.v + x.e).powi(7) / 40320.0 }
}

/// height_fog_phi: the series below SERIES, (1 − exp(−x))/x above.
fn phi_f32(x: R) -> R {
    branch(x, SERIES, || phi_series_f32(x), || R::x(1.0).sub(x.neg().exp()).div(x))
}

/// height_fog_one_minus_exp: 1 − e^(−x) as x·φ(x) below SERIES, directly above.
fn one_minus_exp_f32(x: R) -> R {
    branch(x, SERIES, || x.mul(phi_series_f32(x)), || R::x(1.0).sub(x.neg().exp()))
}

/// height_fog_scale: m·e^e directly while both are moderate, else exp(min(log m + e, 8)).
/// The candidates the GPU may compute (two where the split is unsure).
fn scale_f32(m: R, e: R) -> Vec<R> {
    let direct = || m.mul(e.exp());
    let logs = || {
        let l = m.ln().add(e);
        R { v: l.v.min(LN_TAU_MAX), e: l.e }.exp()
    };
    if e.v + e.e <= E_SPLIT && m.v + m.e <= M_SPLIT {
        vec![direct()]
    } else if e.v - e.e > E_SPLIT || m.v - m.e > M_SPLIT {
        vec![logs()]
    } else {
        vec![direct(), logs()]
    }
}

/// height_fog_optical_depth (steps 0) or height_fog_march: the candidate τ's.
fn tau_f32(m: &Medium, eye: [f64; 3], dir: [f64; 3], distance: f64, steps: u32) -> Vec<R> {
    let s0 = m.start.max(0.0);
    if !(distance > s0 && m.density > 0.0) {
        return vec![R::x(0.0)];
    }
    let len = R::x(distance).sub(R::x(s0));
    let y0 = R::x(eye[1]).add(R::x(s0).mul(R::x(dir[1])));
    let b = R::x(m.height_falloff);
    let x = b.mul(R::x(dir[1])).mul(len);
    let e0 = b.mul(R::x(m.base_height).sub(y0));
    let e = if x.v < 0.0 { e0.sub(x) } else { e0 };
    let ax = x.abs();
    let a = R::x(m.density);
    if steps == 0 {
        return scale_f32(a.mul(len).mul(phi_f32(ax)), e);
    }
    let inv_n = R::x(1.0).div(R::x(f64::from(steps)));
    let step = ax.mul(inv_n);
    let terms = (0..steps).map(|j| step.neg().mul(R::x(f64::from(j))).exp());
    let m = a.mul(len.mul(inv_n)).mul(terms.fold(R::x(0.0), R::add));
    scale_f32(m, e.sub(R::x(0.5).mul(step)))
}

/// η from two f32 directions as the shader forms it, 0.5·dot(v, v) with v = d − sgn(g)·s, and
/// held against the twin's η (normalised directions): their difference is part of the bound.
fn eta_between_f32(g: f64, d: [f64; 3], s: [f64; 3]) -> R {
    let sg = if g < 0.0 { -1.0 } else { 1.0 };
    let v: [R; 3] = std::array::from_fn(|i| R::x(d[i]).sub(R::x(sg * s[i])));
    // Positive terms: two additions in any order (or fused) round at most u of the total each.
    let sq = v.map(|c| c.mul(c));
    let sum: f64 = sq.iter().map(|c| c.v).sum();
    let e = sq.iter().map(|c| c.e).sum::<f64>();
    let exact = R { v: 0.5 * sum, e: 0.5 * (e + 2.0 * ulps(0.5, sum + e)) };
    // The twin's η: its normalised components err by 3ε, so v = d̂ − sgn(g)·ŝ by 6ε·(|d̂_i| + |ŝ_i|)
    // each and η = |v|²/2 by |v|·12ε + 3εη, with |v| = √(2η).
    let twin = eta_between(g, d, s);
    R { v: twin, e: exact.e + (exact.v - twin).abs() + 16.0 * EPS64 * ((2.0 * twin).sqrt() + twin) }
}

/// height_fog_phase_eta: HG from η (g clamped to ±G_LIMIT).
fn phase_f32(g: f64, eta: R) -> R {
    let ag = g.abs().min(G_LIMIT);
    let w = R::x(1.0).sub(R::x(ag));
    let d = w.mul(w).add(R::x(2.0 * ag).mul(eta));
    let n = w.mul(R::x(1.0).add(R::x(ag)));
    n.div(R::lit(4.0 * PI).mul(d)).mul(d.inverse_sqrt())
}

/// How far the GPU's `height_fog_phase(g, cos)` can be from [`hg_phase`] (same f32 inputs).
pub fn f32_phase_bound(g: f64, cos: f64) -> f64 {
    let sg = if g < 0.0 { -1.0 } else { 1.0 };
    let p = phase_f32(g, R::x(1.0).sub(R::x(sg * cos.clamp(-1.0, 1.0))));
    let twin = hg_phase(g, cos);
    p.e + (p.v - twin).abs() + 16.0 * EPS64 * twin
}

/// Bounds on |GPU − twin| for one ray: τ, T and each channel of L_in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bound {
    pub optical_depth: f64,
    pub transmittance: f64,
    pub in_scatter: [f64; 3],
}

/// The GPU's f32 error against [`optical_depth_march`] and [`fog_pixel`] for the same f32
/// inputs (see the section's comment). τ's bound includes what the saturation changes (τ above
/// e⁸ ≈ 2981 becomes e⁸ there); T and L_in are unchanged by it, since T = 0 (below 10⁻¹²⁹⁴) in
/// both. A bound is ∞ where a shader operation's result could be 0 or negative before a log,
/// a division or an inverse square root (outside the domain, not met by sane inputs).
pub fn f32_bound(m: &Medium, light: &Lighting, eye: [f64; 3], dir: [f64; 3], distance: f64, steps: u32) -> Bound {
    let tau_twin = optical_depth_march(m, eye, dir, distance, steps);
    let (l_twin, t_twin) = fog_pixel(m, light, eye, dir, distance, steps);
    // The twin's own rounding: a few ε for each term of its sum of logarithms (or of its march)
    // relative to the largest of them; b·|y| bounds the exponent's.
    let ln_abs = |v: f64| if v > 0.0 { v.ln().abs() } else { 0.0 };
    let scale = 4.0 + f64::from(steps) + ln_abs(m.density) + ln_abs(distance - m.start.max(0.0));
    let heights = eye[1].abs() + m.start.abs() * dir[1].abs() + m.base_height.abs() + distance * dir[1].abs();
    let twin_rel = 8.0 * EPS64 * (scale + m.height_falloff.abs() * heights);
    let p = light.sun.map(|s| (phase_f32(light.g, eta_between_f32(light.g, dir, s.dir)), s.irradiance));
    let mut bound = Bound::default();
    for tau in tau_f32(m, eye, dir, distance, steps) {
        let tau = R { v: tau.v, e: tau.e + twin_rel * tau.v };
        bound.optical_depth = worst(bound.optical_depth, tau.e + (tau.v - tau_twin).abs());
        let t = branch(tau, TAU_ZERO, || tau.neg().exp(), || R { v: (-tau.v).exp(), e: (tau.e - tau.v).exp() });
        bound.transmittance = worst(bound.transmittance, t.e + (t.v - t_twin).abs() + 4.0 * EPS64 * t_twin);
        let w = one_minus_exp_f32(tau);
        for c in 0..3 {
            let ambient = R::x(light.ambient[c]);
            let radiance = p.map_or(ambient, |(p, e)| ambient.add(R::x(e[c]).mul(p)));
            let l = R::x(light.albedo[c]).mul(radiance).mul(w);
            let err = l.e + (l.v - l_twin[c]).abs() + 16.0 * EPS64 * l_twin[c].abs();
            bound.in_scatter[c] = worst(bound.in_scatter[c], err);
        }
    }
    bound
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Adaptive Simpson (Lyness's stopping rule, Richardson-corrected) to `tol` absolute.
    fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
        fn step(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, whole: f64, tol: f64, depth: u32) -> f64 {
            let (m, lm, rm) = ((a + b) / 2.0, (3.0 * a + b) / 4.0, (a + 3.0 * b) / 4.0);
            let (flm, frm) = (f(lm), f(rm));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            let delta = left + right - whole;
            if depth == 0 || delta.abs() <= 15.0 * tol {
                return left + right + delta / 15.0;
            }
            step(f, a, m, fa, flm, fm, left, tol / 2.0, depth - 1) + step(f, m, b, fm, frm, fb, right, tol / 2.0, depth - 1)
        }
        let (fa, fm, fb) = (f(a), f((a + b) / 2.0), f(b));
        step(f, a, b, fa, fm, fb, (b - a) / 6.0 * (fa + 4.0 * fm + fb), tol, 50)
    }

    /// Accuracy asked of the quadrature, relative to ∫|f|: within three decades of ε, so that it
    /// resolves the twin's own f64 errors (a cancelling 1 − e^(−x) at x = 10⁻⁵ errs by 2·10⁻¹¹).
    const QUAD: f64 = 1e-13;
    /// The quadrature's own rounding, relative to ∫|f|: each panel's Simpson sum (a dozen
    /// operations) and the recursion's additions, at most 50 levels deep (a tree, not a chain).
    const QUAD_ROUNDING: f64 = 64.0 * EPS64;

    fn fog() -> Medium {
        Medium { density: 0.05, height_falloff: 0.2, base_height: 3.0, start: 2.0 }
    }

    fn unit(v: [f64; 3]) -> [f64; 3] {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / n)
    }

    /// The closed form against quadrature of σ along the ray, to QUAD plus the twin's own
    /// rounding (a few ε per term of its logarithms: |ln a|, |ln L|, |e0|, |x|).
    fn check_against_quadrature(m: &Medium, eye: [f64; 3], dir: [f64; 3], distance: f64) -> f64 {
        let sigma = |t: f64| m.density * (-m.height_falloff * (eye[1] + t * dir[1] - m.base_height)).exp();
        let got = optical_depth(m, eye, dir, distance);
        let s0 = m.start.max(0.0);
        let scale = sigma(s0).max(sigma(distance)) * (distance - s0);
        let want = simpson(&sigma, s0, distance, QUAD * scale);
        let s = segment(m, eye, dir, distance).unwrap();
        // The twin's rounding: a few ε per term of its logarithms; the integrand's: its exponent's.
        let twin = 8.0 * EPS64 * (4.0 + m.density.ln().abs() + s.len.ln().abs() + s.e0.abs() + s.x.abs()) * want;
        let quad = (QUAD + QUAD_ROUNDING + 4.0 * EPS64 * (s.e0.abs() + s.x.abs())) * scale;
        assert!((got - want).abs() <= quad + twin, "τ {got:e}, quadrature {want:e}, |error| {:e} (dir {dir:?})", (got - want).abs());
        got
    }

    #[test]
    fn closed_form_matches_quadrature_on_grazing_rays() {
        for dy in [1e-7, -1e-7] {
            let dir = unit([0.6, dy, -0.8]);
            let tau = check_against_quadrature(&fog(), [0.0, 4.0, 0.0], dir, 500.0);
            assert!(tau > 0.0);
        }
    }

    #[test]
    fn closed_form_matches_quadrature_parallel_to_the_layers() {
        let tau = check_against_quadrature(&fog(), [1.0, 5.0, -2.0], [0.0, 0.0, -1.0], 300.0);
        let want = 0.05 * (-0.2f64 * 2.0).exp() * 298.0;
        assert!((tau - want).abs() <= 4.0 * EPS64 * want, "{tau} against a·e^(−b(y − h0))·L = {want}");
    }

    #[test]
    fn closed_form_matches_quadrature_from_below_looking_up() {
        for dir in [[0.0, 1.0, 0.0], unit([0.3, 0.5, -0.8]), unit([0.9, 0.01, 0.1])] {
            check_against_quadrature(&fog(), [0.0, -20.0, 0.0], dir, 400.0);
        }
    }

    #[test]
    fn closed_form_matches_quadrature_from_above_looking_down() {
        for dir in [[0.0, -1.0, 0.0], unit([0.3, -0.5, -0.8]), unit([0.9, -0.01, 0.1])] {
            check_against_quadrature(&fog(), [0.0, 80.0, 0.0], dir, 150.0);
        }
    }

    #[test]
    fn start_beyond_the_surface_has_no_fog() {
        let m = Medium { start: 10.0, ..fog() };
        let light = Lighting { albedo: [1.0; 3], g: 0.7, sun: Some(Sun { dir: [0.0, 1.0, 0.0], irradiance: [5.0; 3] }), ambient: [0.2; 3] };
        for distance in [0.0, 5.0, 10.0] {
            assert_eq!(optical_depth(&m, [0.0; 3], [0.0, -1.0, 0.0], distance), 0.0);
            assert_eq!(optical_depth_march(&m, [0.0; 3], [0.0, -1.0, 0.0], distance, 8), 0.0);
            assert_eq!(fog_pixel(&m, &light, [0.0; 3], [0.0, -1.0, 0.0], distance, 0), ([0.0; 3], 1.0));
        }
    }

    #[test]
    fn deep_dense_fog_underflows_to_zero_without_nan() {
        let light = Lighting { albedo: [0.9; 3], g: 0.5, sun: Some(Sun { dir: [0.0, 1.0, 0.0], irradiance: [3.0; 3] }), ambient: [0.1; 3] };
        // Dense but finite (τ ≈ 10⁴, checked by quadrature), then so deep below the layer that
        // e^(−b(y − h0)) overflows f64 (τ = ∞).
        let dense = Medium { density: 2.0, height_falloff: 0.1, base_height: 0.0, start: 0.0 };
        check_against_quadrature(&dense, [0.0, -20.0, 0.0], unit([1.0, -0.1, 0.0]), 600.0);
        let deep = Medium { density: 1.0, height_falloff: 1.0, base_height: 0.0, start: 0.0 };
        for (m, eye) in [(dense, [0.0, -20.0, 0.0]), (deep, [0.0, -1000.0, 0.0])] {
            for steps in [0, 16] {
                let (l, t) = fog_pixel(&m, &light, eye, unit([1.0, -0.1, 0.0]), 600.0, steps);
                assert_eq!(t, 0.0, "T underflows to 0");
                let want = 0.9 * (3.0 * hg_phase(0.5, -0.1 / 1.01f64.sqrt()) + 0.1);
                assert!(l.iter().all(|&c| (c - want).abs() <= 8.0 * EPS64 * want), "L_in {l:?}, want {want} (1 − T = 1)");
            }
        }
    }

    #[test]
    fn hg_integrates_to_one() {
        for g in [-0.9999, -0.5, 0.0, 0.5, 0.9999] {
            // Over the sphere: 2π ∫ p dcosθ, in η = 1 − sgn(g)cosθ ∈ [0, 2], where the peak (width
            // (1 − |g|)²) sits at η = 0, split geometrically so each panel sees it at its scale.
            let f = |eta: f64| 2.0 * PI * hg_eta(g, eta);
            let mut edges = vec![0.0];
            let mut x = (1.0 - g.abs()).powi(2);
            while x < 2.0 {
                edges.push(x);
                x *= 4.0;
            }
            edges.push(2.0);
            let total: f64 = edges.windows(2).map(|w| simpson(&f, w[0], w[1], QUAD / edges.len() as f64)).sum();
            assert!((total - 1.0).abs() <= QUAD + QUAD_ROUNDING, "g {g}: ∫ p dω = {total}");
        }
    }

    #[test]
    fn hg_is_finite_and_non_negative_at_the_limits() {
        for g in [-G_LIMIT, -0.9999, 0.9999, G_LIMIT] {
            for cos in [-1.0, 1.0] {
                let p = hg_phase(g, cos);
                assert!(p.is_finite() && p >= 0.0, "g {g}, cos {cos}: {p}");
            }
            // The peak is (1 + |g|)/(4π(1 − |g|)²), reached looking along sgn(g)·sun.
            let peak = (1.0 + g.abs()) / (4.0 * PI * (1.0 - g.abs()).powi(2));
            let p = hg_phase(g, g.signum());
            assert!((p - peak).abs() <= 8.0 * EPS64 * peak, "g {g}: peak {p}, want {peak}");
        }
    }

    #[test]
    fn midpoint_march_converges_as_one_over_n_squared() {
        // Along any ray σ is an exponential in t, so with z = |x|/(2N) the midpoint sum is the
        // integral times z/sinh z: the error is −τ(z²/6 − 7z⁴/360 + …), an alternating series
        // with decreasing terms for z < 1. So E(N)/E(2N) lies in [4(1 − 7z²/60), 4/(1 − 7z²/240)].
        let (m, eye, dir) = (fog(), [0.0, -5.0, 0.0], unit([0.2, 0.6, -0.7]));
        let tau = optical_depth(&m, eye, dir, 40.0);
        let x = segment(&m, eye, dir, 40.0).unwrap().x.abs();
        let err = |n: u32| (optical_depth_march(&m, eye, dir, 40.0, n) - tau).abs();
        for n in [4u32, 16, 64, 256] {
            let z = x / (2.0 * f64::from(n));
            let ratio = err(n) / err(2 * n);
            assert!(ratio >= 4.0 * (1.0 - 7.0 * z * z / 60.0) && ratio <= 4.0 / (1.0 - 7.0 * z * z / 240.0), "N {n}: ratio {ratio}");
        }
    }
}
