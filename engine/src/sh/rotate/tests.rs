//! The f64 rotation: against the basis evaluated at rotated directions, band 1 and composition,
//! orthogonality over many rebuilds, the polar iteration's convergence and degenerate blends.
use super::*;
use crate::sh::basis::{eval_basis, MAX_ORDER};

use crate::rng::XorShift64 as Rng;
/// A random rotation: uniform axis, angle uniform in (−π, π). Not Haar-distributed,
/// which these tests do not need: any spread of axes and angles exercises every term.
fn random_rotation(rng: &mut Rng) -> Mat3 {
    let axis = rng.unit();
    axis_angle(axis, std::f64::consts::PI * rng.signed())
}

fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|c| mul_vec(a, b[c]))
}

fn max_abs_diff(a: &Mat3, b: &Mat3) -> f64 {
    (0..9).map(|k| (a[k / 3][k % 3] - b[k / 3][k % 3]).abs()).fold(0.0, f64::max)
}

fn blend(a: &Mat3, b: &Mat3, t: f64) -> Mat3 {
    std::array::from_fn(|c| std::array::from_fn(|r| (1.0 - t) * a[c][r] + t * b[c][r]))
}

fn eval(order: usize, c: &[f64], d: [f64; 3]) -> f64 {
    eval_basis(order, d).iter().zip(c).map(|(y, c)| y * c).sum()
}

fn norm(c: &[f64]) -> f64 {
    c.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Eigenvalues of a symmetric 3×3 (cyclic Jacobi), ascending.
fn symmetric_eigenvalues(mut a: [[f64; 3]; 3]) -> [f64; 3] {
    for _ in 0..50 {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
            let mut g = [[0.0; 3]; 3];
            for i in 0..3 {
                g[i][i] = 1.0;
            }
            g[p][p] = c;
            g[q][q] = c;
            g[p][q] = s;
            g[q][p] = -s;
            // a ← Gᵀ a G
            let ag: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * g[k][j]).sum()));
            a = std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| g[k][i] * ag[k][j]).sum()));
        }
    }
    let mut e = [a[0][0], a[1][1], a[2][2]];
    e.sort_by(|x, y| x.partial_cmp(y).unwrap());
    e
}

fn singular_values(m: &Mat3) -> [f64; 3] {
    let mtm: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| dot(m[i], m[j])));
    symmetric_eigenvalues(mtm).map(|e| e.max(0.0).sqrt())
}

#[test]
fn rotating_coefficients_matches_evaluating_at_rotated_directions() {
    // Σ c'_i Y_i(ω) = Σ c_i Y_i(Rᵀω) for band-limited f, at many directions, for random
    // rotations and the axis-aligned quarter and half turns (where ZYZ methods branch).
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut rotations: Vec<Mat3> = (0..40).map(|_| random_rotation(&mut rng)).collect();
    for axis in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
        for angle in [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, -std::f64::consts::FRAC_PI_2] {
            rotations.push(axis_angle(axis, angle));
        }
    }
    let mut worst = 0.0f64;
    for r in &rotations {
        for order in 1..=MAX_ORDER {
            let c: Vec<f64> = (0..order * order).map(|_| rng.signed()).collect();
            let rotated = sh_rotation(order, *r).apply(&c);
            let rt = transpose(r);
            for _ in 0..64 {
                let d = rng.unit();
                let want = eval(order, &c, mul_vec(&rt, d));
                let got = eval(order, &rotated, d);
                worst = worst.max((want - got).abs());
            }
        }
    }
    // f64 rounding of ~100 products of magnitude ≤ 3: far below 1e-12.
    assert!(worst < 1e-12, "worst |Σc'Y(ω) − ΣcY(Rᵀω)| = {worst:e}");

    // The same in f32 arithmetic (the GPU's): within the 1e-5 the GPU test requires.
    let mut worst32 = 0.0f64;
    for r in &rotations {
        let c: Vec<f64> = (0..16).map(|_| rng.signed()).collect();
        let r32 = r.map(|col| col.map(|x| x as f32));
        let rot32 = ShRotation::<f32>::new(4, r32).apply(&c.iter().map(|&x| x as f32).collect::<Vec<_>>());
        let want = sh_rotation(4, *r).apply(&c);
        worst32 = worst32.max(rot32.iter().zip(&want).map(|(a, b)| (*a as f64 - b).abs()).fold(0.0, f64::max));
    }
    assert!(worst32 < 1e-5, "f32 rotation differs from f64 by {worst32:e}");
}

#[test]
fn band_one_is_the_permuted_rotation_and_composition_is_a_homomorphism() {
    // D(R₁R₂) = D(R₁)·D(R₂): fails for a wrong sign convention in band 1 even where the
    // evaluation test's symmetric cases would not.
    let mut rng = Rng(77);
    for _ in 0..20 {
        let (a, b) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let ab = sh_rotation(4, matmul(&a, &b));
        let composed = sh_rotation(4, a).compose(&sh_rotation(4, b));
        let diff = ab.dense().iter().zip(composed.dense()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(diff < 1e-12, "D(AB) − D(A)D(B) = {diff:e}");
    }
    // Band 1 of a rotation about z by θ: (−y, z, −x) turn like (y, z, x) in the xy plane.
    let r = axis_angle([0.0, 0.0, 1.0], 0.3);
    let d = sh_rotation(2, r);
    assert!((d.at(1, 0, 0) - 1.0).abs() < 1e-15);
    assert!((d.at(1, -1, -1) - 0.3f64.cos()).abs() < 1e-15);
    // y' = sinθ·x + cosθ·y, so c'_{1,−1} (the −y coefficient) picks up +sinθ·c_{1,1} (−x).
    assert!((d.at(1, -1, 1) - 0.3f64.sin()).abs() < 1e-15, "{}", d.at(1, -1, 1));
}

#[test]
fn rebuilt_rotations_stay_orthogonal_over_1e5_frames() {
    // A bone spinning at ω about a tilted axis for 10⁵ frames at 60 Hz (~28 min). Each frame
    // the 3×3 is evaluated in f64, rounded to f32 (what a skinning buffer holds),
    // orthonormalised in f32 and the SH matrix rebuilt in f32: the GPU's arithmetic. Errors
    // cannot accumulate across frames because nothing is carried over.
    let axis = {
        let v = [0.3, 0.8, -0.52];
        let n = dot(v, v).sqrt();
        v.map(|x| x / n)
    };
    let omega = 1.7; // rad/s
    let dt = 1.0 / 60.0;
    let frames = 100_000;
    let mut worst_rebuilt = 0.0f64;
    for k in 0..frames {
        let r = axis_angle(axis, omega * dt * k as f64);
        let r32 = orthonormalize_f32(r.map(|c| c.map(|x| x as f32)));
        worst_rebuilt = worst_rebuilt.max(ShRotation::<f32>::new(4, r32).orthogonality_error());
    }
    // Measured: 8.8e-7. The f32 polar factor is orthonormal to 2.6e-7 (about 2 ulp), band 3
    // is cubic in it (7.4e-7 even when built in f64 from that 3×3), and the f32 recursion
    // adds its rounding; an f32 rotation merely rounded from f64 gives 4.9e-7.
    assert!(worst_rebuilt < 1e-6, "rebuilt f32 SH rotation: ‖MᵀM − I‖_max = {worst_rebuilt:e}");

    // Composing the per-frame f32 step instead drifts (reference/techniques.md §C: ~4.7e-8
    // per step): the same animation, M_k = D(ω·dt)·M_{k−1}, never re-orthonormalised.
    let step = ShRotation::<f32>::new(4, axis_angle(axis, omega * dt).map(|c| c.map(|x| x as f32)));
    let mut composed = ShRotation::<f32>::new(4, axis_angle(axis, 0.0).map(|c| c.map(|x| x as f32)));
    for _ in 0..frames {
        composed = step.compose(&composed);
    }
    let drift = composed.orthogonality_error();
    // Measured: 5.1e-3 (§C computed 4.7e-3 for a dense 16×16 product).
    assert!(drift > 100.0 * worst_rebuilt && drift > 1e-4, "composed drift {drift:e} vs rebuilt {worst_rebuilt:e}");
}

#[test]
fn blended_bones_90_degrees_apart_are_orthonormalized_before_rotation() {
    // Two bones 90° apart about z, blended 50/50: M = ½(I + R_z(90°)) = R_z(45°)·diag(c, c, 1)
    // with c = cos 45°, so its singular values are 1, 0.707, 0.707 and its nearest rotation
    // (polar factor) is R_z(45°).
    let z = [0.0, 0.0, 1.0];
    let m = blend(&axis_angle(z, 0.0), &axis_angle(z, std::f64::consts::FRAC_PI_2), 0.5);
    let s = singular_values(&m);
    let c45 = std::f64::consts::FRAC_1_SQRT_2;
    for (got, want) in s.iter().zip([c45, c45, 1.0]) {
        assert!((got - want).abs() < 1e-12, "singular values {s:?}");
    }
    let q = orthonormalize(m);
    assert!((det(&q) - 1.0).abs() < 1e-12, "det {}", det(&q));
    assert!(max_abs_diff(&q, &axis_angle(z, std::f64::consts::FRAC_PI_4)) < 1e-12, "{q:?}");

    // A transfer vector with energy in every band: rotating by Q keeps its norm, rotating by
    // the raw blend does not (techniques.md §C: ~9 %).
    let mut rng = Rng(90);
    let c: Vec<f64> = (0..16).map(|_| rng.signed()).collect();
    let by_q = sh_rotation(4, q).apply(&c);
    assert!((norm(&by_q) - norm(&c)).abs() < 1e-12 * norm(&c), "{} vs {}", norm(&by_q), norm(&c));
    let by_blend = sh_rotation(4, m).apply(&c);
    let change = (norm(&by_blend) / norm(&c) - 1.0).abs();
    assert!(change > 0.01, "the raw blend should change the norm, changed by {change:e}");

    // The same for a general pair of bones on a tilted axis, and for the polar factor's
    // defining property: QᵀM symmetric positive definite.
    let axis = {
        let v = [1.0, -2.0, 0.5];
        let n = dot(v, v).sqrt();
        v.map(|x| x / n)
    };
    let a = axis_angle(axis, 0.4);
    let b = matmul(&a, &axis_angle(rng.unit(), std::f64::consts::FRAC_PI_2));
    let m = blend(&a, &b, 0.5);
    let q = orthonormalize(m);
    let h = matmul(&transpose(&q), &m);
    let asym = (0..9).map(|k| (h[k / 3][k % 3] - h[k % 3][k / 3]).abs()).fold(0.0, f64::max);
    assert!(asym < 1e-12, "QᵀM not symmetric by {asym:e}");
    assert!(symmetric_eigenvalues(h)[0] > 0.0 && (det(&q) - 1.0).abs() < 1e-12);
}

#[test]
fn polar_iteration_converges_in_the_fixed_step_count() {
    // Random blends of 2–4 random rotations with random weights and scales: wherever the
    // guard admits the matrix, six scaled Newton steps give an orthonormal Q with QᵀM
    // symmetric (the polar factor), to f64 rounding.
    let mut rng = Rng(4242);
    let mut admitted = 0;
    for trial in 0..4000 {
        let bones = 2 + trial % 3;
        let mut w: Vec<f64> = (0..bones).map(|_| rng.next_f64() + 1e-3).collect();
        let total: f64 = w.iter().sum();
        w.iter_mut().for_each(|x| *x /= total);
        let scale = 0.01 + 10.0 * rng.next_f64();
        let mut m = [[0.0; 3]; 3];
        for wi in &w {
            let r = random_rotation(&mut rng);
            for c in 0..3 {
                for k in 0..3 {
                    m[c][k] += scale * wi * r[c][k];
                }
            }
        }
        let norm2 = frobenius2(&m);
        if det(&m) <= DEGENERATE_DET * (norm2 / 3.0).sqrt().powi(3) {
            continue;
        }
        admitted += 1;
        let q = orthonormalize(m);
        let qtq = matmul(&transpose(&q), &q);
        let h = matmul(&transpose(&q), &m);
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((qtq[i][j] - id).abs() < 1e-13, "trial {trial}: QᵀQ − I = {:e}", qtq[i][j] - id);
                assert!((h[i][j] - h[j][i]).abs() < 1e-12 * scale, "trial {trial}: QᵀM asymmetric");
            }
        }
    }
    assert!(admitted > 1000, "only {admitted} blends were non-degenerate");
}

#[test]
fn degenerate_blends_fall_back_to_a_proper_rotation() {
    // Opposite bones (180° apart) blended 50/50 collapse two axes; a reflection; the zero
    // matrix; NaN. Each gives an orthonormal matrix with det +1, and the rank-2 and rank-1
    // cases keep the surviving column's direction.
    let z = [0.0, 0.0, 1.0];
    let half_turn = blend(&axis_angle(z, 0.0), &axis_angle(z, std::f64::consts::PI), 0.5);
    let reflection = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    let rank2 = [[2.0, 0.0, 0.0], [0.0, 0.5, 0.5], [0.0, 0.5, 0.5]];
    let cases: [(&str, Mat3); 5] = [
        ("half turn", half_turn),
        ("reflection", reflection),
        ("rank 2", rank2),
        ("zero", [[0.0; 3]; 3]),
        ("nan", [[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    ];
    for (name, m) in cases {
        let q = orthonormalize(m);
        let qtq = matmul(&transpose(&q), &q);
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((qtq[i][j] - id).abs() < 1e-14, "{name}: {q:?}");
            }
        }
        assert!((det(&q) - 1.0).abs() < 1e-14, "{name}: det {}", det(&q));
    }
    // The half-turn blend is diag(0, 0, 1): the z column survives.
    assert!(orthonormalize(half_turn)[2] == [0.0, 0.0, 1.0]);
    // rank 2: x (longest) and the (0, 1, 1)/√2 direction survive.
    let q = orthonormalize(rank2);
    assert!(q[0] == [1.0, 0.0, 0.0] && (q[1][1] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15, "{q:?}");
    // A reflection (det −1), which the polar factor would return unchanged, becomes the
    // identity: Gram–Schmidt keeps x and y and completes z = x × y.
    assert_eq!(orthonormalize(reflection), [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
}
