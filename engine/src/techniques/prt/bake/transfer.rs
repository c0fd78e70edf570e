//! The Monte Carlo estimators of one vertex: shadowed diffuse transfer, its interreflected
//! bounces, and the visibility bands.
//!
//! With N directions ω_k uniform on the hemisphere around the unit normal n (pdf 1/(2π),
//! `sampling`), V(ω) = 1 when the ray escapes, and Y_i the real SH basis (`crate::sh`):
//!
//! * direct, the paper's shadowed diffuse transfer T_DS with the albedo taken out (Sloan,
//!   Kautz & Snyder, "Precomputed radiance transfer for real-time rendering in dynamic,
//!   low-frequency lighting environments", SIGGRAPH 2002):
//!   T⁰_i = (1/π)∫ V(ω) max(n·ω, 0) Y_i(ω) dω ≈ (2/N) Σ_k V(ω_k) (n·ω_k) Y_i(ω_k);
//! * bounce b ≥ 1, the paper's interreflected transfer T_DI, gathered one bounce per pass as
//!   its precomputation does: the light the previous bounce leaves
//!   at the first surface point q a blocked ray meets, reflected by q's albedo ρ (one constant
//!   for the whole mesh, [`super::BakeSettings::albedo`]) towards the vertex:
//!   T^b_i = (ρ/π)∫ (1 − V(ω)) max(n·ω, 0) T^{b−1}_i(q(ω)) dω ≈ (2ρ/N) Σ_{k blocked, front}
//!   (n·ω_k) T^{b−1}_i(q_k), with T^{b−1}(q) interpolated barycentrically from q's triangle's
//!   vertices. Only a hit on q's front (ω·n_q < 0, n_q the interpolated normal) counts: the
//!   transfer at q describes the light leaving its normal's side, and the back of a one-sided
//!   wall returns nothing (otherwise light would leak through into closed rooms);
//! * the transfer the file stores is Σ_{b=0}^{B} T^b;
//! * visibility bands 0–1 (no cosine): V_i = ∫_{n·ω>0} V(ω) Y_i(ω) dω ≈ (2π/N) Σ_k V(ω_k) Y_i(ω_k).
//!
//! All sums run in f64 in sample order, so a vertex's result depends on nothing but the mesh,
//! the settings and its index.

use super::bvh::Bvh;
use super::mesh::PrtMesh;
use super::sampling::HemisphereSamples;
use super::triangle::{cross, dot, sub, Hit, Ray, Triangle};
use crate::sh::eval_basis;
use std::f64::consts::PI;

/// The mesh prepared for ray casting: the BVH, unit normals and the ray origins.
pub struct BakeScene<'a> {
    mesh: &'a PrtMesh,
    bvh: Bvh,
    normals: Vec<[f64; 3]>,
    /// Per vertex, where its rays start (see [`ray_epsilon`]).
    origins: Vec<[f64; 3]>,
}

/// What one vertex's rays see in the first (direct) pass.
pub struct Direct {
    pub transfer: Vec<f64>,
    pub visibility: [f64; 4],
}

fn f64x3(p: [f32; 3]) -> [f64; 3] {
    p.map(|c| c as f64)
}

fn normalize(v: [f64; 3]) -> Option<[f64; 3]> {
    let len = dot(v, v).sqrt();
    (len.is_finite() && len > 0.0).then(|| v.map(|c| c / len))
}

/// The ray-origin offset ε: 1e-5 × the larger of the bounding-box diagonal and the largest
/// |coordinate| M. Positions are f32, spaced up to 2⁻²³·M ≈ 1.2e-7·M apart, so ε is ~80
/// position ulps: an origin moved by it cannot fall back behind a triangle through its own
/// vertex by rounding, while it stays five orders of magnitude below the object's size.
///
/// A vertex's rays start at p + ε·n + ε·c, c the unit vector from p towards the mean centroid
/// of the vertex's own triangles, projected onto the tangent plane. The second term matters on creases of unwelded
/// (flat-shaded) meshes: a box corner's vertex lies in the planes of the neighbouring faces,
/// and a ray starting on such a plane meets that face at t = 0, which counts as no hit, so
/// light would leak into closed rooms through their corners. Pulled towards its own faces the
/// origin sits strictly inside.
pub fn ray_epsilon(mesh: &PrtMesh) -> f64 {
    let (mut lo, mut hi, mut m) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0f64);
    for p in &mesh.positions {
        for i in 0..3 {
            let c = p[i] as f64;
            lo[i] = lo[i].min(c);
            hi[i] = hi[i].max(c);
            m = m.max(c.abs());
        }
    }
    let diag = if mesh.positions.is_empty() { 0.0 } else { dot(sub(hi, lo), sub(hi, lo)).sqrt() };
    let scale = diag.max(m);
    if scale > 0.0 { 1e-5 * scale } else { 1e-5 }
}

/// Unit normals: the mesh's own where they have a length, else the area-weighted normal of the
/// triangles around the vertex, else zero (such a vertex gets zero transfer).
pub fn unit_normals(mesh: &PrtMesh) -> Vec<[f64; 3]> {
    let mut faces = vec![[0.0; 3]; mesh.vertex_count()];
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| f64x3(mesh.positions[t[k] as usize]));
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0])); // length = twice the area
        for &v in t {
            for i in 0..3 {
                faces[v as usize][i] += n[i];
            }
        }
    }
    mesh.normals
        .iter()
        .zip(&faces)
        .map(|(n, f)| normalize(f64x3(*n)).or_else(|| normalize(*f)).unwrap_or([0.0; 3]))
        .collect()
}

/// p + ε·n + ε·c per vertex (see [`ray_epsilon`]).
fn ray_origins(mesh: &PrtMesh, normals: &[[f64; 3]], epsilon: f64) -> Vec<[f64; 3]> {
    let mut centroids = vec![([0.0; 3], 0usize); mesh.vertex_count()];
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| f64x3(mesh.positions[t[k] as usize]));
        let c = [0, 1, 2].map(|i| (p[0][i] + p[1][i] + p[2][i]) / 3.0);
        for &v in t {
            let acc = &mut centroids[v as usize];
            (0..3).for_each(|i| acc.0[i] += c[i]);
            acc.1 += 1;
        }
    }
    mesh.positions
        .iter()
        .zip(normals)
        .zip(&centroids)
        .map(|((p, n), (sum, count))| {
            let p = f64x3(*p);
            let to_centroid = [0, 1, 2].map(|i| sum[i] / (*count).max(1) as f64 - p[i]);
            // Only the part along the surface: at a welded convex corner the centroids lie
            // almost straight below, and the normal offset must not be cancelled.
            let along = dot(to_centroid, *n);
            let c = normalize([0, 1, 2].map(|i| to_centroid[i] - along * n[i])).filter(|_| *count > 0).unwrap_or([0.0; 3]);
            [0, 1, 2].map(|i| p[i] + epsilon * (n[i] + c[i]))
        })
        .collect()
}

impl<'a> BakeScene<'a> {
    pub fn new(mesh: &'a PrtMesh) -> Self {
        let tris = mesh
            .indices
            .chunks_exact(3)
            .enumerate()
            .filter_map(|(k, t)| Triangle::new([0, 1, 2].map(|c| f64x3(mesh.positions[t[c] as usize])), k as u32))
            .collect();
        let normals = unit_normals(mesh);
        let origins = ray_origins(mesh, &normals, ray_epsilon(mesh));
        BakeScene { mesh, bvh: Bvh::build(tris), normals, origins }
    }

    /// The normal, the offset origin and the sample set of vertex `v`, or `None` for a vertex
    /// without a normal.
    fn rays(&self, v: usize, seed: u64, samples: u32) -> Option<([f64; 3], HemisphereSamples)> {
        let n = self.normals[v];
        if n == [0.0; 3] {
            return None;
        }
        Some((self.origins[v], HemisphereSamples::new(n, seed, v as u64, samples)))
    }

    /// T⁰ (order² coefficients) and V (bands 0–1) of vertex `v`.
    pub fn direct(&self, v: usize, order: usize, seed: u64, samples: u32) -> Direct {
        let count = order * order;
        let mut transfer = vec![0.0; count];
        let mut visibility = [0.0; 4];
        let Some((origin, dirs)) = self.rays(v, seed, samples) else {
            return Direct { transfer, visibility };
        };
        for (d, cos) in dirs.iter() {
            if self.bvh.occluded(&Ray::new(origin, d), f64::INFINITY) {
                continue;
            }
            let y = eval_basis(order, d);
            for i in 0..count {
                transfer[i] += cos * y[i];
            }
            for i in 0..4 {
                visibility[i] += y[i];
            }
        }
        let n = samples as f64;
        transfer.iter_mut().for_each(|t| *t *= 2.0 / n);
        visibility.iter_mut().for_each(|x| *x *= 2.0 * PI / n);
        Direct { transfer, visibility }
    }

    /// T^b of vertex `v` from `previous` = T^{b−1} of every vertex (vertex-major, `count` each).
    pub fn bounce(&self, v: usize, count: usize, seed: u64, samples: u32, albedo: f64, previous: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; count];
        let Some((origin, dirs)) = self.rays(v, seed, samples) else { return out };
        for (d, cos) in dirs.iter() {
            let Some(hit) = self.bvh.closest(&Ray::new(origin, d), f64::INFINITY) else { continue };
            let (corners, w) = self.corners(&hit);
            let n_q = [0, 1, 2].map(|i| (0..3).map(|c| w[c] * self.normals[corners[c]][i]).sum::<f64>());
            if dot(d, n_q) >= 0.0 {
                continue; // the back of the surface, or no normal there
            }
            for i in 0..count {
                let t: f64 = (0..3).map(|c| w[c] * previous[corners[c] * count + i]).sum();
                out[i] += cos * t;
            }
        }
        let scale = 2.0 * albedo / samples as f64;
        out.iter_mut().for_each(|t| *t *= scale);
        out
    }

    /// The three vertices of the hit triangle and their barycentric weights.
    fn corners(&self, hit: &Hit) -> ([usize; 3], [f64; 3]) {
        let k = hit.triangle as usize * 3;
        let t = &self.mesh.indices[k..k + 3];
        ([t[0] as usize, t[1] as usize, t[2] as usize], [1.0 - hit.u - hit.v, hit.u, hit.v])
    }
}
