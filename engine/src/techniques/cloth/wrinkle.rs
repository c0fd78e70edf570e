//! The wrinkle weight (the seed's DX10 geometry-shader cloth): each deformed triangle's area
//! against its bind-pose area, r = A / A_bind, with 1 / A_bind precomputed here; a triangle
//! whose bind area is below [`degenerate_area`] is marked (1 / A_bind = 0) and skipped, as is
//! one whose deformed ratio is not finite. Per vertex the pass accumulates (Σ r, count) over
//! the triangles that use it, in triangle order, into texel (v mod [`WIDTH`], v / WIDTH) of an
//! RGBA32F image; the cloth shader turns it into `clamp(gain · (1 − Σr / count), 0, 1)`, the
//! weight of the wrinkle normal map where the cloth compressed.
//!
//! The bind-pose adjacency (per vertex, its triangles, ascending) is built here once, for the
//! compute path. The f64 twin [`accumulate_f64`] scatters over the triangles instead and
//! computes every area, and the threshold, its own way (Heron, not the cross product).
#![deny(unsafe_code)]

/// Texels per row of the accumulation image.
pub const WIDTH: u32 = 256;

/// The accumulation image's extent for `vertices` vertices.
pub fn extent(vertices: usize) -> (u32, u32) {
    (WIDTH, (vertices as u32).div_ceil(WIDTH).max(1))
}

/// Bind areas below this are degenerate: 1e-9 of the squared diagonal of the mesh's bounds
/// (a triangle of that area is a sliver no rasteriser draws; its ratio would be noise).
pub fn degenerate_area(positions: &[[f32; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for p in positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c] as f64);
            hi[c] = hi[c].max(p[c] as f64);
        }
    }
    let d2: f64 = (0..3).map(|c| (hi[c] - lo[c]).max(0.0).powi(2)).sum();
    1e-9 * d2
}

fn area(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f64 {
    let e1 = [b[0] as f64 - a[0] as f64, b[1] as f64 - a[1] as f64, b[2] as f64 - a[2] as f64];
    let e2 = [c[0] as f64 - a[0] as f64, c[1] as f64 - a[1] as f64, c[2] as f64 - a[2] as f64];
    let x = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// Per triangle 1 / A_bind (f32, what the pass reads), 0 for degenerate bind triangles.
pub fn inverse_bind_areas(bind: &[[f32; 3]], indices: &[u32]) -> Vec<f32> {
    let eps = degenerate_area(bind);
    indices
        .chunks_exact(3)
        .map(|t| {
            let a = area(bind[t[0] as usize], bind[t[1] as usize], bind[t[2] as usize]);
            if a >= eps && a > 0.0 { (1.0 / a) as f32 } else { 0.0 }
        })
        .collect()
}

/// Per vertex, the triangles that use it (ascending), as CSR: `offsets[v]..offsets[v + 1]`
/// of `triangles`. A triangle using a vertex twice lists it once.
pub fn adjacency(vertices: usize, indices: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut per: Vec<Vec<u32>> = vec![Vec::new(); vertices];
    for (t, tri) in indices.chunks_exact(3).enumerate() {
        for &v in tri {
            let list = &mut per[v as usize];
            if list.last() != Some(&(t as u32)) {
                list.push(t as u32);
            }
        }
    }
    let mut offsets = Vec::with_capacity(vertices + 1);
    let mut triangles = Vec::new();
    offsets.push(0);
    for l in per {
        triangles.extend(l);
        offsets.push(triangles.len() as u32);
    }
    (offsets, triangles)
}

/// The f64 twin: per vertex (Σ r, count) over its non-degenerate triangles, deformed areas
/// from `deformed`. It shares none of the pass's CPU side ([`inverse_bind_areas`]): areas by
/// Kahan's stable form of Heron's formula from the three side lengths (not the cross product),
/// and the degeneracy threshold from its own bounding box (same definition: 1e-9 of the squared
/// diagonal).
pub fn accumulate_f64(bind: &[[f32; 3]], deformed: &[[f32; 3]], indices: &[u32]) -> Vec<(f64, u32)> {
    let eps = 1e-9 * squared_diagonal_f64(bind);
    let mut out = vec![(0.0, 0u32); bind.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let ab = heron_area_f64(bind[a], bind[b], bind[c]);
        if !(ab >= eps && ab > 0.0) {
            continue;
        }
        let r = heron_area_f64(deformed[a], deformed[b], deformed[c]) / ab;
        if !r.is_finite() {
            continue;
        }
        let mut seen = [usize::MAX; 3];
        for (k, v) in [a, b, c].into_iter().enumerate() {
            if seen[..k].contains(&v) {
                continue;
            }
            seen[k] = v;
            out[v].0 += r;
            out[v].1 += 1;
        }
    }
    out
}

/// |max − min|² summed over the axes of `positions`, in f64.
fn squared_diagonal_f64(positions: &[[f32; 3]]) -> f64 {
    (0..3)
        .map(|axis| {
            let values = positions.iter().map(|p| p[axis] as f64);
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            if hi >= lo { (hi - lo).powi(2) } else { 0.0 }
        })
        .sum()
}

/// A triangle's area from its side lengths a ≥ b ≥ c, as Kahan ("Miscalculating Area and
/// Angles of a Needle-like Triangle", 2014) orders Heron's formula so that slivers keep their
/// accuracy: ¼·√((a + (b + c))(c − (a − b))(c + (a − b))(a + (b − c))). A non-finite side
/// gives NaN (so the ratio is skipped, as the pass skips a non-finite one).
fn heron_area_f64(p: [f32; 3], q: [f32; 3], r: [f32; 3]) -> f64 {
    let side = |u: [f32; 3], v: [f32; 3]| (0..3).map(|k| (u[k] as f64 - v[k] as f64).powi(2)).sum::<f64>().sqrt();
    let mut s = [side(p, q), side(q, r), side(r, p)];
    if s.iter().any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    s.sort_by(|x, y| y.total_cmp(x));
    let [a, b, c] = s;
    let product = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    0.25 * product.max(0.0).sqrt()
}

/// The wrinkle weight of an accumulated (Σ r, count): where the cloth shrank (mean ratio below
/// 1) it rises with `gain`; 0 for a vertex without a usable triangle.
pub fn weight(sum: f64, count: u32, gain: f64) -> f64 {
    if count == 0 {
        return 0.0;
    }
    (gain * (1.0 - sum / count as f64)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adjacency_lists_each_triangle_once_per_vertex() {
        let (o, t) = adjacency(4, &[0, 1, 2, 2, 1, 3, 3, 3, 0]);
        assert_eq!(o, vec![0, 2, 4, 6, 8]);
        assert_eq!(&t[o[3] as usize..o[4] as usize], &[1, 2]);
    }

    #[test]
    fn degenerate_bind_triangles_are_marked() {
        let bind = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
        let inv = inverse_bind_areas(&bind, &[0, 1, 2, 0, 1, 3]);
        assert_eq!(inv, vec![2.0, 0.0]);
        let acc = accumulate_f64(&bind, &bind, &[0, 1, 2, 0, 1, 3]);
        assert_eq!(acc[3], (0.0, 0), "a vertex on degenerate triangles only gets nothing");
        assert_eq!(weight(acc[3].0, acc[3].1, 3.0), 0.0);
        assert_eq!(acc[0], (1.0, 1));
    }
}
