//! The baker against closed forms and against physics it must respect.

use super::*;
use crate::sh::basis::{eval_basis, gauss_legendre};
use std::f64::consts::PI;

fn settings(order: usize, bounces: u32, samples: u32, seed: u64) -> BakeSettings {
    BakeSettings { order, bounces, samples, seed, albedo: 0.8, quiet: true }
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / l)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Positions, normals and indices of a part of a test mesh.
type Part = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>);

/// A square of side `size` centred at `c` facing `n`: 4 vertices, 2 triangles.
fn quad(c: [f64; 3], n: [f64; 3], size: f64) -> Part {
    let n = normalize(n);
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let t = normalize(cross(helper, n));
    let b = cross(n, t);
    let h = size / 2.0;
    let corner = |s: f64, r: f64| [0, 1, 2].map(|i| (c[i] + h * (s * t[i] + r * b[i])) as f32);
    let positions = vec![corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
    (positions, vec![n.map(|x| x as f32); 4], vec![0, 1, 2, 0, 2, 3])
}

/// Several parts in one mesh.
fn join(parts: &[Part]) -> PrtMesh {
    let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
    for (pp, nn, ii) in parts {
        let base = p.len() as u32;
        p.extend_from_slice(pp);
        n.extend_from_slice(nn);
        i.extend(ii.iter().map(|k| k + base));
    }
    PrtMesh::new(p, n, i).unwrap()
}

/// A face of the cube [−1, 1]³ as a 2×2 grid of quads (so it has a vertex strictly inside),
/// unwelded, its normal along `n` (an axis, ±).
fn cube_face(axis: usize, outside: f64, n_sign: f64) -> Part {
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut normal = [0f32; 3];
    normal[axis] = n_sign as f32;
    let (mut p, mut idx) = (Vec::new(), Vec::new());
    for j in 0..3 {
        for i in 0..3 {
            let mut v = [0f32; 3];
            v[axis] = outside as f32;
            v[a] = i as f32 - 1.0;
            v[b] = j as f32 - 1.0;
            p.push(v);
        }
    }
    for j in 0..2u32 {
        for i in 0..2u32 {
            let k = j * 3 + i;
            idx.extend_from_slice(&[k, k + 1, k + 4, k, k + 4, k + 3]);
        }
    }
    (p.clone(), vec![normal; p.len()], idx)
}

/// The six faces of [−1, 1]³ with inward normals, optionally without the +z face (a tray).
fn box_faces(with_lid: bool) -> Vec<Part> {
    let mut faces = Vec::new();
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            if axis == 2 && side > 0.0 && !with_lid {
                continue;
            }
            faces.push(cube_face(axis, side, -side));
        }
    }
    faces
}

/// ∫ over the hemisphere around `n` of f(ω) dω: Gauss–Legendre in cosθ ∈ [0, 1] × uniform φ.
/// With 8 × 32 nodes it is exact for polynomials in ω of degree ≤ 15.
fn hemisphere_integral(n: [f64; 3], f: impl Fn([f64; 3]) -> f64) -> f64 {
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let t = normalize(cross(helper, n));
    let b = cross(n, t);
    let n_phi = 32;
    let mut sum = 0.0;
    for (x, w) in gauss_legendre(8) {
        let z = 0.5 * (x + 1.0);
        let r = (1.0 - z * z).sqrt();
        for j in 0..n_phi {
            let phi = 2.0 * PI * (j as f64 + 0.5) / n_phi as f64;
            let (lx, ly) = (r * phi.cos(), r * phi.sin());
            let d = [0, 1, 2].map(|i| lx * t[i] + ly * b[i] + z * n[i]);
            sum += 0.5 * w * (2.0 * PI / n_phi as f64) * f(d);
        }
    }
    sum
}

/// √(4π/(2l+1))·z_l·Y_lm(n): the zonal function with coefficients z_l about n (DirectXSH's
/// zonal rotation, reference/techniques.md).
fn rotated_zonal(order: usize, n: [f64; 3], z: &[f64]) -> Vec<f64> {
    let y = eval_basis(order, n);
    (0..order * order)
        .map(|i| {
            let l = crate::sh::basis::band_of(i);
            (4.0 * PI / (2 * l + 1) as f64).sqrt() * z[l] * y[i]
        })
        .collect()
}

/// Four standard errors of an N-sample mean of g(ω) under the uniform hemisphere pdf
/// 1/(2π), for an estimator (1/N)Σ g(ω_k): σ² = E[g²] − E[g]².
fn four_sigma(n: [f64; 3], samples: u32, g: impl Fn([f64; 3]) -> f64) -> f64 {
    let mean = hemisphere_integral(n, &g) / (2.0 * PI);
    let second = hemisphere_integral(n, |d| g(d) * g(d)) / (2.0 * PI);
    4.0 * ((second - mean * mean).max(0.0) / samples as f64).sqrt()
}

/// The f32 the file stores: its rounding is half an ulp at most.
fn f32_rounding(x: f64) -> f64 {
    x.abs() * f32::EPSILON as f64
}

#[test]
fn single_sided_quad_under_constant_sky_gives_unshadowed_cosine_transfer() {
    // ∫ max(cosθ, 0) Y_l0 dω: l = 0: √π/2, 1: √(π/3), 2: √(5π)/8, 3: 0 (each also checked by
    // quadrature below). T = (1/π) × that zonal function rotated to the normal.
    let z = [PI.sqrt() / 2.0, (PI / 3.0).sqrt(), (5.0 * PI).sqrt() / 8.0, 0.0];
    let pole = [0.0, 0.0, 1.0];
    for (l, zl) in z.iter().enumerate() {
        let q = hemisphere_integral(pole, |d| d[2] * eval_basis(4, d)[l * (l + 1)]);
        assert!((q - zl).abs() < 1e-12, "z_{l}: quadrature {q} vs closed form {zl}");
    }
    // 16384 samples: 4σ is then 1.4% of T₀ (3.6% at 256 would let a 3% scale error pass).
    let n = normalize([1.0, 2.0, 2.0]);
    let (samples, order) = (16384, 4);
    let mesh = join(&[quad([0.3, -0.2, 0.5], n, 2.0)]);
    let bake = bake(&mesh, &settings(order, 1, samples, 3)).unwrap();
    let want: Vec<f64> = rotated_zonal(order, n, &z).iter().map(|c| c / PI).collect();
    for v in 0..4 {
        let got = bake.transfer_of(v);
        for i in 0..order * order {
            // The estimator is (1/N)Σ 2·cosθ·Y_i(ω) (transfer.rs).
            let tol = four_sigma(n, samples, |d| 2.0 * (d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) * eval_basis(order, d)[i]) + f32_rounding(want[i]);
            assert!((got[i] as f64 - want[i]).abs() <= tol, "vertex {v} coefficient {i}: {} vs {} ± {tol}", got[i], want[i]);
        }
        // Under a constant sky of radiance 1 (L_0 = ∫Y_0 = 2√π), an unshadowed white surface
        // reflects exactly 1.
        let radiance = got[0] as f64 * 2.0 * PI.sqrt();
        let tol = 2.0 * PI.sqrt() * (four_sigma(n, samples, |d| 2.0 * (d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) * crate::sh::basis::Y00) + f32_rounding(want[0]));
        assert!((radiance - 1.0).abs() <= tol, "vertex {v}: exit radiance {radiance} under a unit sky");
    }
}

#[test]
fn visibility_bands_of_an_unoccluded_vertex_are_the_hemisphere_projection() {
    // ∫_{cosθ>0} Y_l0 dω: l = 0: √π, l = 1: √(3π)/2 (a cap of half-angle 90°).
    let h = [PI.sqrt(), (3.0 * PI).sqrt() / 2.0];
    let n = normalize([-0.3, 0.2, -0.9]);
    let samples = 16384; // 4σ = 1.1% of V₀
    let mesh = join(&[quad([1.0, 2.0, 3.0], n, 0.5)]);
    let bake = bake(&mesh, &settings(2, 0, samples, 9)).unwrap();
    let want = rotated_zonal(2, n, &h);
    for v in 0..4 {
        for i in 0..4 {
            // The estimator is (1/N)Σ 2π·Y_i(ω).
            let tol = four_sigma(n, samples, |d| 2.0 * PI * eval_basis(2, d)[i]) + f32_rounding(want[i]);
            let got = bake.visibility[v][i] as f64;
            assert!((got - want[i]).abs() <= tol, "vertex {v} band coefficient {i}: {got} vs {} ± {tol}", want[i]);
        }
    }
}

#[test]
fn vertex_inside_a_closed_box_gets_zero_direct_transfer() {
    // Every vertex of a closed box with inward normals (corners and edges included, which
    // lie in their neighbouring faces' planes), and a small triangle floating inside it:
    // every ray is blocked, so transfer and visibility are exactly zero. No light enters, so
    // interreflection cannot create any either: bounces keep it exactly zero.
    let mut parts = box_faces(true);
    parts.push(quad([0.1, 0.2, -0.3], [0.0, 1.0, 0.0], 0.2));
    let mesh = join(&parts);
    for bounces in [0, 2] {
        let bake = bake(&mesh, &settings(3, bounces, 64, 1)).unwrap();
        for v in 0..mesh.vertex_count() {
            assert!(bake.transfer_of(v).iter().all(|&t| t == 0.0), "bounces {bounces}, vertex {v} at {:?}: {:?}", mesh.positions[v], bake.transfer_of(v));
            assert_eq!(bake.visibility[v], [0.0; 4], "vertex {v}");
        }
    }
}

#[test]
fn vertex_hidden_from_the_sky_gains_transfer_only_through_bounces() {
    // A tray (the box without its top face) and a small lid facing down into it from the
    // opening's plane: every ray of the lid is blocked (zero direct transfer), but it sees the
    // tray's inner faces, which the sky lights through the opening.
    let mut parts = box_faces(false);
    parts.push(quad([0.0, 0.0, 1.0], [0.0, 0.0, -1.0], 0.4));
    let mesh = join(&parts);
    let lid = mesh.vertex_count() - 4..mesh.vertex_count();
    let constant_sky = |t: &[f32]| t[0] as f64 * 2.0 * PI.sqrt(); // exit radiance, unit sky
    let mut previous = 0.0;
    for bounces in 0..3 {
        let bake = bake(&mesh, &settings(3, bounces, 64, 2)).unwrap();
        let wall_centre = 4; // vertex 4 of the first face (x = −1, facing +x) is its centre
        assert!(bake.transfer_of(wall_centre)[0] > 0.0, "the tray's wall sees the sky");
        for v in lid.clone() {
            assert_eq!(bake.visibility[v], [0.0; 4], "the lid sees no sky");
            let radiance = constant_sky(bake.transfer_of(v));
            if bounces == 0 {
                assert!(bake.transfer_of(v).iter().all(|&t| t == 0.0), "direct transfer of the lid: {:?}", bake.transfer_of(v));
            } else {
                // Lit by walls whose exit radiance is at most 1 under a unit sky, reflected by
                // the bounce albedo 0.8; the estimator's (2/N)Σcosθ_k is 1 within 1/N for the
                // evenly spaced cosines of the sample set (sampling.rs).
                let bound = 0.8 * (1.0 + 1.0 / 64.0);
                assert!(radiance > 0.0 && radiance <= bound, "bounces {bounces}: lid exit radiance {radiance}");
            }
        }
        let lid_radiance = constant_sky(bake.transfer_of(lid.start));
        assert!(bounces == 0 || lid_radiance > previous, "bounce {bounces} adds light: {lid_radiance} after {previous}");
        previous = lid_radiance;
    }
}

#[test]
fn bounces_count_only_the_front_of_what_a_ray_hits() {
    // A small quad facing +x at the origin and a large wall at x = 1 that the sky lights from
    // whichever side its normal faces. Facing away, the quad's rays meet the wall's back:
    // no bounce light. Facing the quad, they meet its front: bounce light.
    let receiver = quad([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1);
    for (wall_normal, lit) in [([1.0, 0.0, 0.0], false), ([-1.0, 0.0, 0.0], true)] {
        let mesh = join(&[receiver.clone(), quad([1.0, 0.0, 0.0], wall_normal, 20.0)]);
        let direct = bake(&mesh, &settings(2, 0, 128, 4)).unwrap();
        let bounced = bake(&mesh, &settings(2, 1, 128, 4)).unwrap();
        for v in 4..8 {
            assert!(direct.transfer_of(v)[0] > 0.0, "the wall sees the sky on its normal's side");
        }
        for v in 0..4 {
            let (d, b) = (direct.transfer_of(v), bounced.transfer_of(v));
            if lit {
                assert!(b[0] > d[0], "vertex {v}: the wall's front adds light: {} vs {}", b[0], d[0]);
            } else {
                assert_eq!(b, d, "vertex {v}: light leaked through the wall's back");
            }
        }
    }
}

#[test]
fn degenerate_triangles_and_missing_normals_bake_to_finite_numbers() {
    // A zero-area triangle, a vertex with a zero normal (it takes its faces' normal), one with
    // a NaN normal, and an unused vertex with no normal at all (zero transfer).
    let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 2.0, 0.0], [3.0, 3.0, 0.0], [5.0, 5.0, 5.0]];
    let normals = vec![[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [f32::NAN, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0; 3]];
    let indices = vec![0, 1, 2, 0, 3, 4, 1, 1, 1];
    let mesh = PrtMesh::new(positions, normals, indices).unwrap();
    let bake = bake(&mesh, &settings(4, 2, 32, 5)).unwrap();
    assert!(bake.transfer.iter().chain(bake.visibility.iter().flatten()).all(|x| x.is_finite()));
    assert!(bake.transfer_of(1)[0] > 0.0, "the zero normal was replaced by the face normal");
    assert!(bake.transfer_of(5).iter().all(|&t| t == 0.0), "an unused vertex without a normal");
}

#[test]
fn the_same_seed_gives_byte_identical_files_on_one_or_two_threads_and_another_seed_differs() {
    let mesh = PrtMesh::from_mesh_data(&crate::mesh::torus(1.0, 0.4, 16, 8)).unwrap();
    let s = settings(3, 1, 32, 42);
    let on = |threads: usize, s: &BakeSettings| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        encode(&pool.install(|| bake(&mesh, s)).unwrap())
    };
    let one = on(1, &s);
    assert_eq!(one, on(2, &s), "1 vs 2 threads");
    assert_eq!(one, on(1, &s), "run to run");
    let other = on(2, &BakeSettings { seed: 43, ..s.clone() });
    assert_eq!(other.len(), one.len());
    assert_ne!(other[HEADER_BYTES..], one[HEADER_BYTES..], "a different seed gives different transfer");
    // The torus occludes itself: its inner ring must be darker than its outer one.
    let bake = decode(&one).unwrap();
    let inner = (0..17).map(|i| i * 9 + 4).map(|v| bake.transfer_of(v)[0]).sum::<f32>();
    let outer = (0..17).map(|i| i * 9).map(|v| bake.transfer_of(v)[0]).sum::<f32>();
    assert!(inner < outer, "inner ring {inner} vs outer {outer}");
}

#[test]
fn settings_out_of_range_are_one_line_errors() {
    let mesh = join(&[quad([0.0; 3], [0.0, 0.0, 1.0], 1.0)]);
    let cases = [
        (BakeSettings { order: 1, ..Default::default() }, "order 1 (expected 2, 3 or 4"),
        (BakeSettings { order: 5, ..Default::default() }, "order 5"),
        (BakeSettings { samples: 0, ..Default::default() }, "samples 0"),
        (BakeSettings { bounces: 65, ..Default::default() }, "bounces 65"),
        (BakeSettings { albedo: 1.5, ..Default::default() }, "albedo 1.5"),
        (BakeSettings { albedo: f32::NAN, ..Default::default() }, "albedo NaN"),
    ];
    for (s, needle) in cases {
        let e = bake(&mesh, &s).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{e}");
    }
}
