//! Rotating SH coefficients, and turning a linear-blend-skinning matrix into the rotation to
//! rotate them by. The f64 reference; `glsl/include/sh_rotate.glsl` is its fp32 twin (same
//! algorithms, same constants), checked by `engine/tests/sh_rotate.rs`.
//!
//! **Matrices are column-major**, as glam (`Mat3::to_cols_array_2d`) and GLSL (`m[c][r]`):
//! `m[c]` is column c, `m[c][r]` the entry in row r, and a direction v is mapped to
//! `(m·v)[r] = Σ_c m[c][r]·v[c]`.
//!
//! **Semantics of a rotation:** if g(ω) = f(Rᵀω), i.e. g is f carried along by R, then the
//! coefficients of g are `ShRotation::new(order, R).apply(coefficients of f)`. For skinned PRT,
//! a transfer vector defined in the bind pose is carried to the posed vertex by the skinning
//! rotation R this way.
//!
//! The SH matrix is built by the Ivanic–Ruedenberg recursion (J. Ivanic, K. Ruedenberg,
//! "Rotation matrices for real spherical harmonics. Direct determination by recursion",
//! J. Phys. Chem. 100, 1996, with the additions and corrections of J. Phys. Chem. A 102, 1998,
//! and the V(m < 0) erratum noted in google/spherical-harmonics): polynomial in R, so it has no
//! gimbal branch (reference/techniques.md §A "Rotation") and it can be rebuilt every frame from
//! an orthonormalised 3×3 instead of composing SH matrices, which drifts (§C "SH rotation").
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A 3×3 matrix, column-major (see the module doc).
pub type Mat3 = [[f64; 3]; 3];

/// The floating-point types the algorithms run in: f64 for the reference, f32 to reproduce the
/// GPU's arithmetic on the CPU (the drift and rebuild tests).
pub trait Real: Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    fn of(x: f64) -> Self;
    fn to_f64(self) -> f64;
    fn sqrt(self) -> Self;
    fn is_nan(self) -> bool;
}

impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
}

// ---------------------------------------------------------------------------------------------
// Orthonormalising a blended matrix.
// ---------------------------------------------------------------------------------------------

/// Scaled Newton steps of the polar iteration that `orthonormalize` (and the GLSL twin) takes,
/// always: no early exit, so the shader has no data-dependent loop. Six suffice to machine
/// precision for every matrix the degeneracy guard lets through: with Higham's scaling the
/// worst case over condition numbers up to 10⁷ is 7e-5 after four steps, 7e-10 after five and
/// rounding after six (checked in `polar_iteration_converges_in_the_fixed_step_count`).
pub const POLAR_ITERATIONS: usize = 6;

/// The blend counts as degenerate, and Gram–Schmidt replaces the polar iteration, when
/// det(M) ≤ `DEGENERATE_DET`·(‖M‖_F/√3)³. That ratio is 1 for any scaled rotation and does not
/// depend on the scale; it is ≤ 0 for a reflection, which has no nearest *proper* rotation by
/// the polar factor. 1e-4 keeps the fp32 twin meaningful: for singular values (1, 1/κ, 1/κ) it
/// admits κ up to ≈ 230, where the polar factor's sensitivity (≈ κ·ε_f32 ≈ 1.4e-5) is still
/// within the GPU test's tolerance of the f64 answer.
pub const DEGENERATE_DET: f64 = 1e-4;

/// Gram–Schmidt treats a column residual as zero below this fraction of the first column's
/// squared length (a 1e-4 relative length: above it, f32 rounding moves the direction by less
/// than 1e-3).
const PARALLEL_FRACTION: f64 = 1e-8;

/// Below this squared Frobenius norm the matrix is taken as zero (the identity is returned).
const ZERO_NORM2: f64 = 1e-30;

/// The rotation nearest a blended (linear-blend-skinning) 3×3 matrix `m` (column-major): the
/// orthogonal factor Q of the polar decomposition M = Q·H (H symmetric positive definite), which
/// minimises ‖M − Q‖_F over rotations when det M > 0. Computed by Newton's iteration
/// Q ← ½(γQ + γ⁻¹Q⁻ᵀ) with Higham's Frobenius scaling γ = (‖Q⁻¹‖_F/‖Q‖_F)^½ (N. J. Higham,
/// "Computing the polar decomposition — with applications", SIAM J. Sci. Stat. Comput. 7, 1986),
/// `POLAR_ITERATIONS` steps. A degenerate blend (see `DEGENERATE_DET`: singular, reflected,
/// NaN) falls back to Gram–Schmidt from the longest column, which always returns a proper
/// rotation (det +1); the zero matrix gives the identity.
///
/// This is exactly the algorithm of `orthonormalize_blend` in `glsl/include/sh_rotate.glsl`.
pub fn orthonormalize(m: Mat3) -> Mat3 {
    orthonormalize_in(m)
}

/// `orthonormalize` in f32 arithmetic: the GPU's computation, on the CPU.
pub fn orthonormalize_f32(m: [[f32; 3]; 3]) -> [[f32; 3]; 3] {
    orthonormalize_in(m)
}

/// `orthonormalize` in any `Real`.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)` sends NaN to the fallback too.
pub fn orthonormalize_in<T: Real>(m: [[T; 3]; 3]) -> [[T; 3]; 3] {
    let norm2 = frobenius2(&m);
    // ‖M‖_F/√3 is the scale of a scaled rotation; its cube is what det M would be.
    let scale = (norm2 / T::of(3.0)).sqrt();
    let threshold = T::of(DEGENERATE_DET) * scale * scale * scale;
    // Written as a negated `>` so that NaN takes the fallback.
    if !(norm2 > T::of(ZERO_NORM2)) || !(det(&m) > threshold) {
        return gram_schmidt(m);
    }
    let mut q = m;
    for _ in 0..POLAR_ITERATIONS {
        q = polar_step(q);
    }
    q
}

/// One scaled Newton step Q ← ½(γQ + γ⁻¹Q⁻ᵀ). Q⁻ᵀ = cof(Q)/det Q, and the columns of the
/// cofactor matrix are the cross products of Q's columns (q₁×q₂, q₂×q₀, q₀×q₁).
fn polar_step<T: Real>(q: [[T; 3]; 3]) -> [[T; 3]; 3] {
    let cof = [cross(q[1], q[2]), cross(q[2], q[0]), cross(q[0], q[1])];
    let d = dot(q[0], cof[0]);
    let inv_t = cof.map(|c| c.map(|x| x / d));
    let gamma = (frobenius2(&inv_t) / frobenius2(&q)).sqrt().sqrt();
    let half = T::of(0.5);
    std::array::from_fn(|c| std::array::from_fn(|r| half * (gamma * q[c][r] + inv_t[c][r] / gamma)))
}

/// The fallback for degenerate blends: Gram–Schmidt from the longest column, then the other
/// column with the longer residual, completed by a cross product placed so that the result is
/// right-handed (det +1). A second column parallel to the first is replaced by a fixed
/// perpendicular, and the zero (or NaN) matrix gives the identity.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)` treats NaN as zero length.
pub fn gram_schmidt<T: Real>(m: [[T; 3]; 3]) -> [[T; 3]; 3] {
    let zero = T::of(0.0);
    let identity = std::array::from_fn(|c| std::array::from_fn(|r| if c == r { T::of(1.0) } else { zero }));
    let lengths2 = m.map(|c| dot(c, c));
    let i = argmax(&lengths2);
    if !(lengths2[i] > T::of(ZERO_NORM2)) {
        return identity;
    }
    let a = scale3(m[i], T::of(1.0) / lengths2[i].sqrt());
    let (j0, j1) = ((i + 1) % 3, (i + 2) % 3);
    let residual = |c: [T; 3]| sub3(c, scale3(a, dot(a, c)));
    let (r0, r1) = (residual(m[j0]), residual(m[j1]));
    // j is the column whose residual is longer; k the one left.
    let (j, k, rj) = if dot(r1, r1) > dot(r0, r0) { (j1, j0, r1) } else { (j0, j1, r0) };
    let rj2 = dot(rj, rj);
    let b = if rj2 > T::of(PARALLEL_FRACTION) * lengths2[i] { scale3(rj, T::of(1.0) / rj2.sqrt()) } else { any_perpendicular(a) };
    // (i, j, k) cyclic ⇔ j = i + 1 (mod 3): then column k = a × b; otherwise b × a.
    let c = if j == (i + 1) % 3 { cross(a, b) } else { cross(b, a) };
    let mut out = identity;
    out[i] = a;
    out[j] = b;
    out[k] = c;
    out
}

/// A unit vector perpendicular to unit `a`: a crossed with the axis of a's smallest component.
fn any_perpendicular<T: Real>(a: [T; 3]) -> [T; 3] {
    let abs = a.map(|x| if x < T::of(0.0) { -x } else { x });
    let axis = if abs[0] <= abs[1] && abs[0] <= abs[2] { 0 } else if abs[1] <= abs[2] { 1 } else { 2 };
    let mut e = [T::of(0.0); 3];
    e[axis] = T::of(1.0);
    let p = cross(a, e);
    scale3(p, T::of(1.0) / dot(p, p).sqrt())
}

/// The index of the largest entry; NaN entries never win.
fn argmax<T: Real>(v: &[T; 3]) -> usize {
    let mut best = 0;
    for k in 1..3 {
        if v[k] > v[best] || v[best].is_nan() {
            best = k;
        }
    }
    best
}

fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn scale3<T: Real>(a: [T; 3], s: T) -> [T; 3] {
    a.map(|x| x * s)
}

fn sub3<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn frobenius2<T: Real>(m: &[[T; 3]; 3]) -> T {
    dot(m[0], m[0]) + dot(m[1], m[1]) + dot(m[2], m[2])
}

/// det M = m₀ · (m₁ × m₂) (columns).
pub fn det<T: Real>(m: &[[T; 3]; 3]) -> T {
    dot(m[0], cross(m[1], m[2]))
}

// ---------------------------------------------------------------------------------------------
// The SH rotation matrix.
// ---------------------------------------------------------------------------------------------

/// The block-diagonal SH rotation of bands 0..order−1. Band l's block is (2l+1)×(2l+1),
/// row-major, rows the output m and columns the input m' (both −l..l): the new coefficient
/// c'_{l,m} = Σ_{m'} block_l[m][m']·c_{l,m'}.
#[derive(Clone, Debug, PartialEq)]
pub struct ShRotation<T = f64> {
    pub order: usize,
    pub bands: Vec<Vec<T>>,
}

/// The SH rotation for `r` (a rotation, column-major) in f64.
pub fn sh_rotation(order: usize, r: Mat3) -> ShRotation<f64> {
    ShRotation::new(order, r)
}

/// The coefficients of g(ω) = f(Rᵀω), given those of f (`order²` RGB triples).
pub fn rotate_coeffs(order: usize, r: Mat3, coeffs: &[[f64; 3]]) -> Vec<[f64; 3]> {
    sh_rotation(order, r).apply_rgb(coeffs)
}

impl<T: Real> ShRotation<T> {
    /// Builds bands 0..order−1 (order ≤ 4) from the rotation `r`. `r` must be orthonormal:
    /// the recursion is a polynomial in its entries, so a non-rotation (a raw skinning blend)
    /// gives a matrix that is not orthogonal and changes the coefficients' norm.
    pub fn new(order: usize, r: [[T; 3]; 3]) -> Self {
        assert!((1..=super::basis::MAX_ORDER).contains(&order), "SH order {order} outside 1..=4");
        let mut bands = vec![vec![T::of(1.0)]];
        if order > 1 {
            bands.push(band1(&r));
        }
        for l in 2..order {
            let next = band_from(l as i32, &bands[1], &bands[l - 1]);
            bands.push(next);
        }
        ShRotation { order, bands }
    }

    /// Entry (m, m') of band l's block.
    pub fn at(&self, l: usize, m: i32, n: i32) -> T {
        at(&self.bands[l], l as i32, m, n)
    }

    /// The rotated coefficients (`order²` of them; one channel).
    pub fn apply(&self, c: &[T]) -> Vec<T> {
        assert_eq!(c.len(), self.order * self.order, "coefficient count");
        let mut out = Vec::with_capacity(c.len());
        for (l, block) in self.bands.iter().enumerate() {
            let w = 2 * l + 1;
            let band = &c[l * l..l * l + w];
            for row in block.chunks_exact(w) {
                out.push(row.iter().zip(band).fold(T::of(0.0), |s, (a, b)| s + *a * *b));
            }
        }
        out
    }

    /// The rotated coefficients, per channel.
    pub fn apply_rgb(&self, c: &[[T; 3]]) -> Vec<[T; 3]> {
        let channel = |k: usize| self.apply(&c.iter().map(|v| v[k]).collect::<Vec<_>>());
        let (r, g, b) = (channel(0), channel(1), channel(2));
        (0..c.len()).map(|i| [r[i], g[i], b[i]]).collect()
    }

    /// The whole `order² × order²` matrix, row-major (zeros off the blocks).
    pub fn dense(&self) -> Vec<T> {
        let n = self.order * self.order;
        let mut out = vec![T::of(0.0); n * n];
        for (l, block) in self.bands.iter().enumerate() {
            let w = 2 * l + 1;
            for (k, v) in block.iter().enumerate() {
                out[(l * l + k / w) * n + l * l + k % w] = *v;
            }
        }
        out
    }

    /// `self · other` (apply `other` first), block by block, in T's arithmetic.
    pub fn compose(&self, other: &Self) -> Self {
        assert_eq!(self.order, other.order);
        let bands = self
            .bands
            .iter()
            .zip(&other.bands)
            .enumerate()
            .map(|(l, (a, b))| {
                let w = 2 * l + 1;
                (0..w * w).map(|k| (0..w).fold(T::of(0.0), |s, j| s + a[k / w * w + j] * b[j * w + k % w])).collect()
            })
            .collect();
        ShRotation { order: self.order, bands }
    }

    /// max |MᵀM − I| over all entries, evaluated in f64 (block by block; off-block entries of
    /// MᵀM are exactly 0).
    pub fn orthogonality_error(&self) -> f64 {
        let mut worst = 0.0f64;
        for (l, block) in self.bands.iter().enumerate() {
            let w = 2 * l + 1;
            for i in 0..w {
                for j in 0..w {
                    let s: f64 = (0..w).map(|k| block[k * w + i].to_f64() * block[k * w + j].to_f64()).sum();
                    worst = worst.max((s - if i == j { 1.0 } else { 0.0 }).abs());
                }
            }
        }
        worst
    }
}

/// Entry (m, n) of a band-l block stored row-major.
fn at<T: Real>(block: &[T], l: i32, m: i32, n: i32) -> T {
    block[((m + l) * (2 * l + 1) + n + l) as usize]
}

/// Band 1: with DirectXSH's basis K·(−y, z, −x) for m = −1, 0, 1, the coefficients transform
/// as c' = P R Pᵀ c, where P has rows (−e_y, e_z, −e_x); so entry (m, m') is
/// s_m·s_m'·R[axis(m)][axis(m')] with axis = (y, z, x) and s = (−, +, −).
fn band1<T: Real>(r: &[[T; 3]; 3]) -> Vec<T> {
    const AXIS: [usize; 3] = [1, 2, 0];
    const SIGN: [f64; 3] = [-1.0, 1.0, -1.0];
    (0..9)
        .map(|k| {
            let (i, j) = (k / 3, k % 3);
            // R[row a][column b] is r[b][a] (column-major).
            T::of(SIGN[i] * SIGN[j]) * r[AXIS[j]][AXIS[i]]
        })
        .collect()
}

/// Band l ≥ 2 from band 1 and band l−1.
///
/// Ivanic & Ruedenberg derive the recursion for real harmonics without the Condon–Shortley
/// phase. This basis differs from theirs by s_m = (−1)^m on every (l, m); the recursion couples
/// R^{l−1}_{a,b} with R^1_{i,j} where m = i + a and m' = j + b up to sign reflections, and
/// (−1)^m is multiplicative and even in m, so D' = S D S satisfies the same recursion: it holds
/// unchanged once band 1 is written in this basis (`band1`).
fn band_from<T: Real>(l: i32, r1: &[T], prev: &[T]) -> Vec<T> {
    let w = 2 * l + 1;
    (0..w * w).map(|k| element(l, k / w - l, k % w - l, r1, prev)).collect()
}

/// R^l_{m,n} = u·U + v·V + w·W (Ivanic & Ruedenberg 1996, Table 2, with the 1998 correction).
/// u = 0 when |m| = l and w = 0 when m = 0 or |m| ≥ l − 1; those terms are skipped (by the
/// integer conditions, as in the shader), since their P would index outside band l−1.
fn element<T: Real>(l: i32, m: i32, n: i32, r1: &[T], prev: &[T]) -> T {
    let [u, v, w] = uvw(l, m, n);
    let p = |i: i32, a: i32, b: i32| p_term(i, l, a, b, r1, prev);
    let mut out = T::of(0.0);
    if m.abs() < l {
        out = out + T::of(u) * p(0, m, n);
    }
    // v ≠ 0 for every (m, n) once l ≥ 2.
    let big_v = if m == 0 {
        p(1, 1, n) + p(-1, -1, n)
    } else if m > 0 {
        let d = if m == 1 { 1.0 } else { 0.0 };
        p(1, m - 1, n) * T::of((1.0 + d).sqrt()) - p(-1, 1 - m, n) * T::of(1.0 - d)
    } else {
        // The erratum google/spherical-harmonics documents in `V`: the published weights of
        // this case are misprinted; (1 − δ) on the first term and √(1 + δ) on the second is
        // the form that mirrors m > 0 (and the only one the evaluation test passes with).
        let d = if m == -1 { 1.0 } else { 0.0 };
        p(1, m + 1, n) * T::of(1.0 - d) + p(-1, -m - 1, n) * T::of((1.0 + d).sqrt())
    };
    out = out + T::of(v) * big_v;
    if m != 0 && m.abs() < l - 1 {
        let big_w = if m > 0 { p(1, m + 1, n) + p(-1, -m - 1, n) } else { p(1, m - 1, n) - p(-1, 1 - m, n) };
        out = out + T::of(w) * big_w;
    }
    out
}

/// The recursion's coefficients u, v, w for (l, m, n).
fn uvw(l: i32, m: i32, n: i32) -> [f64; 3] {
    let d = if m == 0 { 1.0 } else { 0.0 };
    let denom = if n.abs() == l { (2 * l * (2 * l - 1)) as f64 } else { ((l + n) * (l - n)) as f64 };
    let am = m.abs();
    let u = (((l + m) * (l - m)) as f64 / denom).sqrt();
    let v = 0.5 * ((1.0 + d) * ((l + am - 1) * (l + am)) as f64 / denom).sqrt() * (1.0 - 2.0 * d);
    let w = -0.5 * (((l - am - 1) * (l - am)) as f64 / denom).sqrt() * (1.0 - d);
    [u, v, w]
}

/// The recursion's P(i, l, a, b): band 1's row i against band l−1's row a, at column b, with
/// the two edge columns b = ±l mixing band l−1's edge columns ±(l−1).
fn p_term<T: Real>(i: i32, l: i32, a: i32, b: i32, r1: &[T], prev: &[T]) -> T {
    let one = |m: i32, n: i32| at(r1, 1, m, n);
    let last = |m: i32, n: i32| at(prev, l - 1, m, n);
    if b == l {
        one(i, 1) * last(a, l - 1) - one(i, -1) * last(a, 1 - l)
    } else if b == -l {
        one(i, 1) * last(a, 1 - l) + one(i, -1) * last(a, l - 1)
    } else {
        one(i, 0) * last(a, b)
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers for building rotations (tests, twins).
// ---------------------------------------------------------------------------------------------

/// The rotation by `angle` radians about unit `axis` (Rodrigues), column-major.
pub fn axis_angle(axis: [f64; 3], angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    // Row-major entries R[r][c], then transposed into columns.
    let rows = [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ];
    std::array::from_fn(|col| std::array::from_fn(|row| rows[row][col]))
}

/// m · v for a column-major m.
pub fn mul_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[0][r] * v[0] + m[1][r] * v[1] + m[2][r] * v[2])
}

/// Mᵀ (column-major in, column-major out).
pub fn transpose(m: &Mat3) -> Mat3 {
    std::array::from_fn(|c| std::array::from_fn(|r| m[r][c]))
}

#[cfg(test)]
mod tests;
