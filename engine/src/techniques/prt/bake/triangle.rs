//! Ray–triangle and ray–box tests in f64, written so that degenerate input gives "no hit",
//! never NaN.
// The negated comparisons are the NaN handling: `!(x > y)` is true for a NaN x.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// A ray: origin and unit direction, with the reciprocal direction precomputed for box tests.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: [f64; 3],
    pub dir: [f64; 3],
    /// 1/dir per axis; ±∞ where a component is (±)0.
    pub inv_dir: [f64; 3],
}

impl Ray {
    pub fn new(origin: [f64; 3], dir: [f64; 3]) -> Self {
        Ray { origin, dir, inv_dir: dir.map(|d| 1.0 / d) }
    }
}

/// Where a ray meets a triangle: distance and the barycentrics (u, v) of vertices 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub u: f64,
    pub v: f64,
    /// Index of the triangle in the mesh's index list (triangle k = indices[3k..3k+3]).
    pub triangle: u32,
}

/// A triangle prepared for Möller–Trumbore: v0 and the two edges from it.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    pub v0: [f64; 3],
    pub e1: [f64; 3],
    pub e2: [f64; 3],
    /// |e1 × e2| (twice the area), the scale of `det` for this triangle.
    pub area2: f64,
    pub id: u32,
}

/// Barycentric slack on each edge: a ray through a shared edge is tested against both triangles
/// in floating point, and without slack it can slip between them (Möller–Trumbore is not
/// watertight). 1e-9 of a triangle grows it by far less than any modelled detail.
const EDGE_SLACK: f64 = 1e-9;

/// Rays within this angle (radians, as sin) of a triangle's plane count as parallel to it:
/// |det| = |dir · (e1 × e2)| ≤ PARALLEL·|e1 × e2|. Below it, 1/det amplifies rounding into
/// barycentrics with no correct digits.
const PARALLEL: f64 = 1e-12;

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

impl Triangle {
    /// `None` for a triangle that no ray can hit: zero area (collinear or repeated corners)
    /// or a non-finite corner.
    pub fn new(p: [[f64; 3]; 3], id: u32) -> Option<Self> {
        let e1 = sub(p[1], p[0]);
        let e2 = sub(p[2], p[0]);
        let n = cross(e1, e2);
        let area2 = dot(n, n).sqrt();
        (area2.is_finite() && area2 > 0.0).then_some(Triangle { v0: p[0], e1, e2, area2, id })
    }

    /// Möller & Trumbore, "Fast, minimum storage ray/triangle intersection", JGT 2(1), 1997:
    /// both faces count (occlusion is two-sided). A hit needs t in (t_min, t_max). Every test
    /// is written as "!(good)" so that a NaN fails it.
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        let p = cross(ray.dir, self.e2);
        let det = dot(self.e1, p);
        if !(det.abs() > PARALLEL * self.area2) {
            return None;
        }
        let inv = 1.0 / det;
        let s = sub(ray.origin, self.v0);
        let u = dot(s, p) * inv;
        if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
            return None;
        }
        let q = cross(s, self.e1);
        let v = dot(ray.dir, q) * inv;
        if !(v >= -EDGE_SLACK && u + v <= 1.0 + EDGE_SLACK) {
            return None;
        }
        let t = dot(self.e2, q) * inv;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some(Hit { t, u, v, triangle: self.id })
    }
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };

    pub fn grow(&mut self, p: [f64; 3]) {
        for i in 0..3 {
            self.min[i] = self.min[i].min(p[i]);
            self.max[i] = self.max[i].max(p[i]);
        }
    }

    pub fn union(&mut self, b: &Aabb) {
        self.grow(b.min);
        self.grow(b.max);
    }

    /// Half the surface area (the SAH only compares areas, so the factor 2 is dropped).
    pub fn half_area(&self) -> f64 {
        let d = sub(self.max, self.min);
        if d.iter().any(|x| !(*x >= 0.0)) {
            return 0.0;
        }
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }

    /// The slab test (Williams et al., "An efficient and robust ray–box intersection
    /// algorithm", JGT 10(1), 2005: 1/0 = ±∞ makes a parallel axis an infinite slab or an empty
    /// one). Returns the entry distance if the ray meets the closed box within [t_min, t_max].
    /// The one NaN, 0·∞ from an origin on a slab plane with a parallel direction, is taken as
    /// "inside that slab", so a ray along a box face still reaches what lies in it.
    pub fn hit(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<f64> {
        let (mut lo, mut hi) = (t_min, t_max);
        for i in 0..3 {
            let t0 = (self.min[i] - ray.origin[i]) * ray.inv_dir[i];
            let t1 = (self.max[i] - ray.origin[i]) * ray.inv_dir[i];
            let (near, far) = if t0 <= t1 {
                (t0, t1)
            } else if t1 < t0 {
                (t1, t0)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            lo = lo.max(near);
            hi = hi.min(far);
        }
        (lo <= hi).then_some(lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_triangle() -> Triangle {
        Triangle::new([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0).unwrap()
    }

    #[test]
    fn ray_through_the_triangle_hits_at_its_barycentrics_from_either_side() {
        let tri = unit_triangle();
        for (oz, dz) in [(1.0, -1.0), (-2.0, 1.0)] {
            let hit = tri.intersect(&Ray::new([0.25, 0.5, oz], [0.0, 0.0, dz]), 0.0, f64::INFINITY).unwrap();
            assert!((hit.t - oz.abs()).abs() < 1e-15 && (hit.u - 0.25).abs() < 1e-15 && (hit.v - 0.5).abs() < 1e-15, "{hit:?}");
        }
        assert!(tri.intersect(&Ray::new([0.8, 0.8, 1.0], [0.0, 0.0, -1.0]), 0.0, f64::INFINITY).is_none());
        assert!(tri.intersect(&Ray::new([0.2, 0.2, 1.0], [0.0, 0.0, -1.0]), 0.0, 0.5).is_none(), "beyond t_max");
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_parallel_rays_miss_without_nan() {
        assert!(Triangle::new([[0.0; 3], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]], 0).is_none(), "collinear");
        assert!(Triangle::new([[1.0; 3], [1.0; 3], [1.0; 3]], 0).is_none(), "a point");
        assert!(Triangle::new([[0.0; 3], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]], 0).is_none(), "NaN corner");
        let tri = unit_triangle();
        // In the plane, through the triangle, and parallel to it just above.
        for (o, d) in [([-1.0, 0.25, 0.0], [1.0, 0.0, 0.0]), ([-1.0, 0.25, 1e-3], [1.0, 0.0, 0.0])] {
            assert!(tri.intersect(&Ray::new(o, d), 0.0, f64::INFINITY).is_none());
        }
        // A needle triangle 1e-300 wide: det underflows relative to nothing sensible; no NaN hit.
        if let Some(needle) = Triangle::new([[0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-300, 0.0]], 1) {
            let h = needle.intersect(&Ray::new([0.5, 0.0, 1.0], [0.0, 0.0, -1.0]), 0.0, f64::INFINITY);
            assert!(h.is_none_or(|h| h.t.is_finite() && h.u.is_finite() && h.v.is_finite()), "{h:?}");
        }
    }

    #[test]
    fn box_test_handles_axis_parallel_rays_starting_on_a_slab_plane() {
        let b = Aabb { min: [0.0; 3], max: [1.0; 3] };
        // Origin on the x = 0 plane, direction with zero x: 0·∞ = NaN in a naive slab test.
        let r = Ray::new([0.0, 0.5, -1.0], [0.0, 0.0, 1.0]);
        assert_eq!(b.hit(&r, 0.0, f64::INFINITY), Some(1.0));
        let miss = Ray::new([2.0, 0.5, -1.0], [0.0, 0.0, 1.0]);
        assert_eq!(b.hit(&miss, 0.0, f64::INFINITY), None);
        assert_eq!(b.hit(&r, 0.0, 0.5), None, "box beyond t_max");
    }
}
