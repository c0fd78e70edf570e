//! The artist's 6-point S-curve: a quadratic Bézier toe (P0, P1, P2), a straight segment
//! (P2 → P3) and a quadratic Bézier shoulder (P3, P4, P5), mapping display-linear x ∈ [0, 1] to
//! display-linear y ∈ [0, 1] (the seed: "6-point S-curve … evaluated for each pixel").
//!
//! The slope dy/dx is continuous at both joins by construction: the artist sets P0, P1, P4,
//! P5, and two scalars `s2 ≤ s3` place P2 and P3 on the segment P1P4, so P1, P2, P3, P4 are
//! collinear and each Bézier's end tangent lies along the line. This is geometric continuity
//! of the function y(x), not parametric C1 (the tangent *lengths* differ).
//!
//! With non-decreasing control x and y the curve is monotonic, and with P0.x < P5.x it is a
//! function of x. Evaluating it means inverting x(t) for each Bézier: the quadratic
//! a t² + b t + c = 0 is solved with the cancellation-free root t = −2c / (b + √(b² − 4ac))
//! (the textbook (−b + √…)/2a loses t when a → 0, the straight-line case).
//!
//! `CurveControls::eval` is the f64 CPU twin of `glsl/include/s_curve.glsl`. The controls
//! and their validation are the scene's tone block (`scene::tone`).

pub use crate::scene::tone::CurveControls;

impl CurveControls {
    /// The identity curve (every point on the diagonal).
    pub fn identity() -> Self {
        CurveControls { p0: [0.0, 0.0], p1: [0.25, 0.25], p4: [0.75, 0.75], p5: [1.0, 1.0], s2: 0.25, s3: 0.75 }
    }

    /// All six control points, P2 and P3 placed on P1P4.
    pub fn points(&self) -> [[f64; 2]; 6] {
        let on = |s: f64| [self.p1[0] + s * (self.p4[0] - self.p1[0]), self.p1[1] + s * (self.p4[1] - self.p1[1])];
        [self.p0, self.p1, on(self.s2), on(self.s3), self.p4, self.p5]
    }

    /// y(x). Below P0.x the curve holds P0.y, above P5.x it holds P5.y. P2 and P3 are placed
    /// here as weighted means of P1 and P4, not by [`Self::points`] (what the GPU's push
    /// constants are built from), so that the twin does not share that step.
    pub fn eval(&self, x: f64) -> f64 {
        let between = |s: f64| [(1.0 - s) * self.p1[0] + s * self.p4[0], (1.0 - s) * self.p1[1] + s * self.p4[1]];
        let p = [self.p0, self.p1, between(self.s2), between(self.s3), self.p4, self.p5];
        if x <= p[0][0] {
            return p[0][1];
        }
        if x >= p[5][0] {
            return p[5][1];
        }
        if x <= p[2][0] {
            return bezier_y(p[0], p[1], p[2], x);
        }
        if x < p[3][0] {
            let a = (x - p[2][0]) / (p[3][0] - p[2][0]);
            return p[2][1] + a * (p[3][1] - p[2][1]);
        }
        bezier_y(p[3], p[4], p[5], x)
    }

    /// The curve baked at `n` evenly spaced x in [0, 1] (sample i at x = i / (n − 1)).
    pub fn bake_lut(&self, n: usize) -> Vec<f64> {
        assert!(n >= 2, "a curve LUT needs at least 2 entries");
        (0..n).map(|i| self.eval(i as f64 / (n - 1) as f64)).collect()
    }
}

/// y at x on the quadratic Bézier (a, b, c), whose x is non-decreasing in t.
fn bezier_y(a: [f64; 2], b: [f64; 2], c: [f64; 2], x: f64) -> f64 {
    // de Casteljau: convex combinations, so equal control heights give that height exactly.
    let t = bezier_t(a[0], b[0], c[0], x);
    let lerp = |u: f64, v: f64| u + t * (v - u);
    lerp(lerp(a[1], b[1]), lerp(b[1], c[1]))
}

/// The t ∈ [0, 1] with x(t) = x on the quadratic Bézier with control x (x0, x1, x2), by the
/// stable root t = −2c / (b + √(b² − 4ac)).
pub fn bezier_t(x0: f64, x1: f64, x2: f64, x: f64) -> f64 {
    let a = x0 - 2.0 * x1 + x2;
    let b = 2.0 * (x1 - x0);
    let c = x0 - x;
    let disc = (b * b - 4.0 * a * c).max(0.0);
    let den = b + disc.sqrt();
    if den <= 0.0 {
        // x = x0 with a vertical start tangent: the root is t = 0.
        return 0.0;
    }
    (-2.0 * c / den).clamp(0.0, 1.0)
}

/// The textbook root (−b + √(b² − 4ac)) / 2a, kept only so a test can show what it loses.
pub fn bezier_t_textbook(x0: f64, x1: f64, x2: f64, x: f64) -> f64 {
    let a = x0 - 2.0 * x1 + x2;
    let b = 2.0 * (x1 - x0);
    let c = x0 - x;
    if a == 0.0 {
        return -c / b;
    }
    (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a)
}

/// A LUT of `lut.len()` entries (see `bake_lut`) read with linear interpolation, as the GPU's
/// LUT path does.
pub fn lut_eval(lut: &[f64], x: f64) -> f64 {
    let f = x.clamp(0.0, 1.0) * (lut.len() - 1) as f64;
    let i = (f.floor() as usize).min(lut.len() - 2);
    let a = f - i as f64;
    lut[i] + a * (lut[i + 1] - lut[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slope(c: &CurveControls, x: f64, h: f64) -> f64 {
        (c.eval(x + h) - c.eval(x)) / h
    }

    #[test]
    fn the_slope_is_continuous_at_both_joins() {
        let c = CurveControls::default();
        c.validate().unwrap();
        let p = c.points();
        for join in [p[2][0], p[3][0]] {
            let h = 1e-6;
            let left = slope(&c, join - h, h);
            let right = slope(&c, join, h);
            // The finite differences differ by O(h · y''): 1e-4 is far above that and far
            // below the slope change a kink would make (> 0.1 for these points).
            assert!((left - right).abs() < 1e-4, "slope jumps at x = {join}: {left} vs {right}");
            // C0 as well.
            assert!((c.eval(join - 1e-12) - c.eval(join + 1e-12)).abs() < 1e-9);
        }
    }

    #[test]
    fn moving_p2_off_the_line_would_kink_the_curve() {
        // The test above can fail: evaluate the same pieces with P2 lifted off P1P4.
        let c = CurveControls::default();
        let mut p = c.points();
        p[2][1] += 0.05;
        let x = p[2][0];
        let h = 1e-6;
        let left = (bezier_y(p[0], p[1], p[2], x) - bezier_y(p[0], p[1], p[2], x - h)) / h;
        let right = (p[3][1] - p[2][1]) / (p[3][0] - p[2][0]);
        assert!((left - right).abs() > 0.1);
    }

    #[test]
    fn the_curve_is_monotonic_over_a_million_samples() {
        for c in [CurveControls::default(), CurveControls::identity(), steep()] {
            c.validate().unwrap();
            // Monotonic in exact arithmetic; evaluated in f64, t(x) and y(t) may each round by
            // an ulp, so a step may go down by at most a few ulps of y ≤ 1, never more.
            let ulps = 4.0 * f64::EPSILON;
            let mut prev = c.eval(0.0);
            for i in 1..=1_000_000 {
                let y = c.eval(i as f64 / 1e6);
                assert!(y >= prev - ulps, "y decreases by {} at x = {}", prev - y, i as f64 / 1e6);
                prev = y;
            }
            assert_eq!(c.eval(0.0), c.p0[1]);
            assert_eq!(c.eval(1.0), c.p5[1]);
        }
    }

    fn steep() -> CurveControls {
        CurveControls { p0: [0.0, 0.0], p1: [0.05, 0.0], p4: [0.3, 1.0], p5: [1.0, 1.0], s2: 0.0, s3: 1.0 }
    }

    #[test]
    fn the_identity_curve_is_the_identity() {
        let c = CurveControls::identity();
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            assert!((c.eval(x) - x).abs() < 1e-12);
        }
    }

    #[test]
    fn the_stable_root_keeps_t_where_the_textbook_root_loses_it() {
        // A nearly straight Bézier: a ≈ 1e-7. The reference page measured a 0.04 error in t
        // from the textbook root there; the stable root must stay at rounding level.
        let (x0, x1, x2) = (0.0, 0.5, 1.0 + 1e-7);
        let mut worst_stable: f64 = 0.0;
        let mut worst_textbook: f64 = 0.0;
        for i in 1..1000 {
            let t_true = i as f64 / 1000.0;
            let s = 1.0 - t_true;
            let x = 2.0 * s * t_true * x1 + t_true * t_true * x2 + s * s * x0;
            worst_stable = worst_stable.max((bezier_t(x0, x1, x2, x) - t_true).abs());
            worst_textbook = worst_textbook.max((bezier_t_textbook(x0, x1, x2, x) - t_true).abs());
        }
        assert!(worst_stable < 1e-12, "stable root error {worst_stable}");
        assert!(worst_textbook > 1e3 * worst_stable.max(1e-16), "textbook error {worst_textbook}");
    }

    /// The two roots in f32, as the GPU evaluates them.
    fn roots_f32(x0: f32, x1: f32, x2: f32, x: f32) -> (f32, f32) {
        let (a, b, c) = (x0 - 2.0 * x1 + x2, 2.0 * (x1 - x0), x0 - x);
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        (-2.0 * c / (b + disc), (-b + disc) / (2.0 * a))
    }

    #[test]
    fn in_f32_the_textbook_root_errs_by_hundredths_and_the_stable_one_by_ulps() {
        let (x0, x1, x2) = (0.0f32, 0.5f32, 1.0f32 + 1.2e-7);
        let (mut stable, mut textbook) = (0.0f64, 0.0f64);
        for i in 1..1000 {
            let x = i as f32 / 1000.0;
            let t_true = bezier_t(x0 as f64, x1 as f64, x2 as f64, x as f64);
            let (s, t) = roots_f32(x0, x1, x2, x);
            stable = stable.max((s as f64 - t_true).abs());
            textbook = textbook.max((t as f64 - t_true).abs());
        }
        // The stable root: a few f32 ulps of t ≤ 1 (u = 6e-8).
        assert!(stable < 4.0 * f32::EPSILON as f64, "stable f32 root errs by {stable}");
        assert!(textbook > 0.01, "textbook f32 root errs by only {textbook}");
    }

    #[test]
    fn lut_error_falls_with_lut_size_as_h_squared() {
        // Linear interpolation errs by at most h²/8 · max|y''|; the error must fall by about
        // 4× per doubling (the curve has kinks in y'' at the joins, so allow 3×).
        let c = CurveControls::default();
        let err = |n: usize| {
            let lut = c.bake_lut(n);
            (0..=100_000).map(|i| i as f64 / 1e5).map(|x| (lut_eval(&lut, x) - c.eval(x)).abs()).fold(0.0, f64::max)
        };
        let sizes = [64, 128, 256, 512, 1024, 2048, 4096];
        let errors: Vec<f64> = sizes.iter().map(|&n| err(n)).collect();
        for w in errors.windows(2) {
            assert!(w[1] < w[0] / 3.0, "LUT errors {errors:?}");
        }
        assert!(errors[0] < 1e-3, "a 64-entry LUT errs by {}", errors[0]);
    }

    #[test]
    fn bad_controls_are_refused_with_the_rule_broken() {
        let mut c = CurveControls::default();
        c.s2 = 0.9;
        assert!(c.validate().unwrap_err().contains("s2 ≤ s3"));
        let mut c = CurveControls::default();
        c.p4 = [0.1, 0.9];
        assert!(c.validate().unwrap_err().contains("non-decreasing x"));
        let mut c = CurveControls::default();
        c.p1 = [f64::NAN, 0.0];
        assert!(c.validate().is_err());
    }
}
