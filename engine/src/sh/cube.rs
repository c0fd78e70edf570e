//! Cube-map geometry for SH projection: face orientation, texel directions, the exact texel
//! solid angle, and the solid-angle × basis lookup table that `sh_project` multiplies each
//! texel by (the talk: "Lookup textures hold solid angle × SH basis for each texel").
//!
//! Faces follow Vulkan's order +X, −X, +Y, −Y, +Z, −Z and its cube-map face selection
//! (Vulkan spec, "Cube Map Face Selection"): for a direction r the major axis picks the face,
//! and (s, t) = ((sc/|ma| + 1)/2, (tc/|ma| + 1)/2). The engine keeps the six faces side by side
//! in one 2D *atlas* of 6N × N texels, face f at x ∈ [fN, (f+1)N), row t = j.
use super::basis::{coefficient_count, eval_basis};

/// Unit direction through face coordinates (u, v) ∈ [−1, 1]² (u = 2s − 1, v = 2t − 1).
pub fn face_direction(face: usize, u: f64, v: f64) -> [f64; 3] {
    let d = match face {
        0 => [1.0, -v, -u],
        1 => [-1.0, -v, u],
        2 => [u, 1.0, v],
        3 => [u, -1.0, -v],
        4 => [u, -v, 1.0],
        5 => [-u, -v, -1.0],
        _ => panic!("cube face {face} > 5"),
    };
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    [d[0] / n, d[1] / n, d[2] / n]
}

/// The face a direction falls on and its (s, t) ∈ [0, 1]² (ties go to x, then y).
pub fn direction_to_face(d: [f64; 3]) -> (usize, f64, f64) {
    let [x, y, z] = d;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if x > 0.0 { (0, -z, -y, ax) } else { (1, z, -y, ax) }
    } else if ay >= az {
        if y > 0.0 { (2, x, z, ay) } else { (3, x, -z, ay) }
    } else if z > 0.0 {
        (4, x, -y, az)
    } else {
        (5, -x, -y, az)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// Direction through the centre of texel (i, j) of a face of `n` texels.
pub fn texel_direction(face: usize, i: usize, j: usize, n: usize) -> [f64; 3] {
    let u = 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
    let v = 2.0 * (j as f64 + 0.5) / n as f64 - 1.0;
    face_direction(face, u, v)
}

/// ∫∫ (1 + x² + y²)^(−3/2) dx dy from the face centre to (x, y) (AMD CubeMapGen,
/// `AreaElement`).
fn area_element(x: f64, y: f64) -> f64 {
    (x * y).atan2((x * x + y * y + 1.0).sqrt())
}

/// The exact solid angle of texel (i, j) of an n × n face, in f64. The fp32 form of the same
/// formula cancels badly (3.4e-4 relative at n = 64, techniques.md §C), so the GPU never
/// evaluates it: it reads the f64 table rounded once to f32.
pub fn texel_solid_angle(i: usize, j: usize, n: usize) -> f64 {
    let h = 2.0 / n as f64;
    let (x0, y0) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
    let (x1, y1) = (x0 + h, y0 + h);
    area_element(x0, y0) - area_element(x0, y1) - area_element(x1, y0) + area_element(x1, y1)
}

/// The differential form (2/n)²·(1 + u² + v²)^(−3/2) at the texel centre (Sloan, "Stupid SH
/// Tricks"), kept to show what the exact form buys.
pub fn texel_solid_angle_differential(i: usize, j: usize, n: usize) -> f64 {
    let u = 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
    let v = 2.0 * (j as f64 + 0.5) / n as f64 - 1.0;
    (2.0 / n as f64).powi(2) * (1.0 + u * u + v * v).powf(-1.5)
}

/// Texel index in the 6n × n atlas, row-major.
pub fn atlas_index(face: usize, i: usize, j: usize, n: usize) -> usize {
    j * 6 * n + face * n + i
}

/// (face, i, j) of an atlas texel index.
pub fn atlas_texel(index: usize, n: usize) -> (usize, usize, usize) {
    let (j, x) = (index / (6 * n), index % (6 * n));
    (x / n, x % n, j)
}

/// The `sh_project` lookup table for faces of `n` texels: for every atlas texel (row-major,
/// 6n × n), `order²` weights Ω_texel · Y_i(ω_texel), in f64.
pub fn projection_lut(n: usize, order: usize) -> Vec<f64> {
    let k = coefficient_count(order);
    let mut lut = vec![0.0; 6 * n * n * k];
    for index in 0..6 * n * n {
        let (face, i, j) = atlas_texel(index, n);
        let omega = texel_solid_angle(i, j, n);
        let y = eval_basis(order, texel_direction(face, i, j, n));
        for (c, yi) in y.iter().enumerate() {
            lut[index * k + c] = omega * yi;
        }
    }
    lut
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Neumaier's compensated sum: the test should see the formula's error, not the sum's.
    fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for v in values {
            let t = s + v;
            c += if s.abs() >= v.abs() { (s - t) + v } else { (v - t) + s };
            s = t;
        }
        s + c
    }

    #[test]
    fn exact_texel_solid_angles_sum_to_four_pi() {
        for n in [16, 64, 256] {
            let sum = compensated_sum((0..6 * n * n).map(|k| {
                let (_, i, j) = atlas_texel(k, n);
                texel_solid_angle(i, j, n)
            }));
            // Each texel is 4 atan2 values ≤ π/2 (≤ 1 ulp each, ulp ≤ ε) and 3 subtractions.
            let bound = (6 * n * n) as f64 * 7.0 * f64::EPSILON;
            assert!((sum - 4.0 * PI).abs() < bound, "n = {n}: {sum} (bound {bound})");
        }
    }

    #[test]
    fn differential_solid_angle_over_counts_by_the_published_amount() {
        // techniques.md §C: 9.6e-4 at n = 16, 6.0e-5 at n = 64 (relative to 4π).
        for (n, want) in [(16, 9.6e-4), (64, 6.0e-5)] {
            let sum: f64 = (0..n * n).map(|k| texel_solid_angle_differential(k % n, k / n, n)).sum::<f64>() * 6.0;
            let rel = sum / (4.0 * PI) - 1.0;
            assert!((rel - want).abs() < 0.05 * want, "n = {n}: {rel}");
        }
    }

    #[test]
    fn face_selection_round_trips_texel_centres() {
        let n = 8;
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let d = texel_direction(face, i, j, n);
                    let (f, s, t) = direction_to_face(d);
                    assert_eq!(f, face);
                    assert!((s - (i as f64 + 0.5) / n as f64).abs() < 1e-12);
                    assert!((t - (j as f64 + 0.5) / n as f64).abs() < 1e-12);
                }
            }
        }
        // Vulkan's table: +Y face, t grows toward +z; +Z face, s grows toward +x.
        assert!(texel_direction(2, 0, n - 1, n)[2] > 0.0);
        assert!(texel_direction(4, n - 1, 0, n)[0] > 0.0);
    }
}
