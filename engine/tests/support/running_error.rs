//! Running error bounds of the shaders' f32 arithmetic (shared by the SH rotation tests,
//! `prt_transfer.rs` and `sh_rotate.rs`, through `#[path]`): `Track` carries a value, a bound
//! on the rounding error its f32 evaluation has accumulated, and its derivative with respect to
//! a rotation's entries; `rotate.rs`'s algorithms run on it unchanged.
#![allow(dead_code)]
use whiteout_engine::sh::rotate::{det, orthonormalize, Mat3, Real, ShRotation, DEGENERATE_DET, POLAR_ITERATIONS};

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

// ---------------------------------------------------------------------------------------------
// Error bounds of the shader's f32 arithmetic, derived per case.
//
// The model is the Vulkan precision table for 32-bit floats ("Precision and Operation of SPIR-V
// Instructions"): +, − and × correctly rounded, so each adds at most u = 2^-24 of its result (a
// fused multiply–add rounds once, which the same bound covers); ÷ within 2.5 ULP and sqrt, which
// is inherited from 1/inversesqrt (2 ULP, then a division), within 2 + 2.5 ULP. One ULP of a
// result x is at most 2u·|x|.
// ---------------------------------------------------------------------------------------------

/// f32 unit roundoff.
pub const U: f64 = 1.0 / 16_777_216.0;
/// Relative error of an f32 division: 2.5 ULP.
pub const DIV: f64 = 2.5 * 2.0 * U;
/// Relative error of an f32 sqrt: 1/inversesqrt, 2 ULP then a 2.5 ULP division.
pub const SQRT: f64 = (2.0 + 2.5) * 2.0 * U;
/// Relative error of a constant the shader computes as sqrt(a/b) of small integers (the
/// recursion's u, v, w and √(1 + δ)): half the division's error, then the sqrt's.
pub const CONST: f64 = DIV / 2.0 + SQRT;

/// γ_n = n·u/(1 − n·u) (Higham, Accuracy and Stability, §3.1): the relative error bound of n
/// rounded operations in a row.
pub fn gamma(n: usize) -> f64 {
    n as f64 * U / (1.0 - n as f64 * U)
}

/// An f64 value with what its f32 evaluation on the GPU carries: `e`, a running bound on the
/// rounding error that evaluation has accumulated (Wilkinson's running error analysis: each
/// operation adds its own rounding, u times its result, to the errors of its operands as they
/// propagate through it), and `d`, the derivative of the value with respect to the 9 entries
/// of the rotation it was built from (forward mode), which turns an error in that rotation into
/// an error in the value (to first order; see `Source`). `rotate.rs`'s algorithms are generic
/// over `Real`, so they run on this type unchanged: the bound follows the shader step for step.
#[derive(Clone, Copy, Debug)]
pub struct Track {
    pub v: f64,
    pub e: f64,
    pub d: [f64; 9],
}

impl Track {
    pub fn exact(v: f64) -> Self {
        Track { v, e: 0.0, d: [0.0; 9] }
    }

    /// Exact and a power of two (or 0): multiplying by it does not round.
    pub fn exact_power_of_two(&self) -> bool {
        self.e == 0.0 && (self.v == 0.0 || self.v.abs().log2().fract() == 0.0)
    }

    /// The derivative with respect to the rotation's entries, as a matrix (column-major).
    pub fn gradient(&self) -> Mat3 {
        std::array::from_fn(|c| std::array::from_fn(|r| self.d[3 * c + r]))
    }

    pub fn rounded(v: f64, propagated: f64, rel: f64, d: [f64; 9]) -> Self {
        Track { v, e: propagated + rel * (v.abs() + propagated), d }
    }
}

impl PartialEq for Track {
    fn eq(&self, o: &Self) -> bool {
        self.v == o.v
    }
}

impl PartialOrd for Track {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        self.v.partial_cmp(&o.v)
    }
}

impl std::ops::Add for Track {
    type Output = Track;
    fn add(self, o: Track) -> Track {
        let d = std::array::from_fn(|k| self.d[k] + o.d[k]);
        // Adding an exact zero does not round.
        let rel = if (self.v == 0.0 && self.e == 0.0) || (o.v == 0.0 && o.e == 0.0) { 0.0 } else { U };
        Track::rounded(self.v + o.v, self.e + o.e, rel, d)
    }
}

impl std::ops::Sub for Track {
    type Output = Track;
    fn sub(self, o: Track) -> Track {
        self + -o
    }
}

impl std::ops::Neg for Track {
    type Output = Track;
    fn neg(self) -> Track {
        Track { v: -self.v, e: self.e, d: self.d.map(|x| -x) }
    }
}

impl std::ops::Mul for Track {
    type Output = Track;
    fn mul(self, o: Track) -> Track {
        let d = std::array::from_fn(|k| self.d[k] * o.v + o.d[k] * self.v);
        let propagated = self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e;
        let rel = if self.exact_power_of_two() || o.exact_power_of_two() { 0.0 } else { U };
        Track::rounded(self.v * o.v, propagated, rel, d)
    }
}

impl std::ops::Div for Track {
    type Output = Track;
    fn div(self, o: Track) -> Track {
        let v = self.v / o.v;
        let d = std::array::from_fn(|k| (self.d[k] - v * o.d[k]) / o.v);
        assert!(o.v.abs() > o.e, "division by a value whose error bound reaches 0");
        Track::rounded(v, (self.e + v.abs() * o.e) / (o.v.abs() - o.e), DIV, d)
    }
}

impl Real for Track {
    /// A constant: exact when it is 0, ±½ or ±1 (the shader's literal signs and halves, and
    /// where the recursion's u, v, w and √(1 + δ) come to sqrt(1): taken as exact, which the
    /// table alone does not promise), else carrying the error of the sqrt(a/b) that computes it
    /// on the GPU.
    fn of(x: f64) -> Self {
        let e = if x == 0.0 || x.abs() == 0.5 || x.abs() == 1.0 { 0.0 } else { CONST * x.abs() };
        Track { v: x, e, d: [0.0; 9] }
    }
    fn to_f64(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let v = self.v.max(0.0).sqrt();
        // |√x̂ − √x| = |x̂ − x|/(√x̂ + √x).
        let propagated = if v > 0.0 { self.e / (v + (self.v - self.e).max(0.0).sqrt()) } else { self.e.sqrt() };
        let d = self.d.map(|x| if v > 0.0 { x / (2.0 * v) } else { 0.0 });
        Track::rounded(v, propagated, SQRT, d)
    }
    fn is_nan(self) -> bool {
        self.v.is_nan()
    }
}

pub fn frobenius2(m: &Mat3) -> f64 {
    dot(m[0], m[0]) + dot(m[1], m[1]) + dot(m[2], m[2])
}

/// a·b, column-major.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|col| std::array::from_fn(|row| (0..3).map(|k| a[k][row] * b[col][k]).sum()))
}

pub fn mat_t(m: &Mat3) -> Mat3 {
    std::array::from_fn(|c| std::array::from_fn(|r| m[r][c]))
}

/// Σ a∘b: the derivative along `b` of a value whose gradient is `a`.
pub fn inner(a: &Mat3, b: &Mat3) -> f64 {
    (0..9).map(|k| a[k / 3][k % 3] * b[k / 3][k % 3]).sum()
}

/// The matrix with a 1 at column c, row r.
pub fn unit(c: usize, r: usize) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    m[c][r] = 1.0;
    m
}

/// |a_y·b_z| + |a_z·b_y| and so on: the magnitudes of the products in a × b.
pub fn cross_abs(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [(a[1] * b[2]).abs() + (a[2] * b[1]).abs(), (a[2] * b[0]).abs() + (a[0] * b[2]).abs(), (a[0] * b[1]).abs() + (a[1] * b[0]).abs()]
}

/// Whether `orthonormalize` takes the polar iteration for `m` (not Gram–Schmidt).
pub fn takes_polar(m: &Mat3) -> bool {
    let norm2 = frobenius2(m);
    norm2 > 0.0 && det(m) > DEGENERATE_DET * (norm2 / 3.0).sqrt().powi(3)
}

/// One elementary rounding error of the shader's f32 rotation, to first order: it moves the
/// rotation by δ·`dir` for some |δ| ≤ `bound`. The rotation's error is the sum over sources, so
/// a value with gradient G (with respect to the rotation's entries) moves by at most
/// Σ |⟨G, dir⟩|·bound: the exact worst case of a linear function over the sources' box.
pub struct Source {
    pub dir: Mat3,
    pub bound: f64,
}

pub fn worst_case(sources: &[Source], gradient: &Mat3) -> f64 {
    sources.iter().map(|s| inner(gradient, &s.dir).abs() * s.bound).sum()
}

/// The derivative of the polar factor U of X = U·H along E: U·Ω, Ω = [ω]× skew. From
/// UᵀdX = ΩH + dH (dH symmetric), the skew part gives ΩH + HΩ = UᵀE − EᵀU, and for symmetric
/// H, [ω]×H + H[ω]× = [((tr H)·I − H)·ω]×, whose matrix has eigenvalues sᵢ + sⱼ > 0.
pub fn polar_derivative(u: &Mat3, x: &Mat3, e: &Mat3) -> Mat3 {
    let h = mat_mul(&mat_t(u), x);
    let tr = h[0][0] + h[1][1] + h[2][2];
    // (tr H)·I − H, symmetrised (H is symmetric up to rounding).
    let a: Mat3 = std::array::from_fn(|c| std::array::from_fn(|r| if c == r { tr } else { 0.0 } - 0.5 * (h[c][r] + h[r][c])));
    let k = mat_mul(&mat_t(u), e);
    // vee(K − Kᵀ): the (2,1), (0,2), (1,0) entries (row, column) of the skew matrix.
    let s = [k[1][2] - k[2][1], k[2][0] - k[0][2], k[0][1] - k[1][0]];
    // ω = A⁻¹·s by Cramer's rule (A is column-major; its columns are a[0..3]).
    let d = det(&a);
    let omega = [det(&[s, a[1], a[2]]) / d, det(&[a[0], s, a[2]]) / d, det(&[a[0], a[1], s]) / d];
    let skew: Mat3 = [[0.0, omega[2], -omega[1]], [-omega[2], 0.0, omega[0]], [omega[1], -omega[0], 0.0]];
    mat_mul(u, &skew)
}

/// The rounding of the shader's f32 polar iteration (6 scaled Newton steps from M), as sources
/// on the result. Step j's output X_j carries an entrywise error E_j; to first order it moves
/// the result by the polar factor's derivative at X_j along E_j (the remaining steps converge to
/// the polar factor of X_j + E_j as they would to that of X_j), and the last step's by E_6
/// itself. Neither the rounding of det Q nor that of the scale γ counts: either makes the step
/// ½(γ′Q + Q⁻ᵀ/γ′) up to a scalar factor, for some other γ′ > 0, which has the same polar
/// factor. What does count, per entry of one step Q ← ½(γQ + cof(Q)/(det Q·γ)): the cofactor's
/// two products and difference (γ₂ of their magnitudes), the two divisions (DIV each), γ·q
/// and the sum (u each); ½ is exact. The iterates are the twin's f64 ones (first order),
/// replayed exactly as `rotate.rs` steps (asserted).
pub fn polar_sources(m: &Mat3) -> Vec<Source> {
    let u = orthonormalize(*m);
    let mut q = *m;
    let mut sources = Vec::new();
    for step in 0..POLAR_ITERATIONS {
        let cof = [cross(q[1], q[2]), cross(q[2], q[0]), cross(q[0], q[1])];
        let cof_abs = [cross_abs(q[1], q[2]), cross_abs(q[2], q[0]), cross_abs(q[0], q[1])];
        let d = dot(q[0], cof[0]);
        let inv_t = cof.map(|c| c.map(|x| x / d));
        let g = (frobenius2(&inv_t) / frobenius2(&q)).sqrt().sqrt();
        let next: Mat3 = std::array::from_fn(|c| std::array::from_fn(|r| 0.5 * (g * q[c][r] + inv_t[c][r] / g)));
        for c in 0..3 {
            for r in 0..3 {
                let inv = gamma(2) * cof_abs[c][r] / d.abs() + 2.0 * DIV * inv_t[c][r].abs();
                let bound = 0.5 * (U * (g * q[c][r]).abs() + inv / g) + U * next[c][r].abs();
                let dir = if step + 1 == POLAR_ITERATIONS { unit(c, r) } else { polar_derivative(&u, &next, &unit(c, r)) };
                sources.push(Source { dir, bound });
            }
        }
        q = next;
    }
    assert_eq!(q, u, "the replayed iteration is not rotate.rs's");
    sources
}

/// D(r)·c for one channel (bands 0..order−1) as the shader computes it, evaluated on `Track`:
/// per coefficient its f64 value, the running bound on the f32 rounding of the recursion and
/// the products, and its gradient with respect to r's entries.
pub fn rotation_bounds(order: usize, r: &Mat3, c: &[f64]) -> Vec<Track> {
    let rt: [[Track; 3]; 3] = std::array::from_fn(|col| {
        std::array::from_fn(|row| {
            let mut d = [0.0; 9];
            d[3 * col + row] = 1.0;
            Track { v: r[col][row], e: 0.0, d }
        })
    });
    ShRotation::<Track>::new(order, rt).apply(&c.iter().map(|&x| Track::exact(x)).collect::<Vec<_>>())
}
