//! How the `morph` pass stores targets and finds the active ones.
//!
//! Vertices are split into blocks of [`BLOCK`] (one workgroup each). A target that moves any
//! vertex of a block has one *chunk* there: a 64-bit mask of the lanes it moves and the offset
//! of its deltas, one per set bit, so a target stores only the vertices it moves. Each frame the
//! host lists, per block, the chunks whose target's |weight| is above the skip threshold (in
//! target order); a lane finds its delta in a chunk with one popcount. A target with weight 0
//! is never visited: the work is the active chunks, not the targets.
//!
//! `Storage::Dense` (the bench's comparison) gives every target a full chunk in every block,
//! zeros included: the same shader then blends a dense target set.
#![deny(unsafe_code)]
use crate::geometry::morph::Target;

/// Vertices per block (the shader's workgroup size).
pub const BLOCK: usize = 64;

/// How target deltas are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Storage {
    /// Only the vertices each target moves.
    #[default]
    Sparse,
    /// Every vertex of every target (zeros included).
    Dense,
}

/// One target's deltas in one block (std430 `Chunk`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Chunk {
    pub target: u32,
    pub block: u32,
    /// Lanes moved: bit `l` of `mask[l / 32]`.
    pub mask: [u32; 2],
    /// Index of the chunk's first delta.
    pub offset: u32,
    pub pad: [u32; 3],
}

/// One vertex's deltas (std430 `Delta`: position, normal, tangent; w unused).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Delta {
    pub position: [f32; 4],
    pub normal: [f32; 4],
    pub tangent: [f32; 4],
}

/// A mesh's targets packed for the GPU.
#[derive(Clone, Debug, Default)]
pub struct Packed {
    pub chunks: Vec<Chunk>,
    pub deltas: Vec<Delta>,
    /// Per block, the range of `chunks` in it (ascending target).
    pub block_chunks: Vec<std::ops::Range<u32>>,
    pub vertex_count: u32,
}

impl Packed {
    pub fn new(targets: &[Target], vertex_count: usize, storage: Storage) -> Packed {
        let blocks = vertex_count.div_ceil(BLOCK);
        // Per block, per target: (lane, delta) pairs in lane order.
        type Lanes = Vec<(usize, Delta)>;
        let mut per_block: Vec<Vec<(u32, Lanes)>> = vec![Vec::new(); blocks];
        for (t, target) in targets.iter().enumerate() {
            let mut lanes: Vec<Lanes> = vec![Vec::new(); blocks];
            for (k, &v) in target.vertices.iter().enumerate() {
                let d = Delta { position: w0(target.positions[k]), normal: w0(target.normals[k]), tangent: w0(target.tangents[k]) };
                lanes[v as usize / BLOCK].push((v as usize % BLOCK, d));
            }
            for (b, mut l) in lanes.into_iter().enumerate() {
                if storage == Storage::Dense {
                    let lanes_in_block = BLOCK.min(vertex_count - b * BLOCK);
                    let mut full = vec![Delta::default(); lanes_in_block];
                    l.iter().for_each(|(lane, d)| full[*lane] = *d);
                    l = full.into_iter().enumerate().collect();
                }
                if !l.is_empty() {
                    per_block[b].push((t as u32, l));
                }
            }
        }
        let mut p = Packed { vertex_count: vertex_count as u32, ..Default::default() };
        for (b, list) in per_block.into_iter().enumerate() {
            let first = p.chunks.len() as u32;
            for (target, lanes) in list {
                let mut mask = [0u32; 2];
                lanes.iter().for_each(|(lane, _)| mask[lane / 32] |= 1 << (lane % 32));
                p.chunks.push(Chunk { target, block: b as u32, mask, offset: p.deltas.len() as u32, pad: [0; 3] });
                p.deltas.extend(lanes.into_iter().map(|(_, d)| d));
            }
            p.block_chunks.push(first..p.chunks.len() as u32);
        }
        p
    }

    pub fn blocks(&self) -> usize {
        self.block_chunks.len()
    }

    /// Words of the per-frame active list at most: a (start, count) header per block, then a
    /// (chunk, weight bits) pair per chunk.
    pub fn active_words(&self) -> usize {
        2 * self.blocks() + 2 * self.chunks.len()
    }

    /// This frame's active list into `out` (cleared first; `active_words` long at most):
    /// per block its (start, count), then its chunks whose target's |weight| > `skip`.
    /// Returns the chunks listed.
    pub fn active_into(&self, weights: &[f32], skip: f32, out: &mut Vec<u32>) -> u32 {
        out.clear();
        out.resize(2 * self.blocks(), 0);
        for (b, range) in self.block_chunks.iter().enumerate() {
            let start = out.len() as u32;
            for c in range.clone() {
                let w = weights.get(self.chunks[c as usize].target as usize).copied().unwrap_or(0.0);
                if is_active(w, skip) {
                    out.extend_from_slice(&[c, w.to_bits()]);
                }
            }
            out[2 * b] = start;
            out[2 * b + 1] = (out.len() as u32 - start) / 2;
        }
        ((out.len() - 2 * self.blocks()) / 2) as u32
    }
}

/// Whether a weight is blended: finite and |w| above the skip threshold (a NaN or infinite
/// weight from a broken animation is skipped rather than blended into every vertex it moves).
pub fn is_active(w: f32, skip: f32) -> bool {
    w.is_finite() && w.abs() > skip
}

fn w0([x, y, z]: [f32; 3]) -> [f32; 4] {
    [x, y, z, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(vertices: &[u32]) -> Target {
        let n = vertices.len();
        Target { name: "t".into(), vertices: vertices.to_vec(), positions: vertices.iter().map(|&v| [v as f32, 0.0, 0.0]).collect(), normals: vec![[0.0; 3]; n], tangents: vec![[0.0; 3]; n] }
    }

    #[test]
    fn sparse_chunks_hold_only_moved_vertices() {
        let p = Packed::new(&[target(&[1, 5, 70]), target(&[64, 65])], 130, Storage::Sparse);
        assert_eq!(p.blocks(), 3);
        assert_eq!(p.deltas.len(), 5);
        assert_eq!(p.chunks.len(), 3);
        assert_eq!(p.chunks[0].mask, [(1 << 1) | (1 << 5), 0]);
        // Block 1 holds target 0's lane 6 and target 1's lanes 0 and 1, in target order.
        assert_eq!(p.block_chunks[1], 1..3);
        assert_eq!((p.chunks[1].target, p.chunks[1].mask), (0, [1 << 6, 0]));
        assert_eq!(p.deltas[p.chunks[1].offset as usize].position[0], 70.0);
        let dense = Packed::new(&[target(&[1, 5, 70]), target(&[64, 65])], 130, Storage::Dense);
        assert_eq!(dense.deltas.len(), 2 * 130);
    }

    #[test]
    fn zero_weights_list_no_chunk() {
        let p = Packed::new(&[target(&[1, 5, 70]), target(&[64, 65])], 130, Storage::Sparse);
        let mut out = Vec::new();
        assert_eq!(p.active_into(&[0.0, 0.0], 1e-3, &mut out), 0);
        assert_eq!(out.len(), 6);
        assert_eq!(p.active_into(&[0.0, 0.5], 1e-3, &mut out), 1);
        assert_eq!(&out[2..4], &[out.len() as u32 - 2, 1]);
        assert_eq!(p.active_into(&[f32::NAN, 1.0], 1e-3, &mut out), 1, "a NaN weight is skipped");
        assert_eq!(p.active_into(&[f32::INFINITY, f32::NEG_INFINITY], 1e-3, &mut out), 0, "infinite weights are skipped");
    }
}
