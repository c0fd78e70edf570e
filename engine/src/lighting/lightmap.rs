//! Light maps: a procedural test room with a light-map UV set, and an f64 bake of its direct
//! irradiance from a point light. The room is convex, so nothing occludes the light and the
//! bake is exact: E = I · cos θ / d² (inverse-square law, Lambert's cosine law).
use crate::mesh::{MeshData, Vertex};
use glam::DVec3;

/// Light-map tiles: a 3 × 2 atlas; the room's five faces use the first five.
const COLS: usize = 3;
const ROWS: usize = 2;

/// One face of the room: its centre, two edge vectors spanning it (u and v direction, full
/// length), and its inward normal.
#[derive(Clone, Copy, Debug)]
struct Face {
    origin: DVec3,
    du: DVec3,
    dv: DVec3,
    normal: DVec3,
}

/// The room's faces (open towards +z, where the camera stands): floor, ceiling, left, right, back.
fn faces(size: f64) -> [Face; 5] {
    let h = 0.5 * size;
    let (x, y, z) = (DVec3::X * size, DVec3::Y * size, DVec3::Z * size);
    [
        Face { origin: DVec3::new(-h, -h, -h), du: x, dv: z, normal: DVec3::Y },
        Face { origin: DVec3::new(-h, h, h), du: x, dv: -z, normal: -DVec3::Y },
        Face { origin: DVec3::new(-h, -h, h), du: -z, dv: y, normal: DVec3::X },
        Face { origin: DVec3::new(h, -h, -h), du: z, dv: y, normal: -DVec3::X },
        Face { origin: DVec3::new(-h, -h, -h), du: x, dv: y, normal: DVec3::Z },
    ]
}

/// The atlas rectangle of tile `k` (u0, v0, width, height), inset by one texel of a
/// `w` × `h` map so bilinear filtering never reaches a neighbouring tile.
fn tile(k: usize, w: usize, h: usize) -> (f64, f64, f64, f64) {
    let (tw, th) = (1.0 / COLS as f64, 1.0 / ROWS as f64);
    let (mu, mv) = (1.0 / w as f64, 1.0 / h as f64);
    ((k % COLS) as f64 * tw + mu, (k / COLS) as f64 * th + mv, tw - 2.0 * mu, th - 2.0 * mv)
}

/// The room as a mesh whose faces wind counter-clockwise seen from inside, with light-map UVs
/// for a `w` × `h` map.
pub fn room(size: f32, w: usize, h: usize) -> MeshData {
    let mut m = MeshData::default();
    for (k, f) in faces(size as f64).iter().enumerate() {
        let (u0, v0, tw, th) = tile(k, w, h);
        let base = m.vertices.len() as u32;
        for (a, b) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            let p = f.origin + f.du * a + f.dv * b;
            let uv1 = [(u0 + a * tw) as f32, (v0 + b * th) as f32];
            m.vertices.push(Vertex { position: p.as_vec3().to_array(), normal: f.normal.as_vec3().to_array(), uv1 });
        }
        // Counter-clockwise about the inward normal.
        let ccw = f.du.cross(f.dv).dot(f.normal) > 0.0;
        let quad = if ccw { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
        m.indices.extend(quad.iter().map(|i| base + i));
    }
    m
}

/// Bakes a `w` × `h` light map (RGB, row-major, top row first, matching EXR) of the direct
/// irradiance from a point light of `intensity` (per channel) at `light`. Texels around a tile
/// take the value at the nearest point of its face, so filtering at tile edges stays on the
/// face. Texels no face uses stay black.
pub fn bake_point_light_f64(size: f64, light: DVec3, intensity: [f64; 3], w: usize, h: usize) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; w * h];
    for (k, f) in faces(size).iter().enumerate() {
        let (u0, v0, tw, th) = tile(k, w, h);
        let (ci, ri) = (k % COLS, k / COLS);
        for j in ri * h / ROWS..(ri + 1) * h / ROWS {
            for i in ci * w / COLS..(ci + 1) * w / COLS {
                let (u, v) = ((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
                let a = ((u - u0) / tw).clamp(0.0, 1.0);
                let b = ((v - v0) / th).clamp(0.0, 1.0);
                let p = f.origin + f.du * a + f.dv * b;
                let to_light = light - p;
                let d2 = to_light.length_squared();
                let cos = (to_light.dot(f.normal) / d2.sqrt()).max(0.0);
                out[j * w + i] = intensity.map(|c| c * cos / d2);
            }
        }
    }
    out
}

/// A light map holding one constant per face (floor, ceiling, left, right, back): tests use it
/// to check that each face samples its own tile.
pub fn constant_tiles(colors: [[f64; 3]; 5], w: usize, h: usize) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; w * h];
    for (k, c) in colors.iter().enumerate() {
        let (ci, ri) = (k % COLS, k / COLS);
        for j in ri * h / ROWS..(ri + 1) * h / ROWS {
            for i in ci * w / COLS..(ci + 1) * w / COLS {
                out[j * w + i] = *c;
            }
        }
    }
    out
}

/// Writes a light map as a linear float EXR (top row first).
pub fn write_exr(path: &std::path::Path, texels: &[[f64; 3]], w: usize, h: usize) -> Result<(), String> {
    exr::prelude::write_rgb_file(path, w, h, |x, y| {
        let p = texels[y * w + x];
        (p[0] as f32, p[1] as f32, p[2] as f32)
    })
    .map_err(|e| format!("{}: cannot write light map: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_point_inwards_and_wind_counter_clockwise_inside() {
        let m = room(4.0, 96, 64);
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(m.vertices[i as usize].position));
            let n = glam::Vec3::from(m.vertices[t[0] as usize].normal);
            assert!((b - a).cross(c - a).dot(n) > 0.0, "a triangle winds the wrong way");
            // Inward: the normal points towards the room's centre.
            assert!((-a).dot(n) > 0.0);
        }
    }

    #[test]
    fn bake_follows_the_inverse_square_and_cosine_laws() {
        let (w, h) = (96, 64);
        let map = bake_point_light_f64(4.0, DVec3::new(0.0, 1.0, 0.0), [10.0; 3], w, h);
        // The floor tile's centre texel: the floor point below the light, 3 units away, facing it.
        let (u0, v0, tw, th) = tile(0, w, h);
        let (i, j) = (((u0 + 0.5 * tw) * w as f64) as usize, ((v0 + 0.5 * th) * h as f64) as usize);
        let p = DVec3::new(-2.0, -2.0, -2.0) + DVec3::new(4.0, 0.0, 0.0) * (((i as f64 + 0.5) / w as f64 - u0) / tw) + DVec3::new(0.0, 0.0, 4.0) * (((j as f64 + 0.5) / h as f64 - v0) / th);
        let d = DVec3::new(0.0, 1.0, 0.0) - p;
        let want = 10.0 * (d.y / d.length()) / d.length_squared();
        assert!((map[j * w + i][0] - want).abs() < 1e-12 * want, "{} vs {want}", map[j * w + i][0]);
        assert!(map.iter().all(|t| t.iter().all(|x| x.is_finite() && *x >= 0.0)));
        // The sixth tile is unused.
        let (u5, v5) = ((2.5 / 3.0 * w as f64) as usize, (0.75 * h as f64) as usize);
        assert_eq!(map[v5 * w + u5], [0.0; 3]);
    }
}
