//! The basis functions to l = 3 and their evaluation (DirectXMath `sh_eval_basis_3`), with the
//! closed-form normalisations they come from.

/// The highest order (number of bands) the engine evaluates: 4 bands, 16 coefficients.
pub const MAX_ORDER: usize = 4;

/// Number of coefficients of an order (`order²`).
pub const fn coefficient_count(order: usize) -> usize {
    order * order
}

/// Index of (l, m), |m| ≤ l.
pub fn index(l: usize, m: i32) -> usize {
    ((l * (l + 1)) as i64 + m as i64) as usize
}

/// The band l of coefficient i.
pub fn band_of(i: usize) -> usize {
    (i as f64).sqrt() as usize
}

/// Y00 and the per-band constants of DirectXSH, to f64 precision (reference/techniques.md §A).
pub const Y00: f64 = 0.282_094_791_773_878_143;
pub const K1: f64 = 0.488_602_511_902_919_922;
pub const K2_XY: f64 = 1.092_548_430_592_079_07;
pub const K2_Z: f64 = 0.315_391_565_252_520_006;
pub const K2_XX: f64 = 0.546_274_215_296_039_535;
pub const K3_3: f64 = 0.590_043_589_926_643_51;
pub const K3_XYZ: f64 = 2.890_611_442_640_554_06;
pub const K3_1: f64 = 0.457_045_799_464_465_736;
pub const K3_0: f64 = 0.373_176_332_590_115_391;
pub const K3_2: f64 = 1.445_305_721_320_277_03;

/// The first `order²` basis functions at unit direction `d` (order ≤ 4). Odd m > 0 and odd
/// m < 0 carry the Condon–Shortley sign, as in DirectXSH.
pub fn eval_basis(order: usize, d: [f64; 3]) -> Vec<f64> {
    assert!(order <= MAX_ORDER, "SH order {order} > {MAX_ORDER}");
    let [x, y, z] = d;
    let all = [
        Y00,
        -K1 * y,
        K1 * z,
        -K1 * x,
        K2_XY * x * y,
        -K2_XY * y * z,
        K2_Z * (3.0 * z * z - 1.0),
        -K2_XY * x * z,
        K2_XX * (x * x - y * y),
        -K3_3 * y * (3.0 * x * x - y * y),
        K3_XYZ * x * y * z,
        -K3_1 * y * (5.0 * z * z - 1.0),
        K3_0 * z * (5.0 * z * z - 3.0),
        -K3_1 * x * (5.0 * z * z - 1.0),
        K3_2 * z * (x * x - y * y),
        -K3_3 * x * (x * x - 3.0 * y * y),
    ];
    all[..coefficient_count(order)].to_vec()
}

/// Σ c_i Y_i(d), per channel.
pub fn eval_rgb(coeffs: &[[f64; 3]], d: [f64; 3]) -> [f64; 3] {
    let order = (coeffs.len() as f64).sqrt() as usize;
    let y = eval_basis(order, d);
    let mut out = [0.0; 3];
    for (c, yi) in coeffs.iter().zip(&y) {
        for k in 0..3 {
            out[k] += c[k] * yi;
        }
    }
    out
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n; Numerical Recipes `gauleg`).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre_and_derivative(n, x);
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre_and_derivative(n, x);
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
pub fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// Legendre polynomial P_l(x).
pub fn legendre(l: usize, x: f64) -> f64 {
    match l {
        0 => 1.0,
        1 => x,
        _ => legendre_and_derivative(l, x).0,
    }
}

/// A product quadrature on the sphere, exact for polynomials of degree < min(2·n_z, n_phi):
/// Gauss–Legendre in z = cosθ, uniform in φ. Returns (direction, weight) pairs.
pub fn sphere_quadrature(n_z: usize, n_phi: usize) -> Vec<([f64; 3], f64)> {
    let mut out = Vec::with_capacity(n_z * n_phi);
    for (z, w) in gauss_legendre(n_z) {
        let r = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..n_phi {
            let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n_phi as f64;
            out.push(([r * phi.cos(), r * phi.sin(), z], w * 2.0 * std::f64::consts::PI / n_phi as f64));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn factorial(n: usize) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    /// K_lm = √((2l+1)/(4π)·(l−|m|)!/(l+|m|)!), times √2 for m ≠ 0 (real basis).
    fn k_lm(l: usize, m: usize) -> f64 {
        let k = ((2 * l + 1) as f64 / (4.0 * PI) * factorial(l - m) / factorial(l + m)).sqrt();
        if m == 0 { k } else { k * 2f64.sqrt() }
    }

    #[test]
    fn basis_constants_match_their_closed_forms() {
        // Each table constant = K_lm × the leading coefficient of its associated Legendre
        // polynomial factor (P_l^m written in x, y, z).
        let cases = [
            (Y00, k_lm(0, 0)),                // P_0 = 1
            (K1, k_lm(1, 0)),                 // P_1 = z
            (K1, k_lm(1, 1)),                 // P_1^1 = sinθ → x, y
            (K2_XY, k_lm(2, 1) * 3.0),        // P_2^1 = 3z·sinθ → xz, yz
            (K2_XY, 2.0 * k_lm(2, 2) * 3.0),  // P_2^2 = 3sin²θ, sin2φ·sin²θ = 2xy
            (K2_Z, k_lm(2, 0) / 2.0),         // P_2 = (3z²−1)/2
            (K2_XX, k_lm(2, 2) * 3.0),        // cos2φ·sin²θ = x²−y²
            (K3_0, k_lm(3, 0) / 2.0),         // P_3 = z(5z²−3)/2
            (K3_1, k_lm(3, 1) * 1.5),         // P_3^1 = 1.5(5z²−1)·sinθ
            (K3_2, k_lm(3, 2) * 15.0),        // P_3^2 = 15z·sin²θ → z(x²−y²)
            (K3_XYZ, 2.0 * k_lm(3, 2) * 15.0),// … and 2xyz
            (K3_3, k_lm(3, 3) * 15.0),        // P_3^3 = 15sin³θ → x(x²−3y²), y(3x²−y²)
        ];
        for (i, (table, closed)) in cases.iter().enumerate() {
            assert!((table - closed).abs() < 1e-15 * closed.abs().max(1.0), "case {i}: {table} vs {closed}");
        }
    
    }

    #[test]
    fn gram_matrix_on_a_fine_sphere_quadrature_is_identity() {
        // Products of degree ≤ 3 harmonics are polynomials of degree ≤ 6: 8 Gauss–Legendre
        // nodes (exact to degree 15) × 16 φ samples integrate them to rounding.
        let q = sphere_quadrature(8, 16);
        let n = coefficient_count(MAX_ORDER);
        let mut gram = vec![0.0; n * n];
        for (d, w) in &q {
            let y = eval_basis(MAX_ORDER, *d);
            for i in 0..n {
                for j in 0..n {
                    gram[i * n + j] += w * y[i] * y[j];
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((gram[i * n + j] - want).abs() < 1e-9, "G[{i}][{j}] = {}", gram[i * n + j]);
            }
        }
    }

    #[test]
    fn condon_shortley_signs_follow_directxsh() {
        // Y1,-1 = −0.4886·y and Y11 = −0.4886·x; Y10 = +0.4886·z (conventions.md).
        let y = eval_basis(2, [0.0, 1.0, 0.0]);
        assert!(y[1] < 0.0 && y[3] == 0.0);
        let x = eval_basis(2, [1.0, 0.0, 0.0]);
        assert!(x[3] < 0.0);
        assert!(eval_basis(2, [0.0, 0.0, 1.0])[2] > 0.0);
        assert_eq!(index(3, 3), 15);
        assert_eq!(band_of(8), 2);
        assert_eq!(band_of(9), 3);
    }
}
