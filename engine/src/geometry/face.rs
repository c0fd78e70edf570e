//! A procedural face rig for the seed's scale ("more than 128 simultaneous facial-animation
//! morph targets"): no package ships a face with that many targets, so this builds one. The
//! face is the front of an ellipsoid head (a `resolution`² grid facing +z); each target is a
//! localised, smooth displacement in one region (brows, lids, cheeks, lips, lip corners, jaw,
//! nose, chin, forehead), with its normals and tangents recomputed on the displaced grid: the
//! deltas are exact differences, and each target stores only the vertices it changes.
//!
//! The performance (`WeightSource::Rig`) gives every target its own period and phase, so at
//! any time most of them are active at once.
#![deny(unsafe_code)]
use super::morph::{MorphMesh, Target, WeightSource};
use crate::mesh::Vertex;
use crate::rng::XorShift64;
use glam::Vec3;

/// The face's half-axes (x across, y up, z towards the camera), scene units.
const AXES: [f32; 3] = [0.8, 1.0, 0.9];

/// A face region: its name, centre in grid (u, v) ∈ [0, 1]², radius in uv, and how it moves.
struct Region {
    name: &'static str,
    centre: [f32; 2],
    radius: f32,
    /// Displacement direction: along the normal (`None`) or this object-space vector.
    direction: Option<[f32; 3]>,
    amplitude: f32,
}

const fn r(name: &'static str, centre: [f32; 2], radius: f32, direction: Option<[f32; 3]>, amplitude: f32) -> Region {
    Region { name, centre, radius, direction, amplitude }
}

/// The regions, mirrored left and right where a face has two.
const REGIONS: [Region; 16] = [
    r("brow_l", [0.33, 0.72], 0.09, Some([0.0, 1.0, 0.0]), 0.05),
    r("brow_r", [0.67, 0.72], 0.09, Some([0.0, 1.0, 0.0]), 0.05),
    r("lid_upper_l", [0.35, 0.62], 0.05, Some([0.0, -1.0, 0.2]), 0.03),
    r("lid_upper_r", [0.65, 0.62], 0.05, Some([0.0, -1.0, 0.2]), 0.03),
    r("lid_lower_l", [0.35, 0.56], 0.04, Some([0.0, 1.0, 0.1]), 0.02),
    r("lid_lower_r", [0.65, 0.56], 0.04, Some([0.0, 1.0, 0.1]), 0.02),
    r("cheek_l", [0.27, 0.42], 0.11, None, 0.05),
    r("cheek_r", [0.73, 0.42], 0.11, None, 0.05),
    r("lip_upper", [0.5, 0.31], 0.07, Some([0.0, 0.3, 1.0]), 0.03),
    r("lip_lower", [0.5, 0.25], 0.07, Some([0.0, -0.3, 1.0]), 0.03),
    r("lip_corner_l", [0.41, 0.28], 0.05, Some([-0.6, 0.8, 0.0]), 0.03),
    r("lip_corner_r", [0.59, 0.28], 0.05, Some([0.6, 0.8, 0.0]), 0.03),
    r("jaw", [0.5, 0.1], 0.22, Some([0.0, -1.0, 0.15]), 0.08),
    r("nose", [0.5, 0.45], 0.06, None, 0.04),
    r("chin", [0.5, 0.12], 0.08, None, 0.03),
    r("forehead", [0.5, 0.85], 0.16, None, 0.03),
];

/// The face: `resolution`² vertices and `targets` morph targets (region `k mod 16`, variant
/// `k / 16`, each variant's centre, size and sign drawn from a fixed seed).
pub fn face_rig(name: &str, resolution: u32, targets: u32) -> MorphMesh {
    let n = resolution.max(4) as usize;
    let grid = |u: f32, v: f32| surface(u, v);
    let positions: Vec<Vec3> = (0..n * n).map(|i| grid((i % n) as f32 / (n - 1) as f32, (i / n) as f32 / (n - 1) as f32)).collect();
    let (normals, tangents) = frames(&positions, n, 0..n, 0..n);
    let base: Vec<Vertex> = (0..n * n)
        .map(|i| Vertex { position: positions[i].to_array(), normal: normals[i].to_array(), uv1: [0.0; 2] })
        .collect();
    let mut indices = Vec::with_capacity(6 * (n - 1) * (n - 1));
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let a = (y * n + x) as u32;
            let (b, c, d) = (a + 1, a + n as u32, a + n as u32 + 1);
            // Counter-clockwise seen from +z (the front).
            indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    let mut rng = XorShift64(0x5eed_face_0001);
    let mut list = Vec::with_capacity(targets as usize);
    let (mut amplitude, mut period, mut phase) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..targets as usize {
        let region = &REGIONS[k % REGIONS.len()];
        let variant = k / REGIONS.len();
        let jitter = if variant == 0 { [0.0, 0.0] } else { [0.4 * rng.signed_f32() * region.radius, 0.4 * rng.signed_f32() * region.radius] };
        let sign = if variant % 2 == 1 { -1.0 } else { 1.0 };
        let size = if variant == 0 { 1.0 } else { 0.6 + 0.5 * rng.next_f32() };
        let centre = [region.centre[0] + jitter[0], region.centre[1] + jitter[1]];
        list.push(target(&format!("{}_{variant:02}", region.name), &positions, &normals, &tangents, n, centre, region.radius * size, region, sign));
        amplitude.push(0.5 + 0.5 * rng.next_f32());
        period.push(1.5 + 2.5 * rng.next_f32());
        phase.push(std::f32::consts::TAU * rng.next_f32());
    }
    let tangents4 = tangents.iter().map(|t| t.extend(1.0).to_array()).collect();
    MorphMesh::new(name.to_string(), base, tangents4, indices, list, WeightSource::Rig { amplitude, period, phase })
}

/// The front of the ellipsoid at grid (u, v): azimuth ±0.45π, elevation ±0.42π.
fn surface(u: f32, v: f32) -> Vec3 {
    let (theta, phi) = ((u - 0.5) * 0.9 * std::f32::consts::PI, (v - 0.5) * 0.84 * std::f32::consts::PI);
    Vec3::new(AXES[0] * theta.sin() * phi.cos(), AXES[1] * phi.sin(), AXES[2] * theta.cos() * phi.cos())
}

/// Normals (cross product of the grid's central differences) and tangents (the normalised
/// +u difference) of the grid's vertices in columns `xs` and rows `ys`; others are left zero.
fn frames(p: &[Vec3], n: usize, xs: std::ops::Range<usize>, ys: std::ops::Range<usize>) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut normals, mut tangents) = (vec![Vec3::ZERO; p.len()], vec![Vec3::ZERO; p.len()]);
    for y in ys {
        for x in xs.clone() {
            let at = |x: usize, y: usize| p[y * n + x];
            let du = at((x + 1).min(n - 1), y) - at(x.saturating_sub(1), y);
            let dv = at(x, (y + 1).min(n - 1)) - at(x, y.saturating_sub(1));
            normals[y * n + x] = du.cross(dv).normalize_or(Vec3::Z);
            tangents[y * n + x] = du.normalize_or(Vec3::X);
        }
    }
    (normals, tangents)
}

/// One target: a smooth bump `A·(1 − (d/R)²)²` within radius R of `centre` (uv), along the
/// region's direction or the normal; normals and tangents recomputed on the displaced grid
/// around it, the deltas being the differences.
#[allow(clippy::too_many_arguments)]
fn target(name: &str, p: &[Vec3], normals: &[Vec3], tangents: &[Vec3], n: usize, centre: [f32; 2], radius: f32, region: &Region, sign: f32) -> Target {
    let cell = |c: f32| (c * (n - 1) as f32).round() as isize;
    let reach = (radius * (n - 1) as f32).ceil() as isize + 2;
    let (cx, cy) = (cell(centre[0]), cell(centre[1]));
    let clamp = |a: isize| a.clamp(0, n as isize - 1) as usize;
    let (x0, x1, y0, y1) = (clamp(cx - reach), clamp(cx + reach) + 1, clamp(cy - reach), clamp(cy + reach) + 1);
    let mut moved = p.to_vec();
    for y in y0..y1 {
        for x in x0..x1 {
            let (u, v) = (x as f32 / (n - 1) as f32, y as f32 / (n - 1) as f32);
            let d = ((u - centre[0]).powi(2) + (v - centre[1]).powi(2)).sqrt() / radius;
            if d < 1.0 {
                let i = y * n + x;
                let dir = region.direction.map_or(normals[i], |d| Vec3::from(d).normalize());
                moved[i] += dir * (sign * region.amplitude * (1.0 - d * d).powi(2));
            }
        }
    }
    // Frames change one vertex beyond the displaced ones (central differences).
    let (fx0, fx1, fy0, fy1) = (x0.saturating_sub(1), (x1 + 1).min(n), y0.saturating_sub(1), (y1 + 1).min(n));
    let (nn, nt) = frames(&moved, n, fx0..fx1, fy0..fy1);
    let mut t = Target { name: name.to_string(), ..Default::default() };
    for y in fy0..fy1 {
        for x in fx0..fx1 {
            let i = y * n + x;
            let (dp, dn, dt) = (moved[i] - p[i], nn[i] - normals[i], nt[i] - tangents[i]);
            if dp != Vec3::ZERO || dn != Vec3::ZERO || dt != Vec3::ZERO {
                t.vertices.push(i as u32);
                t.positions.push(dp.to_array());
                t.normals.push(dn.to_array());
                t.tangents.push(dt.to_array());
            }
        }
    }
    // Row-major over the box is ascending vertex order.
    t
}

#[cfg(test)]
mod tests {
    use super::face_rig;

    #[test]
    fn the_rig_has_many_local_sparse_targets() {
        let face = face_rig("face", 64, 256);
        assert_eq!(face.targets.len(), 256);
        let n = face.base.len();
        for t in &face.targets {
            assert!(!t.is_empty(), "{} moves nothing", t.name);
            assert!(t.len() < n / 4, "{} touches {} of {n} vertices: not local", t.name, t.len());
            assert!(t.vertices.windows(2).all(|w| w[0] < w[1]), "{} vertices not ascending", t.name);
        }
        let mut names: Vec<_> = face.targets.iter().map(|t| t.name.clone()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 256, "target names are unique");
    }
}
