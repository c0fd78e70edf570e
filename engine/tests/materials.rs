//! glTF materials in the forward pass against an f64 twin, under validation: BoxTextured
//! (Debian's assimp-testmodels) lit by a uniform ambient alone, each sampled pixel of its front
//! face against the twin's base colour at that pixel. The twin reads the file with the `gltf`
//! crate and decodes the PNG with the `image` crate, casts the pixel's ray at the box in f64,
//! interpolates the UVs, decodes sRGB itself, builds its own mip chain (the blit's linear
//! halving, in linear light, stored back as 8-bit sRGB) and picks the level by the Vulkan
//! spec's rule (λ = log2 ρ, ρ the larger UV footprint in texels). Bad texture files give one
//! clear error naming the file.
mod support;

use glam::{DMat4, DVec2, DVec3};
use std::path::{Path, PathBuf};
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::renderer::SceneObjects;
use whiteout_engine::scene::Scene;

const BOX: &str = "/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf";

fn scene(gltf: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"box\"\nbackground = [0.0, 0.0, 0.0]\nambient = [1.0, 1.0, 1.0]\n[[mesh]]\nname = \"box\"\ngltf = \"{gltf}\"\n[[instance]]\nmesh = \"box\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 40.0\nnear = 0.1\nfar = 10.0\n[[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n"
    );
    Scene::parse("box.toml", &text, Path::new(".")).unwrap()
}

fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}

fn srgb_encode(v: f64) -> f64 {
    if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}

/// One level of the twin's mip chain: linear RGB per texel.
struct Level {
    w: usize,
    h: usize,
    texels: Vec<[f64; 3]>,
}

impl Level {
    fn at(&self, x: isize, y: isize) -> [f64; 3] {
        let (x, y) = (x.clamp(0, self.w as isize - 1) as usize, y.clamp(0, self.h as isize - 1) as usize);
        self.texels[y * self.w + x]
    }

    /// The blit's linear filter at texel-space point (x, y) (texel centres at k + ½).
    fn bilinear(&self, x: f64, y: f64) -> [f64; 3] {
        let (fx, fy) = (x - 0.5, y - 0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as isize, y0 as isize);
        let mut out = [0.0; 3];
        for (dx, dy, w) in [(0, 0, (1.0 - tx) * (1.0 - ty)), (1, 0, tx * (1.0 - ty)), (0, 1, (1.0 - tx) * ty), (1, 1, tx * ty)] {
            let t = self.at(x0 + dx, y0 + dy);
            for c in 0..3 {
                out[c] += w * t[c];
            }
        }
        out
    }

    /// The next level down: each texel the linear filter at its centre mapped into this level,
    /// stored as 8-bit sRGB.
    fn half(&self) -> Level {
        let (w, h) = ((self.w / 2).max(1), (self.h / 2).max(1));
        let (sx, sy) = (self.w as f64 / w as f64, self.h as f64 / h as f64);
        let texels = (0..w * h)
            .map(|i| {
                let c = self.bilinear(((i % w) as f64 + 0.5) * sx, ((i / w) as f64 + 0.5) * sy);
                c.map(|v| srgb_decode((srgb_encode(v) * 255.0).round() / 255.0))
            })
            .collect();
        Level { w, h, texels }
    }
}

/// The box's triangles in world space (the node's matrix applied), with UVs and normals.
struct RawBox {
    triangles: Vec<([DVec3; 3], [DVec2; 3], DVec3)>,
    levels: Vec<Level>,
}

fn raw_box() -> RawBox {
    let (doc, buffers, _) = gltf::import(BOX).unwrap();
    let mut triangles = Vec::new();
    for node in doc.nodes() {
        let Some(mesh) = node.mesh() else { continue };
        // The world matrix: the parents' matrices (BoxTextured: one rotating parent).
        let mut world = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let mut child = node.index();
        while let Some(parent) = doc.nodes().find(|p| p.children().any(|c| c.index() == child)) {
            world = DMat4::from_cols_array_2d(&parent.transform().matrix().map(|c| c.map(f64::from))) * world;
            child = parent.index();
        }
        for prim in mesh.primitives() {
            let r = prim.reader(|b| Some(&buffers[b.index()]));
            let p: Vec<DVec3> = r.read_positions().unwrap().map(|p| world.transform_point3(DVec3::from(p.map(f64::from)))).collect();
            let n: Vec<DVec3> = r.read_normals().unwrap().map(|n| world.transform_vector3(DVec3::from(n.map(f64::from))).normalize()).collect();
            let uv: Vec<DVec2> = r.read_tex_coords(0).unwrap().into_f32().map(|t| DVec2::from(t.map(f64::from))).collect();
            let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
            for t in idx.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
                triangles.push(([p[a], p[b], p[c]], [uv[a], uv[b], uv[c]], n[a]));
            }
        }
    }
    let png = Path::new(BOX).with_file_name("CesiumLogoFlat.png");
    let img = image::open(&png).unwrap().to_rgba8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let texels = img.pixels().map(|p| [0, 1, 2].map(|c| srgb_decode(p.0[c] as f64 / 255.0))).collect();
    let mut levels = vec![Level { w, h, texels }];
    while levels.last().unwrap().w > 1 || levels.last().unwrap().h > 1 {
        let next = levels.last().unwrap().half();
        levels.push(next);
    }
    RawBox { triangles, levels }
}

/// The nearest hit of the ray from `o` along `d`: (triangle, uv, normal).
fn cast(b: &RawBox, o: DVec3, d: DVec3) -> Option<(usize, DVec2, DVec3)> {
    let mut best: Option<(f64, usize, DVec2, DVec3)> = None;
    for (k, (p, uv, n)) in b.triangles.iter().enumerate() {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = o - p[0];
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let v = d.dot(r) / det;
        let t = e2.dot(r) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 || best.is_some_and(|b| b.0 <= t) {
            continue;
        }
        best = Some((t, k, uv[0] * (1.0 - u - v) + uv[1] * u + uv[2] * v, *n));
    }
    best.map(|(_, k, uv, n)| (k, uv, n))
}

#[test]
fn a_textured_box_matches_the_f64_material_twin_at_sample_points() {
    if !Path::new(BOX).exists() {
        assert!(std::env::var_os("CI").is_none(), "{BOX} is missing in CI (assimp-testmodels)");
        return;
    }
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.validation, "validation must be on");
    let (w, h) = (160u32, 120u32);
    let (frame, stats) = render_frames(&ctx, &CaptureRequest::new(scene(BOX), w, h)).unwrap();
    assert!(stats.passes.iter().any(|p| p == "forward"));
    let raw = raw_box();
    // The camera: at (0, 0, 3) looking down −z, 40° vertical field of view, y up.
    let tan = (20f64).to_radians().tan();
    let aspect = w as f64 / h as f64;
    let ray = |x: f64, y: f64| DVec3::new(((x + 0.5) / w as f64 * 2.0 - 1.0) * tan * aspect, (1.0 - (y + 0.5) / h as f64 * 2.0) * tan, -1.0).normalize();
    let eye = DVec3::new(0.0, 0.0, 3.0);
    let base = &raw.levels[0];
    let (mut checked, mut worst) = (0, 0.0f64);
    for py in (0..h).step_by(3) {
        for px in (0..w).step_by(3) {
            let (x, y) = (px as f64, py as f64);
            let Some((_, uv, n)) = cast(&raw, eye, ray(x, y)) else { continue };
            // Only the front face, away from its edges: every neighbour hits it too.
            if n.z < 0.99 || [(-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (1.0, -1.0)].iter().any(|(dx, dy)| cast(&raw, eye, ray(x + dx, y + dy)).is_none_or(|(_, _, m)| m.z < 0.99)) {
                continue;
            }
            let (_, ux, _) = cast(&raw, eye, ray(x + 1.0, y)).unwrap();
            let (_, uy, _) = cast(&raw, eye, ray(x, y + 1.0)).unwrap();
            let size = DVec2::new(base.w as f64, base.h as f64);
            let rho = (((ux - uv) * size).length()).max(((uy - uv) * size).length());
            let lambda = rho.log2();
            // The levels within one of the spec's choice, and at each the texels a nearest or
            // linear lookup may take: the 3×3 around the sample's texel.
            let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
            let top = raw.levels.len() as f64 - 1.0;
            let (l0, l1) = ((lambda.floor() - 1.0).clamp(0.0, top) as usize, (lambda.ceil() + 1.0).clamp(0.0, top) as usize);
            for level in &raw.levels[l0..=l1] {
                // Wrap as the file's sampler says: S mirrored repeat (33648), T clamped (33071).
                let m = uv.x.rem_euclid(2.0);
                let s = if m > 1.0 { 2.0 - m } else { m };
                let (tx, ty) = ((s * level.w as f64).floor() as isize, (uv.y.clamp(0.0, 1.0) * level.h as f64).floor() as isize);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let t = level.at(tx + dx, ty + dy);
                        for c in 0..3 {
                            lo[c] = lo[c].min(t[c]);
                            hi[c] = hi[c].max(t[c]);
                        }
                    }
                }
            }
            // Ambient only: radiance = base · ambient · (½ + ½ n.y), n.y = 0 on the front face.
            let shade = 0.5 + 0.5 * n.y;
            let i = ((py * w + px) * 4) as usize;
            for c in 0..3 {
                let gpu = frame.hdr[i + c].to_f64();
                // One 8-bit sRGB step of the GPU's own mip rounding (at most 3.2 / 255 in
                // linear light, the decode's steepest slope), and float16 storage (2^-11).
                let slack = shade * 3.2 / 255.0 + gpu.abs() * 2f64.powi(-11);
                let (a, b) = (lo[c] * shade - slack, hi[c] * shade + slack);
                assert!(gpu >= a && gpu <= b, "pixel ({px}, {py}) channel {c}: GPU {gpu} outside the twin's [{}, {}] (uv {uv}, λ {lambda:.2})", lo[c] * shade, hi[c] * shade);
                worst = worst.max((gpu - 0.5 * (lo[c] + hi[c]) * shade).abs());
            }
            checked += 1;
        }
    }
    assert!(checked > 200, "only {checked} pixels on the front face");
    println!("{checked} pixels within the twin's range; largest distance from its middle {worst:.4}");
    support::finish_clean(ctx);
}

/// A copy of BoxTextured in a scratch directory whose PNG is replaced by `png` (None: missing).
fn broken_box(name: &str, png: Option<&[u8]>) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("materials-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(BOX).parent().unwrap();
    for f in ["BoxTextured.gltf", "BoxTextured0.bin"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    if let Some(bytes) = png {
        std::fs::write(dir.join("CesiumLogoFlat.png"), bytes).unwrap();
    }
    dir.join("BoxTextured.gltf")
}

#[test]
fn missing_or_corrupt_textures_are_one_clear_error_naming_the_file() {
    if !Path::new(BOX).exists() {
        assert!(std::env::var_os("CI").is_none(), "{BOX} is missing in CI (assimp-testmodels)");
        return;
    }
    support::test_cache();
    let ctx = Context::null(whiteout_engine::context::null::LAVAPIPE);
    for (name, png, expect) in [("missing", None, "CesiumLogoFlat.png"), ("corrupt", Some(&b"\x89PNG\r\n\x1a\nnot really a png"[..]), "cannot decode CesiumLogoFlat.png"), ("empty", Some(&b""[..]), "CesiumLogoFlat.png")] {
        let path = broken_box(name, png);
        let err = match SceneObjects::new(&ctx, &scene(path.to_str().unwrap())) {
            Ok(o) => {
                o.destroy(&ctx);
                panic!("{name} texture: the scene loaded");
            }
            Err(e) => e.to_string(),
        };
        assert!(err.contains(expect), "{name} texture: {err:?} does not name {expect:?}");
        assert!(!err.contains('\n'), "{name} texture: the error is one line: {err:?}");
        assert!(err.contains("BoxTextured.gltf"), "{name} texture: {err:?} does not name the glTF file");
    }
}

/// The normal map's tangent-space normal at texel (x, y) of a `n`² map: a gentle ripple.
fn ripple(x: usize, y: usize, n: usize) -> [f64; 3] {
    let (u, v) = ((x as f64 + 0.5) / n as f64, (y as f64 + 0.5) / n as f64);
    let t = [0.45 * (std::f64::consts::TAU * 2.0 * u).sin(), 0.35 * (std::f64::consts::TAU * 3.0 * v).cos(), 1.0];
    let l = (t[0] * t[0] + t[1] * t[1] + 1.0).sqrt();
    t.map(|c| c / l)
}

/// A glTF plane (2 × 2, facing +z, UV (0, 0) at its top left) with a 64² normal map and no
/// tangents (the engine generates MikkTSpace ones), written into a scratch directory.
fn normal_mapped_plane() -> (PathBuf, Vec<[u8; 4]>, usize) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("materials-normal-plane");
    std::fs::create_dir_all(&dir).unwrap();
    let n = 64;
    let texels: Vec<[u8; 4]> = (0..n * n).map(|i| ripple(i % n, i / n, n)).map(|t| [t[0], t[1], t[2]].map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8)).map(|[r, g, b]| [r, g, b, 255]).collect();
    image::save_buffer(dir.join("normal.png"), texels.as_flattened(), n as u32, n as u32, image::ExtendedColorType::Rgba8).unwrap();
    let positions: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let normals = [[0.0f32, 0.0, 1.0]; 4];
    let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = Vec::new();
    bin.extend(positions.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(normals.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.join("plane.bin"), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1.0],"metallicFactor":0.0,"roughnessFactor":0.6}},"normalTexture":{{"index":0}}}}],
"textures":[{{"source":0,"sampler":0}}],"samplers":[{{"magFilter":9729,"minFilter":9987,"wrapS":33071,"wrapT":33071}}],"images":[{{"uri":"normal.png"}}],
"buffers":[{{"uri":"plane.bin","byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},{{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":128,"byteLength":12}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}},{{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},{{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}]}}"#,
        bin.len()
    );
    std::fs::write(dir.join("plane.gltf"), json).unwrap();
    (dir.join("plane.gltf"), texels, n)
}

/// The plane's shading against the f64 twin: the normal map bilinearly filtered at the pixel's
/// UV (magnified: level 0), turned into world space by the glTF tangent frame (T along +u,
/// B = (N × T)·w along +v: here T = +x, B = −y), lit by one directional light through the
/// forward BRDF's f64 twin. The range covers the GPU's bilinear weights, quantised to the
/// device's sub-texel precision (the twin is evaluated a sub-texel step around the sample).
#[test]
fn a_normal_mapped_plane_is_shaded_as_the_twin_says() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.validation, "validation must be on");
    let (gltf, texels, n) = normal_mapped_plane();
    let light = DVec3::new(0.3, 0.5, 1.0).normalize();
    let text = format!(
        "[scene]\nname = \"plane\"\nbackground = [0.0, 0.0, 0.0]\nambient = [0.0, 0.0, 0.0]\n[[mesh]]\nname = \"plane\"\ngltf = \"{}\"\n[[instance]]\nmesh = \"plane\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 50.0\nnear = 0.1\nfar = 10.0\n[[light]]\nkind = \"directional\"\ndirection = [{}, {}, {}]\ncolor = [1.0, 1.0, 1.0]\nintensity = 2.0\n[[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n",
        gltf.display(),
        light.x,
        light.y,
        light.z
    );
    let scene = Scene::parse("plane.toml", &text, Path::new(".")).unwrap();
    // 64 texels over about 136 pixels: magnified everywhere (λ ≈ −1), so level 0 alone.
    let (w, h) = (256u32, 192u32);
    let (frame, _) = render_frames(&ctx, &CaptureRequest::new(scene, w, h)).unwrap();
    let bits = ctx.properties.limits.sub_texel_precision_bits as i32;
    let texel = |x: isize, y: isize| {
        let t = texels[y.clamp(0, n as isize - 1) as usize * n + x.clamp(0, n as isize - 1) as usize];
        [0, 1, 2].map(|c| t[c] as f64 / 255.0 * 2.0 - 1.0)
    };
    let sample = |u: f64, v: f64| {
        let (fx, fy) = (u * n as f64 - 0.5, v * n as f64 - 0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let mut out = [0.0; 3];
        for (dx, dy, wt) in [(0, 0, (1.0 - tx) * (1.0 - ty)), (1, 0, tx * (1.0 - ty)), (0, 1, (1.0 - tx) * ty), (1, 1, tx * ty)] {
            let t = texel(x0 as isize + dx, y0 as isize + dy);
            for c in 0..3 {
                out[c] += wt * t[c];
            }
        }
        out
    };
    let (t, b, nz) = (DVec3::X, -DVec3::Y, DVec3::Z);
    let eye = DVec3::new(0.0, 0.0, 3.0);
    let tan = 25f64.to_radians().tan();
    let aspect = w as f64 / h as f64;
    let step = 2f64.powi(-bits) / n as f64;
    let mut checked = 0;
    let mut spread_sum = 0.0;
    let mut range = (f64::MAX, f64::MIN);
    for py in (2..h - 2).step_by(4) {
        for px in (2..w - 2).step_by(4) {
            let d = DVec3::new(((px as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan * aspect, (1.0 - (py as f64 + 0.5) / h as f64 * 2.0) * tan, -1.0).normalize();
            let p = eye + d * (-eye.z / d.z);
            // Inside the plane with a texel to spare (the clamp-to-edge border is not checked).
            if p.x.abs() > 0.95 || p.y.abs() > 0.95 {
                continue;
            }
            let (u, v) = ((p.x + 1.0) * 0.5, (1.0 - p.y) * 0.5);
            let view = (eye - p).normalize();
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for (du, dv) in [(0.0, 0.0), (step, 0.0), (-step, 0.0), (0.0, step), (0.0, -step)] {
                let m = sample(u + du, v + dv);
                // The filtered value carries the format's own precision at best: each UNORM
                // channel within one unit in its last place, 1/255 (rounded or truncated:
                // llvmpipe filters 8-bit texels in 8-bit fixed point), so 2/255 once decoded
                // to [−1, 1].
                for corner in 0..8 {
                    let q = 2.0 / 255.0;
                    let e = [corner & 1, corner >> 1 & 1, corner >> 2 & 1].map(|bit| if bit == 1 { q } else { -q });
                    let nm = (t * (m[0] + e[0]) + b * (m[1] + e[1]) + nz * (m[2] + e[2])).normalize();
                    let r = 2.0 * whiteout_engine::techniques::forward::brdf_cos_f64(nm, light, view, [0.8; 3], 0.6)[0];
                    lo = lo.min(r);
                    hi = hi.max(r);
                }
            }
            let gpu = frame.hdr[((py * w + px) * 4) as usize].to_f64();
            // float16 storage (2^-11 relative, half an ulp each way) and f32 shading (2^-16).
            let slack = gpu.abs() * 2f64.powi(-11) + hi.abs() * 2f64.powi(-16);
            assert!(gpu >= lo - slack && gpu <= hi + slack, "pixel ({px}, {py}) at uv ({u:.3}, {v:.3}): GPU {gpu} outside the twin's [{lo}, {hi}]");
            spread_sum += hi - lo;
            range = (range.0.min(gpu), range.1.max(gpu));
            checked += 1;
        }
    }
    assert!(checked > 400, "only {checked} pixels on the plane");
    // The map matters: the ripple moves the radiance across the plane by far more than the
    // width of the range the twin allows at a pixel.
    let width = spread_sum / checked as f64;
    assert!(range.1 - range.0 > 10.0 * width, "radiance spans only [{}, {}] against a window of {width:e}", range.0, range.1);
    println!("{checked} pixels within the twin's range (mean width {width:.2e}); radiance spans [{:.3}, {:.3}]", range.0, range.1);
    support::finish_clean(ctx);
}
