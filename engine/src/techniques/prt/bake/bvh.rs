//! A bounding volume hierarchy over the mesh's triangles, built top-down with the binned surface
//! area heuristic (Wald, "On fast construction of SAH-based bounding volume hierarchies", IEEE
//! RT 2007; object median where the SAH cannot bin), and the two queries the baker needs: any hit (is this direction blocked?) and the
//! closest hit (what does it see?).
//!
//! Written here rather than taken from a crate: the baker needs f64 arithmetic, barycentrics
//! and two-sided hits with its own degenerate-triangle rules, deterministic construction
//! (the same mesh gives the same tree, so ties between coplanar hits always resolve the same
//! way), and no `unsafe`; the few hundred lines are easier to check than a dependency's.

use super::triangle::{Aabb, Hit, Ray, Triangle};

/// Triangles per leaf below which a node is never split.
const MIN_SPLIT: usize = 4;
/// Above this a node is split even where the SAH would rather not: long triangles that overlap
/// each other's boxes (CAD cylinders, hair) make every split look no cheaper than a leaf, and a
/// leaf of a thousand of them costs every ray through it a thousand tests.
const MAX_LEAF: usize = 16;
/// Centroid bins per axis for the SAH sweep.
const BINS: usize = 16;
/// Below this depth the SAH decides; beyond it nodes are halved by index, so the depth stays
/// under `FORCED_DEPTH + log2(triangles)` ≤ 96 whatever the input, within `STACK`.
const FORCED_DEPTH: usize = 64;
const STACK: usize = 128;

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Interior (`count == 0`): index of the left child; the right one follows it.
    /// Leaf: the first triangle in `Bvh::tris`.
    first: u32,
    count: u32,
}

/// The hierarchy; triangles are stored in leaf order.
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Triangle>,
}

struct Prim {
    tri: Triangle,
    bounds: Aabb,
    centroid: [f64; 3],
}

fn prim(tri: Triangle) -> Prim {
    let mut bounds = Aabb::EMPTY;
    let corners = [tri.v0, add(tri.v0, tri.e1), add(tri.v0, tri.e2)];
    corners.iter().for_each(|&c| bounds.grow(c));
    let centroid = [0, 1, 2].map(|i| (corners[0][i] + corners[1][i] + corners[2][i]) / 3.0);
    Prim { tri, bounds, centroid }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn bounds_of(prims: &[Prim]) -> (Aabb, Aabb) {
    let (mut b, mut c) = (Aabb::EMPTY, Aabb::EMPTY);
    for p in prims {
        b.union(&p.bounds);
        c.grow(p.centroid);
    }
    (b, c)
}

/// The best SAH split of `prims` as (axis, bin boundary), or `None` when no split beats a leaf
/// or the centroids coincide.
fn sah_split(prims: &[Prim], centroids: &Aabb) -> Option<(usize, usize)> {
    let leaf_cost = prims.len() as f64;
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        let (lo, hi) = (centroids.min[axis], centroids.max[axis]);
        if hi <= lo {
            continue; // flat along this axis (centroids are finite: triangles were checked)
        }
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for p in prims {
            let b = bin_of(p.centroid[axis], lo, hi);
            bins[b].0.union(&p.bounds);
            bins[b].1 += 1;
        }
        // Sweep from the right, then from the left: cost of cutting after bin k.
        let mut right = [0.0; BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for k in (1..BINS).rev() {
            acc.union(&bins[k].0);
            n += bins[k].1;
            right[k - 1] = acc.half_area() * n as f64;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for k in 0..BINS - 1 {
            acc.union(&bins[k].0);
            n += bins[k].1;
            if n == 0 || n == prims.len() {
                continue;
            }
            let cost = acc.half_area() * n as f64 + right[k];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k));
            }
        }
    }
    let parent_area = bounds_of(prims).0.half_area();
    // SAH with unit traversal and intersection costs: split when 1 + cost/area < leaf cost.
    let worth = |cost: f64| parent_area <= 0.0 || 1.0 + cost / parent_area < leaf_cost || prims.len() > MAX_LEAF;
    best.filter(|(cost, _, _)| worth(*cost)).map(|(_, a, k)| (a, k))
}

/// The object median along the centroids' longest axis: the fallback split for a node the
/// SAH cannot bin (all centroids in one bin, or coinciding). Returns the left count.
fn median_split(prims: &mut [Prim], centroids: &Aabb) -> usize {
    let extent = [0, 1, 2].map(|i| centroids.max[i] - centroids.min[i]);
    let axis = (0..3).fold(0, |best, i| if extent[i] > extent[best] { i } else { best });
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    mid
}

fn bin_of(x: f64, lo: f64, hi: f64) -> usize {
    (((x - lo) / (hi - lo) * BINS as f64) as usize).min(BINS - 1)
}

/// Moves the prims whose centroid falls in bins ≤ `k` of `axis` to the front; returns how many.
fn partition(prims: &mut [Prim], axis: usize, k: usize, centroids: &Aabb) -> usize {
    let (lo, hi) = (centroids.min[axis], centroids.max[axis]);
    let mut left = 0;
    for i in 0..prims.len() {
        if bin_of(prims[i].centroid[axis], lo, hi) <= k {
            prims.swap(i, left);
            left += 1;
        }
    }
    left
}

impl Bvh {
    /// Builds over `triangles`; a triangle `Triangle::new` refused (zero area, non-finite) is
    /// simply not given here, since no ray can hit it.
    pub fn build(triangles: Vec<Triangle>) -> Self {
        let mut prims: Vec<Prim> = triangles.into_iter().map(prim).collect();
        let mut nodes = Vec::new();
        if prims.is_empty() {
            return Bvh { nodes, tris: Vec::new() };
        }
        nodes.push(Node { bounds: bounds_of(&prims).0, first: 0, count: prims.len() as u32 });
        // (node, depth); each entry is a leaf that may still be split.
        let mut work = vec![(0usize, 0usize)];
        while let Some((i, depth)) = work.pop() {
            let (start, count) = (nodes[i].first as usize, nodes[i].count as usize);
            if count <= MIN_SPLIT {
                continue;
            }
            let slice = &mut prims[start..start + count];
            let (_, centroids) = bounds_of(slice);
            let left = match (depth >= FORCED_DEPTH, sah_split(slice, &centroids)) {
                (true, _) => count / 2,
                (false, Some((axis, k))) => partition(slice, axis, k, &centroids),
                (false, None) if count > MAX_LEAF => median_split(slice, &centroids),
                (false, None) => continue,
            };
            let l = nodes.len();
            for (first, n) in [(start, left), (start + left, count - left)] {
                let b = bounds_of(&prims[first..first + n]).0;
                nodes.push(Node { bounds: b, first: first as u32, count: n as u32 });
            }
            nodes[i].first = l as u32;
            nodes[i].count = 0;
            work.push((l, depth + 1));
            work.push((l + 1, depth + 1));
        }
        Bvh { nodes, tris: prims.into_iter().map(|p| p.tri).collect() }
    }

    #[cfg(test)]
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Whether anything lies along `ray` within (0, t_max).
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        let mut found = false;
        self.walk(ray, t_max, |tri, _| {
            found = tri.intersect(ray, 0.0, t_max).is_some();
            found.then_some(0.0)
        });
        found
    }

    /// The nearest hit along `ray` within (0, t_max).
    pub fn closest(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        self.walk(ray, t_max, |tri, limit| {
            let h = tri.intersect(ray, 0.0, limit)?;
            best = Some(h);
            Some(h.t)
        });
        best
    }

    /// Depth-first traversal, nearer child first. `visit(tri, t_limit)` returns a new t limit
    /// when it accepted a hit (0 stops the walk: any-hit). Each box is tested once, when its
    /// parent is opened; the stack keeps its entry distance, so a node that a closer hit has
    /// since put out of reach is skipped without testing it again.
    fn walk(&self, ray: &Ray, t_max: f64, mut visit: impl FnMut(&Triangle, f64) -> Option<f64>) {
        let Some(t_root) = self.nodes.first().and_then(|n| n.bounds.hit(ray, 0.0, t_max)) else {
            return;
        };
        let mut limit = t_max;
        let mut stack = [(0u32, 0f64); STACK];
        stack[0] = (0, t_root);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (index, t_entry) = stack[top];
            if t_entry > limit {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                let tris = &self.tris[node.first as usize..(node.first + node.count) as usize];
                for tri in tris {
                    if let Some(t) = visit(tri, limit) {
                        limit = t;
                        if limit <= 0.0 {
                            return;
                        }
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let ta = self.nodes[a as usize].bounds.hit(ray, 0.0, limit);
            let tb = self.nodes[b as usize].bounds.hit(ray, 0.0, limit);
            // Push the farther child first so the nearer one is popped next.
            let (first, second) = match (ta, tb) {
                (Some(x), Some(y)) if y < x => (Some((a, x)), Some((b, y))),
                (Some(x), Some(y)) => (Some((b, y)), Some((a, x))),
                (x, y) => (x.map(|t| (a, t)), y.map(|t| (b, t))),
            };
            for entry in [first, second].into_iter().flatten() {
                stack[top] = entry;
                top += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::sampling::SplitMix64;
    use super::*;

    /// A soup of random triangles of very different sizes, some degenerate.
    fn soup(n: usize, rng: &mut SplitMix64) -> Vec<Triangle> {
        (0..n)
            .filter_map(|k| {
                let c = [0, 1, 2].map(|_| rng.next_f64() * 10.0 - 5.0);
                let s = 10f64.powf(rng.next_f64() * 3.0 - 2.0);
                let mut p = [[0.0; 3]; 3];
                for corner in &mut p {
                    *corner = [0, 1, 2].map(|i| c[i] + s * (rng.next_f64() - 0.5));
                }
                if k % 17 == 0 {
                    p[2] = p[1]; // zero area
                }
                Triangle::new(p, k as u32)
            })
            .collect()
    }

    fn random_ray(rng: &mut SplitMix64) -> Ray {
        let o = [0, 1, 2].map(|_| rng.next_f64() * 14.0 - 7.0);
        let z = rng.next_f64() * 2.0 - 1.0;
        let phi = rng.next_f64() * std::f64::consts::TAU;
        let r = (1.0 - z * z).sqrt();
        Ray::new(o, [r * phi.cos(), r * phi.sin(), z])
    }

    #[test]
    fn bvh_queries_agree_with_testing_every_triangle() {
        let mut rng = SplitMix64::for_vertex(11, 0);
        let tris = soup(600, &mut rng);
        assert!(tris.len() < 600, "the soup has degenerate triangles to drop");
        let bvh = Bvh::build(tris.clone());
        assert_eq!(bvh.triangle_count(), tris.len());
        let mut hits = 0;
        for _ in 0..2000 {
            let ray = random_ray(&mut rng);
            let brute = tris
                .iter()
                .filter_map(|t| t.intersect(&ray, 0.0, f64::INFINITY))
                .min_by(|a, b| a.t.total_cmp(&b.t));
            let got = bvh.closest(&ray, f64::INFINITY);
            assert_eq!(got.map(|h| (h.triangle, h.t)), brute.map(|h| (h.triangle, h.t)));
            assert_eq!(bvh.occluded(&ray, f64::INFINITY), brute.is_some());
            if let Some(b) = brute {
                hits += 1;
                assert!(!bvh.occluded(&ray, b.t * 0.999_999), "occluded before the first hit");
            }
        }
        assert!(hits > 200, "too few rays hit ({hits}) for the test to mean much");
    }

    #[test]
    fn axis_aligned_rays_along_box_faces_find_the_flat_triangles_they_cross() {
        // A flat quad in z = 0 (its box has zero thickness) hit by rays along ±z and rays that
        // start on its plane's slab boundaries.
        let quad = [
            Triangle::new([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]], 0).unwrap(),
            Triangle::new([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]], 1).unwrap(),
        ];
        let bvh = Bvh::build(quad.to_vec());
        let down = Ray::new([0.0, 0.5, 2.0], [0.0, 0.0, -1.0]); // on the x = 0 slab plane
        assert!((bvh.closest(&down, f64::INFINITY).unwrap().t - 2.0).abs() < 1e-15);
        let along = Ray::new([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0]); // in the quad's plane: parallel
        assert!(bvh.closest(&along, f64::INFINITY).is_none());
        assert!(Bvh::build(Vec::new()).closest(&down, f64::INFINITY).is_none());
    }

    #[test]
    fn a_pathological_stack_of_coincident_triangles_builds_and_traverses() {
        // 5000 identical triangles: the centroids coincide, so the SAH cannot bin them and the
        // median split halves them by index down to small leaves; the query still hits.
        let t = Triangle::new([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0).unwrap();
        let tris: Vec<Triangle> = (0..5000).map(|k| Triangle { id: k, ..t }).collect();
        let bvh = Bvh::build(tris);
        let largest = bvh.nodes.iter().map(|n| n.count as usize).max().unwrap();
        assert!(largest <= MAX_LEAF, "a leaf of {largest} triangles");
        let ray = Ray::new([0.2, 0.2, 1.0], [0.0, 0.0, -1.0]);
        assert!(bvh.closest(&ray, f64::INFINITY).is_some_and(|h| (h.t - 1.0).abs() < 1e-15));
    }
}

