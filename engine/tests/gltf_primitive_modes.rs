//! Every primitive mode, on the glTF-Asset-Generator's Mesh_PrimitiveMode set (Debian's
//! assimp-testmodels): the triangle modes load as triangle lists of the right winding, and
//! points and lines (modes 0–3, with and without indices) are refused with one line that names
//! the file, the mesh and the mode. Nothing draws points or lines, and a file that loads but
//! draws nothing is the failure this set once showed (issue 26, item 11).

#[path = "assets/util.rs"]
mod util;

use std::path::{Path, PathBuf};

use util::*;
use whiteout_engine::assets::*;

const SET: &str = "glTF-Asset-Generator/Mesh_PrimitiveMode";

/// What one model must give.
enum Outcome {
    /// Loads as this many triangles over this many POSITION elements.
    Triangles { triangles: usize, positions: usize },
    /// Refused: the mode's glTF name.
    Refused(&'static str),
}
use Outcome::*;

/// The set's README table: model, its `mode` in the JSON, and the outcome. Each model is a
/// unit quad in z = 0 facing +Z (or, for points, a grid of 1024 points in it).
const MODELS: [(usize, u32, Outcome); 16] = [
    (0, 0, Refused("POINTS")),
    (1, 1, Refused("LINES")),
    (2, 2, Refused("LINE_LOOP")),
    (3, 3, Refused("LINE_STRIP")),
    (4, 5, Triangles { triangles: 2, positions: 4 }),
    (5, 6, Triangles { triangles: 2, positions: 4 }),
    (6, 4, Triangles { triangles: 2, positions: 6 }),
    (7, 0, Refused("POINTS")),
    (8, 1, Refused("LINES")),
    (9, 2, Refused("LINE_LOOP")),
    (10, 3, Refused("LINE_STRIP")),
    (11, 5, Triangles { triangles: 2, positions: 4 }),
    (12, 6, Triangles { triangles: 2, positions: 4 }),
    (13, 4, Triangles { triangles: 2, positions: 4 }),
    (14, 4, Triangles { triangles: 2, positions: 4 }),
    (15, 4, Triangles { triangles: 2, positions: 4 }),
];

/// The set's directory, or `None` (outside CI only) when assimp-testmodels is not installed.
fn set_dir() -> Option<PathBuf> {
    let dir = model(SET);
    if !dir.join("Mesh_PrimitiveMode_00.gltf").is_file() {
        assert!(std::env::var_os("CI").is_none(), "{} is missing in CI (assimp-testmodels)", dir.display());
        eprintln!("skipping: {} not installed", dir.display());
        return None;
    }
    Some(dir)
}

fn file(dir: &Path, n: usize) -> PathBuf {
    dir.join(format!("Mesh_PrimitiveMode_{n:02}.gltf"))
}

/// The table agrees with the files: each model's JSON has the mode the table says.
#[test]
fn the_table_matches_each_files_mode() {
    let Some(dir) = set_dir() else { return };
    for (n, mode, _) in &MODELS {
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file(&dir, *n)).unwrap()).unwrap();
        let prims = json["meshes"][0]["primitives"].as_array().unwrap();
        assert_eq!((json["meshes"].as_array().unwrap().len(), prims.len()), (1, 1), "model {n}: one mesh, one primitive");
        assert_eq!(prims[0]["mode"].as_u64().unwrap_or(4), u64::from(*mode), "model {n}");
    }
}

/// Whether (x, y) lies strictly inside triangle `t` in the z = 0 plane.
fn inside(t: [[f32; 3]; 3], x: f32, y: f32) -> bool {
    let edge = |a: [f32; 3], b: [f32; 3]| (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
    let e = [edge(t[0], t[1]), edge(t[1], t[2]), edge(t[2], t[0])];
    e.iter().all(|&v| v > 0.0) || e.iter().all(|&v| v < 0.0)
}

#[test]
fn triangle_strips_fans_and_lists_load_as_the_quad_facing_plus_z() {
    let Some(dir) = set_dir() else { return };
    for (n, _, outcome) in &MODELS {
        let Triangles { triangles, positions } = *outcome else { continue };
        let p = file(&dir, *n);
        let s = no_panic(&p.display().to_string(), || load_gltf(&p)).unwrap_or_else(|e| panic!("model {n}: {e}"));
        assert_eq!(s.meshes.len(), 1, "model {n}");
        let prims = &s.meshes[0].primitives;
        assert_eq!(prims.len(), 1, "model {n}: the primitive was dropped");
        let prim = &prims[0];
        assert_eq!(prim.triangle_count(), triangles, "model {n}");
        // No NORMAL: flat normals from the winding, so a wrong strip or fan order shows as −Z.
        assert_eq!(prim.normal_source, NormalSource::GeneratedFlat, "model {n}");
        for nrm in &prim.normals {
            assert_eq!(*nrm, [0.0, 0.0, 1.0], "model {n}: a triangle faces away from +Z");
        }
        // The two triangles tile the quad: each probe point (off both diagonals) is in exactly one.
        let tris: Vec<[[f32; 3]; 3]> = prim
            .indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| prim.positions[t[k] as usize]))
            .collect();
        for (x, y) in [(0.3, 0.1), (0.1, 0.3), (-0.3, 0.1), (-0.1, 0.3), (0.3, -0.1), (0.1, -0.3), (-0.3, -0.1), (-0.1, -0.3)] {
            let hits = tris.iter().filter(|&&t| inside(t, x, y)).count();
            assert_eq!(hits, 1, "model {n}: ({x}, {y}) is covered {hits} times");
        }
        assert_eq!(prim.bounds, ([-0.5, -0.5, 0.0], [0.5, 0.5, 0.0]), "model {n}");
        // Smooth normals keep the file's vertices, shared.
        let opts = LoadOptions { missing_normals: MissingNormals::Smooth, ..Default::default() };
        let smooth = load_gltf_with(&p, &opts).unwrap_or_else(|e| panic!("model {n}: {e}"));
        assert_eq!(smooth.meshes[0].primitives[0].vertex_count(), positions, "model {n}");
        assert_eq!(smooth.meshes[0].primitives[0].triangle_count(), triangles, "model {n}");
    }
}

#[test]
fn points_and_lines_are_refused_naming_the_file_mesh_and_mode() {
    let Some(dir) = set_dir() else { return };
    for (n, mode, outcome) in &MODELS {
        let Refused(name) = *outcome else { continue };
        let p = file(&dir, *n);
        let want = format!("mesh 0 primitive 0: mode {name} ({mode}) is not supported");
        let e = match no_panic(&p.display().to_string(), || load_gltf(&p)) {
            Ok(s) => panic!("model {n} ({name}) loaded with {} primitives", s.meshes[0].primitives.len()),
            Err(e) => e,
        };
        assert_error_line(&e, &p, &[&want, "points and lines are not drawn"]);
        assert_eq!(e.kind, ErrorKind::Unsupported, "model {n}");
        // A scene's pre-check refuses it the same way, before anything is drawn.
        let c = check_gltf(&p).err().unwrap_or_else(|| panic!("model {n} ({name}) passes the pre-check"));
        assert_eq!(c.to_string(), e.to_string(), "model {n}");
    }
}

/// A named mesh is named, and one line primitive beside triangles refuses the whole file
/// (rather than loading the triangles and dropping the lines).
#[test]
fn a_lines_primitive_beside_triangles_refuses_the_file_and_names_the_mesh() {
    let dir = temp_dir("mixed-modes");
    let text = std::fs::read_to_string(model("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    std::fs::copy(model("BoxTextured-glTF/BoxTextured0.bin"), dir.join("BoxTextured0.bin")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut lines = doc["meshes"][0]["primitives"][0].clone();
    lines["mode"] = 1.into();
    doc["meshes"][0]["primitives"].as_array_mut().unwrap().push(lines);
    let p = dir.join("BoxTextured.gltf");
    std::fs::write(&p, serde_json::to_string(&doc).unwrap()).unwrap();
    let e = load_gltf(&p).err().expect("a file with a LINES primitive loaded");
    assert_error_line(&e, &p, &["mesh 0 (\"Mesh\") primitive 1: mode LINES (1) is not supported"]);
}
