//! glTF loading on the real files Debian's assimp-testmodels ships, animation sampling, the f64
//! skinning reference, and broken files made on purpose (each must give a one-line error that
//! starts with the path, and never a panic).

#[path = "assets/util.rs"]
mod util;

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use util::*;
use whiteout_engine::assets::*;

fn load(rel: &str) -> GltfScene {
    let p = model(rel);
    no_panic(rel, || load_gltf(&p)).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(p: &Path) -> AssetError {
    match no_panic(&p.display().to_string(), || load_gltf(p)) {
        Ok(_) => panic!("{} loaded, but it is broken on purpose", p.display()),
        Err(e) => e,
    }
}

// ---------------------------------------------------------------- static meshes and materials

#[test]
fn box_textured_has_24_vertices_12_triangles_unit_bounds_and_its_png() {
    let mut first: Option<GltfScene> = None;
    for rel in [
        "BoxTextured-glTF/BoxTextured.gltf",
        "BoxTextured-glTF-Binary/BoxTextured.glb",
        "BoxTextured-glTF-Embedded/BoxTextured.gltf",
    ] {
        let s = load(rel);
        assert_eq!(s.meshes.len(), 1, "{rel}");
        let p = &s.meshes[0].primitives[0];
        assert_eq!(p.vertex_count(), 24, "{rel}");
        assert_eq!(p.indices.len(), 36, "{rel}");
        assert!(!p.indices_generated);
        assert_eq!(p.bounds, ([-0.5; 3], [0.5; 3]), "{rel}");
        assert_eq!(p.normal_source, NormalSource::File);
        for n in &p.normals {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-6, "{rel}: normal {n:?}");
        }
        let uv = p.uv0.as_ref().expect("TEXCOORD_0");
        // The file's UVs span u 0..6 (the logo repeats across the faces) and v 0..1.
        let (lo, hi) = uv
            .iter()
            .fold(([f32::MAX; 2], [f32::MIN; 2]), |(lo, hi), t| {
                (
                    [lo[0].min(t[0]), lo[1].min(t[1])],
                    [hi[0].max(t[0]), hi[1].max(t[1])],
                )
            });
        assert!(lo.iter().all(|&v| v.abs() < 1e-4), "{lo:?}");
        assert!(
            (hi[0] - 6.0).abs() < 1e-4 && (hi[1] - 1.0).abs() < 1e-4,
            "{hi:?}"
        );
        assert!(p.uv1.is_none() && p.joints.is_none() && p.morph_targets.is_empty());
        let m = &s.materials[p.material.expect("material")];
        let tex = m.base_color_texture.expect("base colour texture");
        assert_eq!((tex.image, tex.uv_set), (0, 0));
        let img = &s.images[tex.image];
        assert_eq!(
            (img.width, img.height),
            (211, 211),
            "{rel}: CesiumLogoFlat.png"
        );
        assert_eq!(img.rgba8.len(), 211 * 211 * 4);
        // The logo is not one flat colour.
        assert!(img.rgba8.chunks(4).any(|px| px != &img.rgba8[..4]));
        // The node above the mesh turns it (matrix node): world ≠ identity.
        assert_eq!(s.nodes.len(), 2);
        assert!(s.nodes[0].matrix.is_some());
        match &first {
            None => first = Some(s),
            Some(f) => {
                // .gltf + .bin, .glb and data: URIs hold the same data.
                assert_eq!(f.meshes, s.meshes, "{rel}");
                assert_eq!(f.images[0].rgba8, s.images[0].rgba8, "{rel}");
            }
        }
    }
}

#[test]
fn two_cylinder_engine_has_75730_triangles() {
    let s = load("2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    assert_eq!(s.triangle_count(), 75_730);
    assert_eq!(s.meshes.len(), 29);
    assert_eq!(s.nodes.len(), 82);
    assert!(s.skins.is_empty() && s.animations.is_empty());
    for p in s.meshes.iter().flat_map(|m| &m.primitives) {
        assert_eq!(p.normal_source, NormalSource::File);
        assert!(p.indices.iter().all(|&i| (i as usize) < p.vertex_count()));
    }
    // World transforms are composed parent-first: each node's world is parent world · local.
    for n in &s.nodes {
        let local = n.matrix.unwrap_or_else(|| n.local.matrix());
        let want = n.parent.map_or(local, |p| s.nodes[p].world * local);
        assert!(n.world.abs_diff_eq(want, 1e-4));
    }
}

#[test]
fn box_texcoords_has_a_second_uv_set() {
    let s = load("BoxTexcoords-glTF/boxTexcoords.gltf");
    let p = &s.meshes[0].primitives[0];
    let (uv0, uv1) = (p.uv0.as_ref().unwrap(), p.uv1.as_ref().expect("TEXCOORD_1"));
    assert_eq!(uv1.len(), p.vertex_count());
    assert_ne!(uv0, uv1, "the two UV sets are different data");
}

#[test]
fn missing_normals_are_generated_flat_by_default_or_smooth_on_request() {
    let p = model("simple_skin/simple_skin.gltf");
    let flat = load_gltf(&p).unwrap();
    let fp = &flat.meshes[0].primitives[0];
    assert_eq!(fp.normal_source, NormalSource::GeneratedFlat);
    // 8 triangles unwelded into 24 corners; the strip lies in z = 0, so normals are ±Z.
    assert_eq!((fp.vertex_count(), fp.triangle_count()), (24, 8));
    assert!(fp
        .normals
        .iter()
        .all(|n| n[0] == 0.0 && n[1] == 0.0 && n[2].abs() == 1.0));
    let smooth = load_gltf_with(
        &p,
        &LoadOptions {
            missing_normals: MissingNormals::Smooth,
            ..Default::default()
        },
    )
    .unwrap();
    let sp = &smooth.meshes[0].primitives[0];
    assert_eq!(sp.normal_source, NormalSource::GeneratedSmooth);
    assert_eq!(sp.vertex_count(), 10);
}

// ---------------------------------------------------------------- skinning

/// simple_skin: 2 joints (nodes 1 and 2), both inverse bind matrices translate by (−0.5, −1, 0),
/// one LINEAR rotation channel on node 2 with 12 keys.
#[test]
fn simple_skin_has_two_joints_inverse_binds_and_an_animation() {
    let s = load("simple_skin/simple_skin.gltf");
    assert_eq!(s.skins.len(), 1);
    let skin = &s.skins[0];
    assert_eq!(skin.joints, vec![1, 2]);
    assert_eq!(skin.inverse_bind_matrices.len(), 2);
    for m in &skin.inverse_bind_matrices {
        assert_eq!(m.w_axis.to_array(), [-0.5, -1.0, 0.0, 1.0]);
    }
    assert_eq!(s.nodes[0].skin, Some(0));
    assert_eq!(s.animations.len(), 1);
    let ch = &s.animations[0].channels[0];
    assert_eq!(
        (ch.node, ch.property, ch.interpolation, ch.key_count()),
        (2, Property::Rotation, Interpolation::Linear, 12)
    );
    assert_eq!(s.animations[0].duration, 5.5);
    let p = &s.meshes[0].primitives[0];
    let w = p.weights.as_ref().unwrap();
    assert!(w.iter().all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-6));
}

fn rel_close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let n = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt().max(1.0);
    d <= tol * n
}

#[test]
fn simple_skin_bind_pose_reproduces_positions_and_animation_moves_them() {
    let s = load("simple_skin/simple_skin.gltf");
    let skin = &s.skins[0];
    let prim = &s.meshes[0].primitives[0];
    let bind: Vec<[f64; 3]> = prim
        .positions
        .iter()
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();

    // The bind pose by definition: joint world = inverse(inverse bind matrix).
    let bind_worlds: Vec<DMat4> = skin
        .inverse_bind_matrices
        .iter()
        .map(|m| m.as_dmat4().inverse())
        .collect();
    let at_bind = skin_positions_f64(prim, skin, &bind_worlds);
    for (a, b) in at_bind.iter().zip(&bind) {
        assert!(rel_close(*a, *b, 1e-9), "{a:?} vs {b:?}");
    }

    // t = 0 is the rest pose (the first key is the identity rotation). In this file the rest
    // pose is the bind pose moved by −0.5 in x: joints sit at (0, 1, 0) while the inverse bind
    // matrices undo (0.5, 1, 0). Both joint matrices are then the same translation.
    let rest = s.sample_animation(0, 0.0);
    assert_eq!(rest, s.rest_pose());
    let worlds = s.joint_world_matrices_f64(0, &rest);
    let jm = joint_matrices_f64(skin, &worlds);
    assert_eq!(jm[0], jm[1]);
    assert_eq!(jm[0], DMat4::from_translation(DVec3::new(-0.5, 0.0, 0.0)));
    let at_rest = skin_positions_f64(prim, skin, &worlds);
    for (a, b) in at_rest.iter().zip(&bind) {
        assert!(
            rel_close(*a, [b[0] - 0.5, b[1], b[2]], 1e-9),
            "{a:?} vs {b:?}"
        );
    }

    // t = 1 s is key 2: node 2 turned 90° about z around (0, 1, 0) relative to its parent.
    let pose = s.sample_animation(0, 1.0);
    let worlds = s.joint_world_matrices_f64(0, &pose);
    let moved = skin_positions_f64(prim, skin, &worlds);
    let q = pose.trs[2].rotation;
    let q = DQuat::from_xyzw(q.x as f64, q.y as f64, q.z as f64, q.w as f64);
    let j1 = DMat4::from_translation(DVec3::new(0.0, 1.0, 0.0))
        * DMat4::from_quat(q)
        * skin.inverse_bind_matrices[1].as_dmat4();
    let j0 = DMat4::from_translation(DVec3::new(-0.5, 0.0, 0.0));
    let w = prim.weights.as_ref().unwrap();
    let mut max_move = 0.0f64;
    for (i, p) in bind.iter().enumerate() {
        let pv = DVec3::from_array(*p);
        let want = (j0.transform_point3(pv) * w[i][0] as f64
            + j1.transform_point3(pv) * w[i][1] as f64)
            .to_array();
        assert!(
            rel_close(moved[i], want, 1e-9),
            "vertex {i}: {:?} vs {want:?}",
            moved[i]
        );
        let d = DVec3::from_array(moved[i]) - DVec3::from_array(at_rest[i]);
        max_move = max_move.max(d.length());
    }
    // The top edge (weight 1 on joint 1): (0, 2, 0) → (−1, 0.5, 0) and (1, 2, 0) → (−1, 1.5, 0),
    // up to the key's 3-decimal quaternion (0.707, not 1/√2).
    for (i, p) in bind.iter().enumerate() {
        if p[1] == 2.0 {
            let want = if p[0] == 0.0 {
                [-1.0, 0.5, 0.0]
            } else {
                [-1.0, 1.5, 0.0]
            };
            assert!(rel_close(moved[i], want, 1e-3), "{:?}", moved[i]);
        }
    }
    assert!(
        max_move > 1.0,
        "the animation barely moved the mesh ({max_move})"
    );
}

// ---------------------------------------------------------------- morph targets

#[test]
fn animated_morph_cube_has_two_targets_with_nonzero_deltas() {
    let s = load("glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
    let m = &s.meshes[0];
    assert_eq!(m.weights, vec![0.0, 0.0]);
    let p = &m.primitives[0];
    assert_eq!(p.morph_targets.len(), 2);
    for (t, target) in p.morph_targets.iter().enumerate() {
        assert_eq!(target.positions.len(), p.vertex_count());
        let max = target
            .positions
            .iter()
            .flatten()
            .fold(0.0f32, |a, v| a.max(v.abs()));
        assert!(max > 1e-3, "target {t}: position deltas are all ~0 ({max})");
        assert!(target
            .normals
            .as_ref()
            .is_some_and(|n| n.len() == p.vertex_count()));
    }
    assert_ne!(p.morph_targets[0].positions, p.morph_targets[1].positions);
    let ch = &s.animations[0].channels[0];
    assert_eq!(
        (ch.property, ch.width, ch.key_count()),
        (Property::Weights, 2, 127)
    );
    // The rest pose carries the mesh's default weights; sampled poses replace them.
    assert_eq!(s.rest_pose().weights[0], vec![0.0, 0.0]);
    let k = 40;
    assert_eq!(
        s.sample_animation(0, ch.times[k]).weights[0],
        ch.key_value(k)
    );
}

// ---------------------------------------------------------------- animation sampling

#[test]
fn sampling_at_key_times_returns_the_keys_exactly() {
    let s = load("simple_skin/simple_skin.gltf");
    let ch = &s.animations[0].channels[0];
    for k in 0..ch.key_count() {
        assert_eq!(ch.sample(ch.times[k]), ch.key_value(k), "key {k}");
        let q = s.sample_animation(0, ch.times[k]).trs[2]
            .rotation
            .to_array();
        assert_eq!(q.as_slice(), ch.key_value(k), "key {k} through the pose");
    }
    let m = load("glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
    let ch = &m.animations[0].channels[0];
    for k in 0..ch.key_count() {
        assert_eq!(ch.sample(ch.times[k]), ch.key_value(k), "morph key {k}");
    }
    // Clamped outside the keys.
    assert_eq!(ch.sample(-1.0), ch.key_value(0));
    assert_eq!(ch.sample(1e6), ch.key_value(ch.key_count() - 1));
}

#[test]
fn halfway_between_linear_keys_is_the_slerp_or_lerp() {
    let s = load("simple_skin/simple_skin.gltf");
    let ch = &s.animations[0].channels[0];
    // Key 0 is the identity and key 1 a 45° turn about z, written to 3 decimals (0.383, 0.924):
    // halfway is about a 22.5° turn, and exactly (a + b) · sin(θ/2) / sin θ with cos θ = a · b.
    let q = ch.sample(0.25);
    let half = (22.5f64.to_radians() / 2.0).sin_cos();
    assert!(
        (q[2] as f64 - half.0).abs() < 1e-3 && (q[3] as f64 - half.1).abs() < 1e-3,
        "{q:?}"
    );
    assert_eq!((q[0], q[1]), (0.0, 0.0));
    let (a, b) = (ch.key_value(0), ch.key_value(1));
    let cos = (0..4).map(|i| a[i] as f64 * b[i] as f64).sum::<f64>();
    let theta = cos.acos();
    for i in 0..4 {
        let want = (a[i] as f64 + b[i] as f64) * (theta / 2.0).sin() / theta.sin();
        assert!(
            (q[i] as f64 - want).abs() < 1e-6,
            "component {i}: {} vs {want}",
            q[i]
        );
    }
    // Every segment's midpoint agrees with an independent slerp (glam's, f32).
    for k in 0..ch.key_count() - 1 {
        let a = glam::Quat::from_slice(ch.key_value(k));
        let b = glam::Quat::from_slice(ch.key_value(k + 1));
        let t = 0.5 * (ch.times[k] + ch.times[k + 1]);
        let got = glam::Quat::from_slice(&ch.sample(t));
        let want = a.slerp(b, 0.5);
        assert!(
            got.abs_diff_eq(want, 1e-6) || got.abs_diff_eq(-want, 1e-6),
            "segment {k}: {got} vs {want}"
        );
    }
    let m = load("glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
    let ch = &m.animations[0].channels[0];
    for k in [0, 30, 63, 125] {
        let (t0, t1) = (ch.times[k] as f64, ch.times[k + 1] as f64);
        let t = (0.5 * (t0 + t1)) as f32;
        let s = (t as f64 - t0) / (t1 - t0);
        let got = ch.sample(t);
        for (i, g) in got.iter().enumerate() {
            let want = (1.0 - s) * ch.key_value(k)[i] as f64 + s * ch.key_value(k + 1)[i] as f64;
            assert!(
                (*g as f64 - want).abs() < 1e-6,
                "key {k} weight {i}: {g} vs {want}"
            );
        }
    }
}

/// A generated file with a CUBICSPLINE translation and a STEP scale channel on one node.
fn spline_fixture(dir: &Path) -> (PathBuf, Vec<f32>, Vec<[f32; 3]>) {
    let times = vec![0.0f32, 1.0, 3.0];
    // Per key: in-tangent, value, out-tangent.
    let cubic: Vec<[f32; 3]> = vec![
        [9.0, 9.0, 9.0],
        [0.0, 0.0, 0.0],
        [1.0, 0.0, -2.0],
        [0.5, 0.5, 0.5],
        [2.0, 1.0, 0.0],
        [-1.0, 3.0, 0.25],
        [0.0, -1.0, 2.0],
        [4.0, -2.0, 1.0],
        [7.0, 7.0, 7.0],
    ];
    let step: Vec<f32> = vec![1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0];
    let mut bin = f32_bytes(&times);
    bin.extend(f32_bytes(&cubic.concat()));
    bin.extend(f32_bytes(&step));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "scene": 0,
  "nodes": [{{"name": "mover", "scale": [5, 5, 5]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 12}},
                  {{"buffer": 0, "byteOffset": 12, "byteLength": 108}},
                  {{"buffer": 0, "byteOffset": 120, "byteLength": 36}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0], "max": [3]}},
                {{"bufferView": 1, "componentType": 5126, "count": 9, "type": "VEC3"}},
                {{"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3"}}],
  "animations": [{{"channels": [{{"sampler": 0, "target": {{"node": 0, "path": "translation"}}}},
                                {{"sampler": 1, "target": {{"node": 0, "path": "scale"}}}}],
                   "samplers": [{{"input": 0, "output": 1, "interpolation": "CUBICSPLINE"}},
                                {{"input": 0, "output": 2, "interpolation": "STEP"}}]}}]}}"#,
        len = bin.len(),
        b64 = base64(&bin)
    );
    let p = dir.join("spline.gltf");
    std::fs::write(&p, json).unwrap();
    (p, times, cubic)
}

#[test]
fn cubic_spline_and_step_follow_the_gltf_formulas() {
    let dir = temp_dir("spline");
    let (p, times, cubic) = spline_fixture(&dir);
    let s = load_gltf(&p).unwrap_or_else(|e| panic!("{e}"));
    let anim = &s.animations[0];
    let (tr, sc) = (&anim.channels[0], &anim.channels[1]);
    assert_eq!(
        (tr.interpolation, sc.interpolation),
        (Interpolation::CubicSpline, Interpolation::Step)
    );
    // Keys are hit exactly (the value, not the tangents).
    for k in 0..3 {
        assert_eq!(tr.sample(times[k]), cubic[3 * k + 1].to_vec());
    }
    // Hermite form from the glTF 2.0 spec, Appendix C, evaluated here independently in f64.
    let hermite = |k: usize, t: f64| -> [f64; 3] {
        let (t0, t1) = (times[k] as f64, times[k + 1] as f64);
        let td = t1 - t0;
        let s = (t - t0) / td;
        let (p0, m0) = (cubic[3 * k + 1], cubic[3 * k + 2]);
        let (p1, m1) = (cubic[3 * (k + 1) + 1], cubic[3 * (k + 1)]);
        std::array::from_fn(|i| {
            (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * p0[i] as f64
                + (s.powi(3) - 2.0 * s * s + s) * td * m0[i] as f64
                + (-2.0 * s.powi(3) + 3.0 * s * s) * p1[i] as f64
                + (s.powi(3) - s * s) * td * m1[i] as f64
        })
    };
    for (k, t) in [(0, 0.25f32), (0, 0.5), (1, 1.5), (1, 2.0), (1, 2.9)] {
        let got = tr.sample(t);
        let want = hermite(k, t as f64);
        for i in 0..3 {
            assert!(
                (got[i] as f64 - want[i]).abs() < 1e-5,
                "t={t}: {got:?} vs {want:?}"
            );
        }
    }
    // STEP holds the previous key until the next key's time.
    assert_eq!(sc.sample(0.999), vec![1.0; 3]);
    assert_eq!(sc.sample(1.0), vec![2.0; 3]);
    assert_eq!(sc.sample(2.5), vec![2.0; 3]);
    assert_eq!(sc.sample(3.5), vec![3.0; 3]);
    let pose = s.sample_animation(0, 2.0);
    assert_eq!(pose.trs[0].scale.to_array(), [2.0; 3]);
    assert_eq!(pose.trs[0].translation.to_array().to_vec(), tr.sample(2.0));
    assert_eq!(s.rest_pose().trs[0].scale.to_array(), [5.0; 3]);
}

// ---------------------------------------------------------------- a 54-joint character

#[test]
fn bcn_epileptic_converted_by_assimp_has_54_joints() {
    let x = Path::new("/usr/share/assimp/models/X/BCN_Epileptic.X");
    let dir = temp_dir("bcn");
    let out = dir.join("bcn.glb");
    let ran = std::process::Command::new("assimp")
        .arg("export")
        .arg(x)
        .arg(&out)
        .arg("-fglb2")
        .output();
    match ran {
        Ok(o) if o.status.success() && out.exists() => {}
        other => {
            // ci/setup.sh installs assimp-utils: under CI a failed export is a failure.
            assert!(std::env::var_os("CI").is_none(), "assimp export did not produce {} ({other:?})", out.display());
            eprintln!("skipping: assimp export did not produce {} ({other:?})", out.display());
            return;
        }
    }
    let s = load_gltf(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.skins.len(), 1);
    let skin = &s.skins[0];
    assert_eq!(skin.joints.len(), 54);
    let verts: usize = s
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .map(|p| p.vertex_count())
        .sum();
    assert_eq!(verts, 3014);
    let bind_worlds: Vec<DMat4> = skin
        .inverse_bind_matrices
        .iter()
        .map(|m| m.as_dmat4().inverse())
        .collect();
    let pose = s.sample_animation(0, s.animations[0].duration * 0.5);
    let worlds = s.joint_world_matrices_f64(0, &pose);
    let mut moved = 0.0f64;
    for (i, n) in s.nodes.iter().enumerate() {
        let (Some(m), Some(0)) = (n.mesh, n.skin) else {
            continue;
        };
        for prim in &s.meshes[m].primitives {
            let bind: Vec<[f64; 3]> = prim
                .positions
                .iter()
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                .collect();
            let w = prim.weights.as_ref().expect("skinned");
            let sums_to_one = w.iter().all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-3);
            eprintln!(
                "BCN node {i}: {} vertices, weights sum to 1: {sums_to_one}",
                prim.vertex_count()
            );
            if sums_to_one {
                for (a, b) in skin_positions_f64(prim, skin, &bind_worlds)
                    .iter()
                    .zip(&bind)
                {
                    assert!(rel_close(*a, *b, 1e-5), "node {i}: {a:?} vs {b:?}");
                }
            }
            for (a, b) in skin_positions_f64(prim, skin, &worlds).iter().zip(&bind) {
                moved = moved.max((DVec3::from_array(*a) - DVec3::from_array(*b)).length());
            }
        }
    }
    eprintln!("BCN: {} meshes, {} nodes, animation {} s with {} channels; max displacement at half time {moved}", s.meshes.len(), s.nodes.len(), s.animations[0].duration, s.animations[0].channels.len());
    assert!(moved > 0.0, "halfway through the animation nothing moved");
}

// ---------------------------------------------------------------- broken on purpose

#[test]
fn missing_file_says_cannot_open() {
    let p = temp_dir("missing").join("nothing-here.gltf");
    let e = load_err(&p);
    assert_eq!(
        e.to_string(),
        format!("{}: cannot open: No such file or directory", p.display())
    );
    assert_eq!(e.kind, ErrorKind::Open);
}

#[test]
fn glb_cut_in_half_is_truncated() {
    let dir = temp_dir("truncated-glb");
    for rel in [
        "BoxTextured-glTF-Binary/BoxTextured.glb",
        "2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
    ] {
        let bytes = std::fs::read(model(rel)).unwrap();
        let p = dir.join(Path::new(rel).file_name().unwrap());
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = load_err(&p);
        let want = format!(
            "truncated: GLB header says {} bytes, file has {}",
            bytes.len(),
            bytes.len() / 2
        );
        assert_error_line(&e, &p, &[&want]);
        assert_eq!(e.kind, ErrorKind::Truncated);
    }
}

#[test]
fn glb_whose_bin_chunk_is_short_names_the_buffer() {
    // A consistent GLB (header and chunk lengths agree) whose BIN chunk lost its second half.
    let bytes = std::fs::read(model("BoxTextured-glTF-Binary/BoxTextured.glb")).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin_at = 20 + json_len;
    let bin_len = u32::from_le_bytes(bytes[bin_at..bin_at + 4].try_into().unwrap()) as usize;
    let keep = bin_len / 2 / 4 * 4;
    let mut cut = bytes[..bin_at + 8 + keep].to_vec();
    cut[bin_at..bin_at + 4].copy_from_slice(&(keep as u32).to_le_bytes());
    let total = cut.len() as u32;
    cut[8..12].copy_from_slice(&total.to_le_bytes());
    let p = temp_dir("short-bin").join("short.glb");
    std::fs::write(&p, cut).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &[
            "truncated: buffer 0 needs",
            &format!("the GLB BIN chunk has {keep}"),
        ],
    );
}

#[test]
fn gltf_with_a_json_syntax_error_gives_line_and_column() {
    let text = std::fs::read_to_string(model("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    let broken = text.replacen("\"meshes\"", "\"meshes\" ::", 1);
    let p = temp_dir("syntax").join("syntax.gltf");
    std::fs::write(&p, broken).unwrap();
    let e = load_err(&p);
    let line = text[..text.find("\"meshes\"").unwrap()].lines().count();
    assert_error_line(&e, &p, &["invalid JSON", &format!(":{line}:")]);
    assert_eq!(e.kind, ErrorKind::Json);
}

#[test]
fn gltf_whose_buffer_uri_points_to_a_missing_bin() {
    // Debian's MissingBin/ is exactly this; a copy in a temp dir proves it is the missing file.
    let p = temp_dir("missing-bin").join("BoxTextured.gltf");
    std::fs::copy(model("BoxTextured-glTF/BoxTextured.gltf"), &p).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &["buffer 0: cannot open BoxTextured0.bin: No such file or directory"],
    );
    assert_eq!(e.kind, ErrorKind::Open);
    let e = load_err(&model("MissingBin/BoxTextured.gltf"));
    assert_error_line(
        &e,
        &model("MissingBin/BoxTextured.gltf"),
        &["cannot open BoxTextured0.bin"],
    );
}

#[test]
fn gltf_whose_bin_is_shorter_than_byte_length_is_truncated() {
    let dir = temp_dir("short-external-bin");
    let p = dir.join("BoxTextured.gltf");
    std::fs::copy(model("BoxTextured-glTF/BoxTextured.gltf"), &p).unwrap();
    let bin = std::fs::read(model("BoxTextured-glTF/BoxTextured0.bin")).unwrap();
    std::fs::write(dir.join("BoxTextured0.bin"), &bin[..bin.len() / 2]).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &[&format!(
            "truncated: buffer 0 needs {} bytes, BoxTextured0.bin has {}",
            bin.len(),
            bin.len() / 2
        )],
    );
}

#[test]
fn gltf_with_an_out_of_range_accessor_index() {
    let dir = temp_dir("accessor-index");
    let text = std::fs::read_to_string(model("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    std::fs::copy(
        model("BoxTextured-glTF/BoxTextured0.bin"),
        dir.join("BoxTextured0.bin"),
    )
    .unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let pos = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap();
    let broken = text.replacen(&format!("\"POSITION\": {pos}"), "\"POSITION\": 99", 1);
    assert_ne!(broken, text, "fixture edit did not apply");
    let p = dir.join("BoxTextured.gltf");
    std::fs::write(&p, broken).unwrap();
    let e = load_err(&p);
    // gltf-json's own validation would index `accessors` with this value and panic; the loader
    // checks it first.
    assert_error_line(&e, &p, &["mesh 0 primitive 0: POSITION refers to accessor 99, but the file has 4 (index out of range)"]);
    assert_eq!(e.kind, ErrorKind::Invalid);
}

#[test]
fn gltf_with_an_out_of_range_node_or_sampler_index() {
    // Animation channel targets are not validated by gltf-json; reading one would panic.
    let dir = temp_dir("channel-index");
    let text = std::fs::read_to_string(model("simple_skin/simple_skin.gltf")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["animations"][0]["channels"][0]["target"]["node"] = serde_json::json!(7);
    let p = dir.join("bad-target.gltf");
    std::fs::write(&p, serde_json::to_string(&doc).unwrap()).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &["animation 0 channel 0: target refers to node 7, but the file has 3"],
    );
    // An out-of-range skin joint goes through gltf-json's validation, with its JSON path.
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["skins"][0]["joints"][1] = serde_json::json!(42);
    let p = dir.join("bad-joint.gltf");
    std::fs::write(&p, serde_json::to_string(&doc).unwrap()).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &["invalid glTF: skins[0].joints[1]: Index out of bounds"],
    );
}

#[test]
fn gltf_whose_accessor_overruns_its_buffer_view() {
    let dir = temp_dir("accessor-overrun");
    let text = std::fs::read_to_string(model("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    std::fs::copy(
        model("BoxTextured-glTF/BoxTextured0.bin"),
        dir.join("BoxTextured0.bin"),
    )
    .unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let pos = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    doc["accessors"][pos]["count"] = serde_json::json!(2400);
    let p = dir.join("BoxTextured.gltf");
    std::fs::write(&p, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let e = load_err(&p);
    assert_error_line(
        &e,
        &p,
        &[
            "mesh 0 primitive 0: POSITION: accessor",
            "2400 elements",
            "overrun buffer view",
        ],
    );
    assert_eq!(e.kind, ErrorKind::Invalid);
}

#[test]
fn gltf_whose_vertex_indices_are_out_of_range() {
    for rel in [
        "IndexOutOfRange/IndexOutOfRange.gltf",
        "IndexOutOfRange/AllIndicesOutOfRange.gltf",
    ] {
        let p = model(rel);
        let e = load_err(&p);
        assert_error_line(
            &e,
            &p,
            &[
                "mesh 0 primitive 0: index",
                "is out of range (the primitive has 24 vertices)",
            ],
        );
    }
}

#[test]
fn gltf_without_position_names_the_primitive() {
    let dir = temp_dir("no-position");
    let text = std::fs::read_to_string(model("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    std::fs::copy(
        model("BoxTextured-glTF/BoxTextured0.bin"),
        dir.join("BoxTextured0.bin"),
    )
    .unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("POSITION");
    let p = dir.join("BoxTextured.gltf");
    std::fs::write(&p, serde_json::to_string(&doc).unwrap()).unwrap();
    let e = load_err(&p);
    assert_error_line(&e, &p, &["mesh 0 primitive 0: POSITION attribute missing"]);
}

#[test]
fn node_cycles_are_rejected() {
    let p = model("RecursiveNodes/RecursiveNodes.gltf");
    let e = load_err(&p);
    assert_error_line(&e, &p, &["is its own ancestor"]);
}

#[test]
fn draco_compressed_file_says_the_extension_is_unsupported() {
    let p = model("draco/2CylinderEngine.gltf");
    let e = load_err(&p);
    assert_error_line(&e, &p, &["requires extension KHR_draco_mesh_compression"]);
    assert_eq!(e.kind, ErrorKind::Unsupported);
}

#[test]
fn random_bytes_are_not_a_gltf_file() {
    let dir = temp_dir("random-gltf");
    // A fixed xorshift stream: deterministic "random" bytes.
    let mut rng = whiteout_engine::rng::XorShift64(0x9E37_79B9_7F4A_7C15);
    let bytes: Vec<u8> = (0..4096).map(|_| (rng.next_u64() >> 24) as u8).collect();
    for name in ["random.gltf", "random.glb"] {
        let p = dir.join(name);
        std::fs::write(&p, &bytes).unwrap();
        let e = load_err(&p);
        assert_error_line(
            &e,
            &p,
            &["not a glTF 2.0 file: expected JSON or GLB header"],
        );
        assert_eq!(e.kind, ErrorKind::NotFormat);
    }
    // Also every prefix of a real GLB and of a real .gltf: errors, never panics.
    let glb = std::fs::read(model("BoxTextured-glTF-Binary/BoxTextured.glb")).unwrap();
    let p = dir.join("prefix.glb");
    for n in (0..glb.len()).step_by(97) {
        std::fs::write(&p, &glb[..n]).unwrap();
        let r = no_panic(&format!("prefix {n}"), || load_gltf(&p));
        let e = r
            .err()
            .unwrap_or_else(|| panic!("prefix of {n} bytes loaded"));
        assert_error_line(&e, &p, &[]);
    }
}

/// KHR_texture_transform on TextureTransformTest (assimp-testmodels): offset, rotation, scale
/// and the texCoord override as the file writes them, and the matrix the shader applies.
#[test]
fn texture_transforms_are_read_as_the_extension_defines() {
    let path = std::path::Path::new("/usr/share/assimp/models/glTF2/textureTransform/TextureTransformTest.gltf");
    if !path.exists() {
        assert!(std::env::var_os("CI").is_none(), "{} is missing in CI (assimp-testmodels)", path.display());
        return;
    }
    let scene = whiteout_engine::assets::load_gltf_with(path, &whiteout_engine::assets::LoadOptions { skip_images: true, ..Default::default() }).unwrap();
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut checked = 0;
    for (m, mat) in scene.materials.iter().enumerate() {
        let info = &json["materials"][m]["pbrMetallicRoughness"]["baseColorTexture"];
        let Some(ext) = info["extensions"]["KHR_texture_transform"].as_object() else { continue };
        let t = mat.base_color_texture.expect("a base colour texture").transform;
        let pair = |k: &str, d: [f64; 2]| ext.get(k).and_then(|v| v.as_array()).map_or(d, |a| [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]);
        let (offset, scale, rotation) = (pair("offset", [0.0; 2]), pair("scale", [1.0; 2]), ext.get("rotation").and_then(|v| v.as_f64()).unwrap_or(0.0));
        assert_eq!(t.offset.map(f64::from), offset.map(|v| v as f32 as f64), "material {m} offset");
        assert_eq!(t.scale.map(f64::from), scale.map(|v| v as f32 as f64), "material {m} scale");
        assert_eq!(t.rotation as f64, rotation as f32 as f64, "material {m} rotation");
        // The extension's matrix: T · R · S with R = [cos, sin; −sin, cos], applied to (u, v, 1).
        let [r0, r1] = t.rows();
        let (c, s) = (rotation.cos(), rotation.sin());
        let want = [[c * scale[0], s * scale[1], offset[0]], [-s * scale[0], c * scale[1], offset[1]]];
        for (row, w) in [r0, r1].iter().zip(want) {
            for k in 0..3 {
                assert!((row[k] as f64 - w[k]).abs() < 1e-6, "material {m}: transform {:?} vs {want:?}", [r0, r1]);
            }
        }
        if let Some(tc) = ext.get("texCoord").and_then(|v| v.as_u64()) {
            assert_eq!(mat.base_color_texture.unwrap().uv_set as u64, tc, "material {m}: texCoord override");
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} transformed textures in TextureTransformTest");
}
