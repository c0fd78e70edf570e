//! The ice's reflection of the hero: N rays in a cone around the reflection vector against
//! the hero's world-space oriented bounding box; the fraction that hit lerps in her colour.
//! The rays follow a Fibonacci spiral over the cone's cap (equal solid angle per ray), so N rays
//! stratify it; `hit_fraction_f64` is the twin of the shader's `ice_hit_fraction`.
#![deny(unsafe_code)]
use super::slab::slab_f64;
use glam::{DMat3, DVec3};

/// The hero's box: centre, unit axes (columns) and half extents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    pub centre: DVec3,
    pub axes: DMat3,
    pub half: DVec3,
}

impl Obb {
    /// Whether the ray o + t·d (t ≥ 0) meets the box.
    pub fn hit(&self, o: DVec3, d: DVec3) -> bool {
        let to_box = self.axes.transpose();
        slab_f64(to_box * (o - self.centre), to_box * d, -self.half, self.half).is_some()
    }
}

/// The golden angle, 2π(1 − 1/φ).
const GOLDEN: f64 = 2.399_963_229_728_653;

/// Ray k of `n` in the cone of half-angle acos(`cos_half`) around unit `axis`: cos θ uniform
/// over the cap's solid angle at the stratum centre (k + ½)/n, φ by the golden angle.
pub fn cone_ray_f64(axis: DVec3, cos_half: f64, k: u32, n: u32) -> DVec3 {
    let cos_t = 1.0 - (k as f64 + 0.5) / n as f64 * (1.0 - cos_half);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = GOLDEN * k as f64;
    let (t, b) = basis(axis);
    (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t).normalize()
}

/// An orthonormal tangent pair for unit `n` (Duff et al. 2017, branchless up to the sign).
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x), DVec3::new(b, s + n.y * n.y * a, -n.y))
}

/// The fraction of the `n` cone rays from `o` that hit the box.
pub fn hit_fraction_f64(obb: &Obb, o: DVec3, axis: DVec3, cos_half: f64, n: u32) -> f64 {
    (0..n).filter(|&k| obb.hit(o, cone_ray_f64(axis, cos_half, k, n))).count() as f64 / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_rays_are_unit_and_inside_the_cone() {
        for axis in [DVec3::Z, -DVec3::Z, DVec3::new(0.3, -0.8, 0.52).normalize(), DVec3::X] {
            for k in 0..32 {
                let r = cone_ray_f64(axis, 0.9, k, 32);
                assert!((r.length() - 1.0).abs() < 1e-12 && r.dot(axis) >= 0.9 - 1e-12, "{axis} {k}: {r}");
            }
        }
    }

    #[test]
    fn a_box_around_the_origin_is_hit_by_every_ray_and_one_behind_by_none() {
        let obb = Obb { centre: DVec3::new(0.0, 0.0, 5.0), axes: DMat3::IDENTITY, half: DVec3::splat(1.0) };
        assert_eq!(hit_fraction_f64(&obb, DVec3::ZERO, DVec3::Z, 0.999, 12), 1.0);
        assert_eq!(hit_fraction_f64(&obb, DVec3::ZERO, -DVec3::Z, 0.9, 12), 0.0);
        let inside = Obb { centre: DVec3::ZERO, ..obb };
        assert_eq!(hit_fraction_f64(&inside, DVec3::ZERO, DVec3::Y, 0.5, 12), 1.0);
    }
}
