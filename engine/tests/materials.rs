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
    let ctx = Context::new(&ContextDesc::default()).unwrap();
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
