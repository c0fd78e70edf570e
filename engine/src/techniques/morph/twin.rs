//! The f64 CPU twin of the `morph` pass: the blend computed straight from the targets' own
//! lists (not the GPU packing: chunks, masks and the active list are the GPU path's and are
//! not used here), in f64.
#![deny(unsafe_code)]
use crate::geometry::morph::Target;

/// One blended vertex in f64.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Blended {
    pub position: [f64; 3],
    pub normal: [f64; 3],
    pub tangent: [f64; 3],
    /// The blend before normalising (for error bounds): base + Σ w·δ of normals, tangents.
    pub normal_sum: [f64; 3],
    pub tangent_sum: [f64; 3],
}

/// Every vertex blended: `base + Σ w_t·δ_t` over the targets whose weight is finite with
/// |weight| above `skip` (the pass's rule), normals and tangents normalised (kept as the base where the sum is 0).
/// `base` is (position, normal, tangent xyz) per vertex.
pub fn blend_f64(base: &[([f32; 3], [f32; 3], [f32; 3])], targets: &[Target], weights: &[f32], skip: f32) -> Vec<Blended> {
    let mut out: Vec<Blended> = base
        .iter()
        .map(|(p, n, t)| Blended { position: p.map(f64::from), normal_sum: n.map(f64::from), tangent_sum: t.map(f64::from), ..Default::default() })
        .collect();
    for (target, &w) in targets.iter().zip(weights) {
        if !(w.is_finite() && w.abs() > skip) {
            continue;
        }
        let w = w as f64;
        for (k, &v) in target.vertices.iter().enumerate() {
            let o = &mut out[v as usize];
            for c in 0..3 {
                o.position[c] += w * target.positions[k][c] as f64;
                o.normal_sum[c] += w * target.normals[k][c] as f64;
                o.tangent_sum[c] += w * target.tangents[k][c] as f64;
            }
        }
    }
    for (o, (_, n, t)) in out.iter_mut().zip(base) {
        o.normal = unit_or(o.normal_sum, n.map(f64::from));
        o.tangent = unit_or(o.tangent_sum, t.map(f64::from));
    }
    out
}

fn unit_or(v: [f64; 3], fallback: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 && l.is_finite() { v.map(|x| x / l) } else { fallback }
}
