//! The terrain mesh: the height map cut into square chunks, each drawn at a level of detail
//! chosen by its distance from the camera (level l keeps every 2^l-th grid point), with seams
//! stitched so no crack opens: on an edge shared with a coarser neighbour, every vertex that
//! the neighbour does not have is collapsed onto the neighbour's vertex before it, so both
//! sides of the edge end on exactly the same vertices (computed from the same samples by the
//! same formula, so bit for bit) and the collapsed triangles fan from the kept one.
#![deny(unsafe_code)]
use super::height::HeightMap;

/// The world extent of a terrain: `size` metres on a side, centred on the origin, heights
/// `base`..=`base` + `height` metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    pub size: f64,
    pub height: f64,
    pub base: f64,
}

/// One terrain vertex: position, normal and tangent from the height map's central differences
/// (so shared by neighbouring chunks bit for bit), the one UV set, and the vertex colour
/// (R bumpy snow, G bumpy rock, B smooth snow; `paint`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TerrainVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub tangent: [f32; 4],
    pub uv: [f32; 2],
    pub color: [f32; 4],
}

/// Chunks per side and grid cells per chunk side: `chunk_cells` = 2^k divides samples − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunking {
    pub chunks: usize,
    pub chunk_cells: usize,
}

impl Chunking {
    /// `chunk_cells` cells per chunk over a map of `samples` per side; None when it does not
    /// tile the map.
    pub fn new(samples: usize, chunk_cells: usize) -> Option<Self> {
        let cells = samples.checked_sub(1)?;
        (chunk_cells.is_power_of_two() && chunk_cells <= cells && cells % chunk_cells == 0).then(|| Chunking { chunks: cells / chunk_cells, chunk_cells })
    }

    /// The coarsest level: one quad per chunk.
    pub fn max_lod(&self) -> u32 {
        self.chunk_cells.trailing_zeros()
    }
}

/// Level of detail per chunk (row-major) for a camera at `eye` (x, z in metres): level l for a
/// chunk centre within `distance`·2^l (l = 0 nearest), capped at the coarsest level.
pub fn lods_for(c: Chunking, e: Extent, eye: [f64; 2], distance: f64) -> Vec<u32> {
    let step = e.size / c.chunks as f64;
    (0..c.chunks * c.chunks)
        .map(|k| {
            let centre = [((k % c.chunks) as f64 + 0.5) * step - 0.5 * e.size, ((k / c.chunks) as f64 + 0.5) * step - 0.5 * e.size];
            let d = ((centre[0] - eye[0]).powi(2) + (centre[1] - eye[1]).powi(2)).sqrt();
            let l = if d <= distance || !(distance > 0.0) { 0.0 } else { (d / distance).log2().floor() + 1.0 };
            (l as u32).min(c.max_lod())
        })
        .collect()
}

/// The mesh of every chunk, each chunk's triangles separately (for distance culling and
/// per-chunk shaders): vertices are shared within a chunk, and duplicated on chunk borders.
#[derive(Clone, Debug, Default)]
pub struct TerrainMesh {
    pub vertices: Vec<TerrainVertex>,
    /// Per chunk (row-major): its triangles' indices into `vertices`.
    pub chunks: Vec<Vec<u32>>,
}

/// World position of grid point (i, j).
fn position(map: &HeightMap, e: Extent, i: usize, j: usize) -> [f32; 3] {
    let last = (map.samples - 1) as f64;
    let x = (i as f64 / last - 0.5) * e.size;
    let z = (j as f64 / last - 0.5) * e.size;
    [x as f32, (e.base + map.at(i as isize, j as isize) as f64 * e.height) as f32, z as f32]
}

/// Normal and tangent (along +x, w = handedness +1) at grid point (i, j) from central
/// differences of the height map, in f64 (the generated normal map holds these normals).
pub fn frame(map: &HeightMap, e: Extent, i: usize, j: usize) -> ([f32; 3], [f32; 4]) {
    let (i, j) = (i as isize, j as isize);
    let cell = e.size / (map.samples - 1) as f64;
    let h = |a: isize, b: isize| map.at(a, b) as f64 * e.height;
    let dx = (h(i + 1, j) - h(i - 1, j)) / (2.0 * cell);
    let dz = (h(i, j + 1) - h(i, j - 1)) / (2.0 * cell);
    let n = glam::DVec3::new(-dx, 1.0, -dz).normalize();
    let t = glam::DVec3::new(1.0, dx, 0.0);
    let t = (t - n * n.dot(t)).normalize();
    (n.as_vec3().to_array(), t.as_vec3().extend(1.0).to_array())
}

/// Builds every chunk at its level `lods[k]` (row-major, `Chunking::chunks`² entries), with
/// each edge stitched to the coarser of the two chunks that share it, and vertex colours from
/// `paint` (normal, normalised height, grid point) → RGBA.
pub fn build(map: &HeightMap, e: Extent, c: Chunking, lods: &[u32], paint: &dyn Fn([f32; 3], f32, [usize; 2]) -> [f32; 4]) -> TerrainMesh {
    assert_eq!(lods.len(), c.chunks * c.chunks, "one level per chunk");
    let mut mesh = TerrainMesh::default();
    let lod = |cx: isize, cz: isize| -> Option<u32> {
        let n = c.chunks as isize;
        (cx >= 0 && cz >= 0 && cx < n && cz < n).then(|| lods[(cz * n + cx) as usize].min(c.max_lod()))
    };
    for cz in 0..c.chunks {
        for cx in 0..c.chunks {
            let own = lod(cx as isize, cz as isize).unwrap_or(0);
            // The step each edge must end on: the coarser of this chunk and the neighbour.
            let edge = |dx: isize, dz: isize| 1usize << lod(cx as isize + dx, cz as isize + dz).unwrap_or(own).max(own);
            let steps = Steps { own: 1 << own, west: edge(-1, 0), east: edge(1, 0), north: edge(0, -1), south: edge(0, 1) };
            let tris = chunk(map, e, c, [cx, cz], steps, paint, &mut mesh.vertices);
            mesh.chunks.push(tris);
        }
    }
    mesh
}

/// A chunk's own grid step and the step each of its edges must end on (x − / x + / z − / z +).
#[derive(Clone, Copy)]
struct Steps {
    own: usize,
    west: usize,
    east: usize,
    north: usize,
    south: usize,
}

/// One chunk's vertices (appended) and triangles.
fn chunk(map: &HeightMap, e: Extent, c: Chunking, at: [usize; 2], s: Steps, paint: &dyn Fn([f32; 3], f32, [usize; 2]) -> [f32; 4], out: &mut Vec<TerrainVertex>) -> Vec<u32> {
    let n = c.chunk_cells / s.own; // quads per side
    let base = out.len() as u32;
    let (i0, j0) = (at[0] * c.chunk_cells, at[1] * c.chunk_cells);
    for b in 0..=n {
        for a in 0..=n {
            let (i, j) = (i0 + a * s.own, j0 + b * s.own);
            let (normal, tangent) = frame(map, e, i, j);
            let last = (map.samples - 1) as f32;
            let h = map.at(i as isize, j as isize);
            out.push(TerrainVertex { position: position(map, e, i, j), normal, tangent, uv: [i as f32 / last, j as f32 / last], color: paint(normal, h, [i, j]) });
        }
    }
    // A vertex on an edge that the coarser neighbour lacks collapses onto the one before it
    // along that edge (a multiple of the edge's step, in grid cells from the chunk's corner).
    let snap = |a: usize, b: usize| -> (usize, usize) {
        let down = |v: usize, step: usize| (v * s.own) / step * step / s.own;
        let (mut a2, mut b2) = (a, b);
        if b == 0 {
            a2 = down(a2, s.north);
        } else if b == n {
            a2 = down(a2, s.south);
        }
        if a == 0 {
            b2 = down(b2, s.west);
        } else if a == n {
            b2 = down(b2, s.east);
        }
        (a2, b2)
    };
    let index = |a: usize, b: usize| {
        let (a, b) = snap(a, b);
        base + (b * (n + 1) + a) as u32
    };
    let mut tris = Vec::with_capacity(n * n * 6);
    for b in 0..n {
        for a in 0..n {
            // Counter-clockwise seen from above (+y): x right, z towards the viewer.
            let (p00, p10, p01, p11) = (index(a, b), index(a + 1, b), index(a, b + 1), index(a + 1, b + 1));
            for t in [[p00, p01, p11], [p00, p11, p10]] {
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    tris.extend_from_slice(&t);
                }
            }
        }
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::super::height::{generate, NoiseParams};
    use super::*;
    use std::collections::HashMap;

    const E: Extent = Extent { size: 400.0, height: 60.0, base: 0.0 };

    fn map() -> HeightMap {
        generate(&NoiseParams { seed: 11, octaves: 5, frequency: 2.0, ridged: true }, 129)
    }

    fn plain(_: [f32; 3], _: f32, _: [usize; 2]) -> [f32; 4] {
        [0.0; 4]
    }

    fn key(p: [f32; 3]) -> [u32; 3] {
        p.map(f32::to_bits)
    }

    /// Every edge of every triangle, by its end points' bits, with how many triangles use it.
    fn edge_counts(mesh: &TerrainMesh) -> HashMap<([u32; 3], [u32; 3]), usize> {
        let mut edges = HashMap::new();
        for tris in &mesh.chunks {
            for t in tris.chunks_exact(3) {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    let (pa, pb) = (key(mesh.vertices[a as usize].position), key(mesh.vertices[b as usize].position));
                    *edges.entry(if pa < pb { (pa, pb) } else { (pb, pa) }).or_insert(0) += 1;
                }
            }
        }
        edges
    }

    fn on_border(p: [u32; 3]) -> bool {
        let half = (0.5 * E.size) as f32;
        let (x, z) = (f32::from_bits(p[0]), f32::from_bits(p[2]));
        x.abs() == half || z.abs() == half
    }

    /// Watertight across LOD seams: every edge inside the terrain is used by exactly two
    /// triangles (a crack or T-junction leaves an edge used once), for random levels that
    /// differ by up to the whole range between neighbours.
    #[test]
    fn chunks_at_mixed_levels_leave_no_crack() {
        let m = map();
        let c = Chunking::new(m.samples, 16).unwrap();
        let mut rng = crate::rng::XorShift64(99);
        for round in 0..20 {
            let lods: Vec<u32> = (0..c.chunks * c.chunks).map(|_| rng.next_u32() % (c.max_lod() + 1)).collect();
            let mesh = build(&m, E, c, &lods, &plain);
            for ((a, b), n) in edge_counts(&mesh) {
                let border = on_border(a) && on_border(b) && (f32::from_bits(a[0]) == f32::from_bits(b[0]) || f32::from_bits(a[2]) == f32::from_bits(b[2]));
                assert!(n == 2 || (n == 1 && border), "round {round}: edge {:?}-{:?} used by {n} triangles (levels {lods:?})", a.map(f32::from_bits), b.map(f32::from_bits));
            }
        }
    }

    /// The vertices both neighbours put on a shared edge are the same, bit for bit.
    #[test]
    fn shared_edge_vertices_match_bit_for_bit() {
        let m = map();
        let c = Chunking::new(m.samples, 16).unwrap();
        let lods: Vec<u32> = (0..c.chunks * c.chunks).map(|k| ((k % c.chunks) as u32 + (k / c.chunks) as u32) % (c.max_lod() + 1)).collect();
        let mesh = build(&m, E, c, &lods, &plain);
        let used = |k: usize| -> Vec<TerrainVertex> {
            let mut v: Vec<TerrainVertex> = mesh.chunks[k].iter().map(|&i| mesh.vertices[i as usize]).collect();
            v.dedup();
            v
        };
        let step = (E.size / c.chunks as f64) as f32;
        for k in 0..c.chunks * c.chunks {
            let right = k + 1;
            if (k + 1) % c.chunks == 0 {
                continue;
            }
            let x_edge = ((k % c.chunks + 1) as f32) * step - (0.5 * E.size) as f32;
            let mut mine: Vec<[u32; 3]> = used(k).iter().filter(|v| v.position[0] == x_edge).map(|v| key(v.position)).collect();
            let mut theirs: Vec<[u32; 3]> = used(right).iter().filter(|v| v.position[0] == x_edge).map(|v| key(v.position)).collect();
            mine.sort();
            mine.dedup();
            theirs.sort();
            theirs.dedup();
            assert!(!mine.is_empty());
            assert_eq!(mine, theirs, "chunks {k} and {right} (levels {} and {})", lods[k], lods[right]);
        }
    }

    #[test]
    fn level_of_detail_grows_with_distance_and_level_zero_is_the_full_grid() {
        let m = map();
        let c = Chunking::new(m.samples, 16).unwrap();
        let lods = lods_for(c, E, [-200.0, -200.0], 60.0);
        assert_eq!(lods[0], 0, "the chunk at the camera is full detail");
        assert_eq!(lods[c.chunks * c.chunks - 1], c.max_lod().min(lods[c.chunks * c.chunks - 1]));
        for k in 1..c.chunks {
            assert!(lods[k] >= lods[k - 1], "along the first row, farther chunks are coarser: {lods:?}");
        }
        let full = build(&m, E, c, &vec![0; c.chunks * c.chunks], &plain);
        let tris: usize = full.chunks.iter().map(|t| t.len() / 3).sum();
        assert_eq!(tris, 2 * 128 * 128);
        let coarse = build(&m, E, c, &lods, &plain);
        assert!(coarse.chunks.iter().map(|t| t.len() / 3).sum::<usize>() < tris / 2);
    }

    #[test]
    fn normals_are_unit_and_face_up_and_tangents_are_perpendicular() {
        let m = map();
        let c = Chunking::new(m.samples, 32).unwrap();
        let mesh = build(&m, E, c, &vec![0; c.chunks * c.chunks], &plain);
        for v in &mesh.vertices {
            let n = glam::Vec3::from(v.normal);
            let t = glam::Vec3::from_slice(&v.tangent[..3]);
            assert!((n.length() - 1.0).abs() < 1e-6 && n.y > 0.0, "{v:?}");
            assert!(n.dot(t).abs() < 1e-5 && (t.length() - 1.0).abs() < 1e-6, "{v:?}");
        }
    }
}
