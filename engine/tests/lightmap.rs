//! Light maps on the GPU: the procedural room drawn with a light map of one constant per face
//! shows each face's own constant (times the albedo) and nothing else lights it; drawn with the
//! f64 bake of a point light, every pixel shows the bake, bilinearly filtered at the light-map
//! coordinate the pixel sees, over thousands of texels of all five tiles; the built-in room's
//! baked light map is its f64 bake. The expected light map and the pixels' light-map
//! coordinates come from the room's definition, written out here (`Wall`, `twin_map`): none of
//! `lighting::lightmap`'s faces, tiles or mesh.
mod support;
use glam::DVec3;
use std::collections::HashSet;
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::lighting::lightmap::{bake_point_light_f64, constant_tiles, write_exr};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::forward::LIGHTMAP_SIZE;

/// The forward shader's constant albedo (`glsl/forward/lit.frag`).
const ALBEDO: [f64; 3] = [0.72, 0.18, 0.16];
/// Floor, ceiling, left, right, back: float16-exact values.
const FACES: [[f64; 3]; 5] = [[0.5, 0.25, 0.125], [0.25, 0.5, 0.125], [0.125, 0.25, 0.5], [0.5, 0.5, 0.25], [0.25, 0.125, 0.5]];

#[test]
fn each_face_of_the_room_samples_its_own_light_map_tile() {
    let dir = std::env::temp_dir().join(format!("whiteout-lightmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = LIGHTMAP_SIZE;
    write_exr(&dir.join("tiles.exr"), &constant_tiles(FACES, w, h), w, h).unwrap();
    let text = r#"
[scene]
name = "room"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "room"
room = { size = 4.0 }
lightmap = "tiles.exr"
[[instance]]
mesh = "room"
[[camera]]
name = "c"
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_deg = 60.0
"#;
    let scene = Scene::parse("room.toml", text, &dir).unwrap();
    let (width, height) = (160u32, 90u32);
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let req = CaptureRequest::new(scene, width, height);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let pixel = |x: f64, y: f64| {
        let (i, j) = ((x * width as f64) as usize, (y * height as f64) as usize);
        let p = &frame.hdr[(j * width as usize + i) * 4..][..3];
        [p[0].to_f64(), p[1].to_f64(), p[2].to_f64()]
    };
    // Where each face is seen through the open side: camera at z = 5, 60° vertical field of view.
    let samples = [(0.5, 0.92, 0), (0.5, 0.08, 1), (0.25, 0.5, 2), (0.75, 0.5, 3), (0.5, 0.5, 4)];
    for (x, y, face) in samples {
        let got = pixel(x, y);
        for c in 0..3 {
            // Lambert: the light map holds irradiance, radiance is albedo / π · E.
            let want = ALBEDO[c] / std::f64::consts::PI * FACES[face][c];
            // Texture and target are float16: two roundings of at most 2^-11 relative each, plus
            // the f32 arithmetic (a few 2^-24).
            assert!((got[c] - want).abs() <= want * (2.0 * 2f64.powi(-11) + 8.0 * 2f64.powi(-24)) + 1e-7, "face {face} at ({x},{y}) channel {c}: {} vs {want}", got[c]);
        }
    }
    support::finish_clean(ctx);
}

/// The built-in room's light (`demo/scenes/lightmap_room.exr` is its bake): off-centre, near the
/// ceiling, so each wall sees it at angles and distances that vary across the wall.
const LIGHT: [f64; 3] = [0.3, 1.4, -0.4];
const INTENSITY: [f64; 3] = [6.0, 5.4, 4.6];

/// The room, from its definition: a cube of side 4 centred at the origin, open towards +z
/// (where the camera stands), with five walls. Each wall has a light-map unwrap (a, b) ∈ [0, 1]²
/// and a tile of a 3 × 2 atlas (floor, ceiling, left, right, back: tiles 0–4, row-major), the
/// unwrap filling the tile inset by one texel on each side.
const HALF: f64 = 2.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Wall {
    Floor,
    Ceiling,
    Left,
    Right,
    Back,
}
const WALLS: [Wall; 5] = [Wall::Floor, Wall::Ceiling, Wall::Left, Wall::Right, Wall::Back];

impl Wall {
    /// The axis its plane is normal to (0 x, 1 y, 2 z), the plane's coordinate on it, and the
    /// inward normal.
    fn plane(self) -> (usize, f64, DVec3) {
        match self {
            Wall::Floor => (1, -HALF, DVec3::Y),
            Wall::Ceiling => (1, HALF, -DVec3::Y),
            Wall::Left => (0, -HALF, DVec3::X),
            Wall::Right => (0, HALF, -DVec3::X),
            Wall::Back => (2, -HALF, DVec3::Z),
        }
    }

    /// The unwrap of a point on the wall: floor (x, z), ceiling (x, −z), left (−z, y), right
    /// (z, y), back (x, y), each coordinate taken from [−2, 2] to [0, 1].
    fn unwrap(self, p: DVec3) -> [f64; 2] {
        let s = |x: f64| (x + HALF) / (2.0 * HALF);
        match self {
            Wall::Floor => [s(p.x), s(p.z)],
            Wall::Ceiling => [s(p.x), s(-p.z)],
            Wall::Left => [s(-p.z), s(p.y)],
            Wall::Right => [s(p.z), s(p.y)],
            Wall::Back => [s(p.x), s(p.y)],
        }
    }

    /// The point of the wall at unwrap (a, b).
    fn point(self, [a, b]: [f64; 2]) -> DVec3 {
        let t = |x: f64| 2.0 * HALF * x - HALF;
        match self {
            Wall::Floor => DVec3::new(t(a), -HALF, t(b)),
            Wall::Ceiling => DVec3::new(t(a), HALF, -t(b)),
            Wall::Left => DVec3::new(-HALF, t(b), -t(a)),
            Wall::Right => DVec3::new(HALF, t(b), t(a)),
            Wall::Back => DVec3::new(t(a), t(b), -HALF),
        }
    }

    /// Its tile's block of texels in a `w` × `h` map: first column and row, width and height.
    fn block(self, w: usize, h: usize) -> [usize; 4] {
        let k = WALLS.iter().position(|&x| x == self).unwrap();
        let (bw, bh) = (w / 3, h / 2);
        [k % 3 * bw, k / 3 * bh, bw, bh]
    }

    /// Texel coordinates (texel centres at integers) of unwrap (a, b).
    fn texel_of(self, [a, b]: [f64; 2], w: usize, h: usize) -> [f64; 2] {
        let [x0, y0, bw, bh] = self.block(w, h).map(|v| v as f64);
        [x0 + 1.0 + a * (bw - 2.0) - 0.5, y0 + 1.0 + b * (bh - 2.0) - 0.5]
    }
}

/// The light map the room's point light gives, from the definition: each texel of a wall's
/// block holds the irradiance E = I · max(0, cos θ) / d² at the wall point of its centre (the
/// unwrap clamped to the wall, so the ring around a tile repeats its edge); other texels are 0.
fn twin_map(light: DVec3, intensity: [f64; 3], w: usize, h: usize) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; w * h];
    for wall in WALLS {
        let [x0, y0, bw, bh] = wall.block(w, h);
        let n = wall.plane().2;
        for j in y0..y0 + bh {
            for i in x0..x0 + bw {
                let ab = [(i - x0, bw), (j - y0, bh)].map(|(t, b)| ((t as f64 + 0.5 - 1.0) / (b as f64 - 2.0)).clamp(0.0, 1.0));
                let to_light = light - wall.point(ab);
                let d2 = to_light.length_squared();
                let cos = (n.dot(to_light) / d2.sqrt()).max(0.0);
                out[j * w + i] = intensity.map(|c| c * cos / d2);
            }
        }
    }
    out
}

/// The nearest wall the ray from `eye` along `r` meets from inside, and the light-map texel
/// coordinate there.
fn hit(eye: DVec3, r: DVec3, w: usize, h: usize) -> Option<(Wall, [f64; 2])> {
    let mut best: Option<(f64, Wall, [f64; 2])> = None;
    for wall in WALLS {
        let (axis, c, n) = wall.plane();
        if r.dot(n) >= 0.0 {
            continue;
        }
        let s = (c - eye[axis]) / r[axis];
        let p = eye + r * s;
        let inside = (0..3).filter(|&a| a != axis).all(|a| p[a].abs() <= HALF);
        if s > 0.0 && inside && best.is_none_or(|(t, _, _)| s < t) {
            best = Some((s, wall, wall.texel_of(wall.unwrap(p), w, h)));
        }
    }
    best.map(|(_, k, t)| (k, t))
}

#[test]
fn the_room_twin_unwraps_and_bakes_like_its_definition() {
    // Round trips and the clamp: a wall's unwrap of its own point, and its block's corners.
    for wall in WALLS {
        for ab in [[0.0, 0.0], [0.25, 0.75], [1.0, 0.5]] {
            let back = wall.unwrap(wall.point(ab));
            assert!((back[0] - ab[0]).abs() < 1e-15 && (back[1] - ab[1]).abs() < 1e-15, "{wall:?} {ab:?} -> {back:?}");
        }
    }
    // The floor point below a light at (0, 1, 0), 3 units away and facing it: E = I / 9 at the
    // texel whose centre is the floor's centre — the block's middle, texel coordinate 95.5 of 192
    // for a block [64, 128) inset to 62 texels: a = 0.5 there.
    let map = twin_map(DVec3::new(0.0, 1.0, 0.0), [9.0; 3], 192, 128);
    assert_eq!(Wall::Floor.texel_of([0.5, 0.5], 192, 128), [31.5, 31.5]);
    let centre = (map[31 * 192 + 31][0] + map[31 * 192 + 32][0] + map[32 * 192 + 31][0] + map[32 * 192 + 32][0]) / 4.0;
    assert!((centre - 1.0).abs() < 1e-3, "{centre}");
    assert_eq!(map[100 * 192 + 170], [0.0; 3], "the sixth tile is unused");
}

/// The light map, drawn: the room lit only by the f64 bake of a point light (no light in the
/// scene, no ambient, no fog). A pixel whose whole footprint sees one face shows albedo/π · E,
/// with E the bilinear filter of the light map at the light-map coordinate of the pixel centre,
/// which is found here by casting the pixel's ray at the room's walls and unwrapping the point
/// hit (`hit`, from the room's definition, not its mesh). The check is against the light map the
/// definition gives (`twin_map`, not the bake that was uploaded), at thousands of pixels over
/// all five tiles: a
/// light map uploaded transposed, flipped, shifted by a texel or read from another tile shows a
/// different value (neighbouring texels differ by ~5–10% of E, far more than the tolerance).
#[test]
fn pixels_show_the_f64_bake_filtered_where_they_see_it() {
    let dir = std::env::temp_dir().join(format!("whiteout-lightmap-bake-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = LIGHTMAP_SIZE;
    let bake = bake_point_light_f64(4.0, DVec3::from(LIGHT), INTENSITY, w, h);
    write_exr(&dir.join("bake.exr"), &bake, w, h).unwrap();
    // float16- and f32-exact albedo, so the shader's albedo/π·E has no rounding in the albedo.
    let albedo = [0.75f64, 0.5, 0.25];
    let text = r#"
[scene]
name = "room_bake"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "room"
room = { size = 4.0 }
lightmap = "bake.exr"
albedo = [0.75, 0.5, 0.25]
[[instance]]
mesh = "room"
[[camera]]
name = "c"
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_deg = 60.0
"#;
    let scene = Scene::parse("room_bake.toml", text, &dir).unwrap();
    let (width, height) = (320u32, 180u32);
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let limits = ctx.properties.limits;
    let req = CaptureRequest::new(scene, width, height);
    let (frame, _) = render_frames(&ctx, &req).unwrap();

    // The camera (camera::look_at_rh and perspective_vk): eye (0, 0, 5) looking down −z with +y
    // up, so view axes are world axes; pixel (x, y) at NDC (2x/W − 1, 2y/H − 1), y down.
    let eye = DVec3::new(0.0, 0.0, 5.0);
    let tan = (30.0f64).to_radians().tan();
    let aspect = width as f64 / height as f64;
    let ray = |x: f64, y: f64| DVec3::new((2.0 * x / width as f64 - 1.0) * aspect * tan, -(2.0 * y / height as f64 - 1.0) * tan, -1.0);
    let hit = |r: DVec3| hit(eye, r, w, h);
    // The expected light map from the room's definition, not the bake that was uploaded.
    let expected = twin_map(DVec3::from(LIGHT), INTENSITY, w, h);
    let texel = |i: usize, j: usize, c: usize| expected[j * w + i][c];

    // Tolerance, per pixel and channel, for E (the shader's radiance is albedo/π·E):
    //  - storage: the bake is written as f32 and uploaded as float16 (round to nearest), each
    //    texel within (2⁻²⁴ + 2⁻¹¹)·|T| of the bake, so the filter of the stored map is within
    //    that times max|T| of the filter of the bake;
    //  - filter weights: the sampler's fractional position has `subTexelPrecisionBits` b bits,
    //    so each weight is off by ≤ 2⁻ᵇ; the bilinear interpolant is linear in each weight, off
    //    by ≤ 2⁻ᵇ·(D_x + D_y), D the largest difference of neighbouring texels around;
    //  - position: the rasterizer snaps vertices to 2^−`subPixelPrecisionBits` pixel, and the
    //    f32 transforms and interpolation add ≲ 1e-5 pixel and ≲ 1e-4 texel: the light-map
    //    coordinate is off by ≤ (2^−sp + 2⁻¹²) pixel × its pixel Jacobian + 1e-4 texel, which
    //    moves the interpolant by ≤ that × D (per axis);
    //  - the filter's and shader's f32 arithmetic: ≤ 8u·max|T| and 8u of the value (albedo/π,
    //    exp(−0) of the fog, which GLSL allows a few ulps);
    //  - the float16 colour target and the resolve: two roundings, ≤ 1 ulp (2⁻¹⁰ relative)
    //    each, either rounding mode.
    // No smoothness of E is assumed: the reference is the filter of the bake's own texels.
    let (sub_texel, sub_pixel) = (2f64.powi(-(limits.sub_texel_precision_bits as i32)), 2f64.powi(-(limits.sub_pixel_precision_bits as i32)));
    let u32_ = f64::from(f32::EPSILON) / 2.0;
    let margin = 0.75;
    let mut seen: Vec<HashSet<(usize, usize)>> = vec![HashSet::new(); WALLS.len()];
    let (mut checked, mut worst) = (0usize, (0.0f64, String::new()));
    for py in 0..height as usize {
        for px in 0..width as usize {
            let (cx, cy) = (px as f64 + 0.5, py as f64 + 0.5);
            let Some((k, [x, y])) = hit(ray(cx, cy)) else { continue };
            // The whole pixel (and more) on face k: no MSAA sample sees another face.
            let corners = [(-margin, -margin), (margin, -margin), (-margin, margin), (margin, margin)];
            if !corners.iter().all(|&(ox, oy)| hit(ray(cx + ox, cy + oy)).is_some_and(|(f, _)| f == k)) {
                continue;
            }
            let at = |ox: f64, oy: f64| hit(ray(cx + ox, cy + oy)).unwrap().1;
            let (xr, xl, yd, yu) = (at(0.5, 0.0), at(-0.5, 0.0), at(0.0, 0.5), at(0.0, -0.5));
            // Texel coordinates per pixel, per axis (|∂/∂px| + |∂/∂py|), with 10% over the secant.
            let jac = [0, 1].map(|c| 1.1 * ((xr[c] - xl[c]).abs() + (yd[c] - yu[c]).abs()));
            let shift = [0, 1].map(|c| (sub_pixel + 2f64.powi(-12)) * jac[c] + 1e-4);
            let (i0, j0) = (x.floor() as usize, y.floor() as usize);
            let (ax, ay) = (x - i0 as f64, y - j0 as f64);
            seen[k as usize].insert((i0, j0));
            // The wall's block of the map (its unwrap is inset one texel in it): the
            // neighbourhood for D stays in it, as the filter does.
            let [bx0, by0, bw, bh] = k.block(w, h);
            let (bx1, by1) = (bx0 + bw, by0 + bh);
            assert!(i0 >= bx0 && i0 + 1 < bx1 && j0 >= by0 && j0 + 1 < by1, "face {k:?}: footprint ({i0}, {j0}) leaves its tile");
            let got = &frame.hdr[(py * width as usize + px) * 4..][..3];
            checked += 1;
            for c in 0..3 {
                let t = |i: usize, j: usize| texel(i, j, c);
                let filtered = (1.0 - ay) * ((1.0 - ax) * t(i0, j0) + ax * t(i0 + 1, j0)) + ay * ((1.0 - ax) * t(i0, j0 + 1) + ax * t(i0 + 1, j0 + 1));
                let (mut dx, mut dy, mut tmax) = (0.0f64, 0.0f64, 0.0f64);
                for j in j0.saturating_sub(1).max(by0)..=(j0 + 2).min(by1 - 1) {
                    for i in i0.saturating_sub(1).max(bx0)..=(i0 + 2).min(bx1 - 1) {
                        tmax = tmax.max(t(i, j).abs());
                        if i + 1 < bx1 && i < i0 + 2 {
                            dx = dx.max((t(i + 1, j) - t(i, j)).abs());
                        }
                        if j + 1 < by1 && j < j0 + 2 {
                            dy = dy.max((t(i, j + 1) - t(i, j)).abs());
                        }
                    }
                }
                let e_tol = (2f64.powi(-24) + 2f64.powi(-11)) * tmax + sub_texel * (dx + dy) + shift[0] * dx + shift[1] * dy + 8.0 * u32_ * tmax;
                let want = albedo[c] / std::f64::consts::PI * filtered;
                let tol = (albedo[c] / std::f64::consts::PI * e_tol + 8.0 * u32_ * want) * (1.0 + 2.0 * 2f64.powi(-10)) + 2.0 * 2f64.powi(-10) * want;
                let err = (got[c].to_f64() - want).abs();
                assert!(err <= tol, "pixel ({px}, {py}) on face {k:?}, light-map texel ({x:.3}, {y:.3}), channel {c}: {} vs the bake's {want} (error {err:e} > derived tolerance {tol:e})", got[c]);
                if err / tol > worst.0 {
                    worst = (err / tol, format!("pixel ({px}, {py}) face {k:?} channel {c}: error {err:e}, tolerance {tol:e}"));
                }
            }
        }
    }
    let counts: Vec<usize> = seen.iter().map(HashSet::len).collect();
    eprintln!("{checked} pixels checked; distinct texel footprints per face {counts:?}; worst error / tolerance {:.3} ({})", worst.0, worst.1);
    // Every tile is sampled over hundreds of its texels (a tile is 62 × 62 of them).
    assert!(counts.iter().all(|&n| n >= 300), "texels sampled per face: {counts:?}");
    support::finish_clean(ctx);
}

/// The built-in lightmap scene's EXR is the light map its room and light give (`twin_map`, from
/// the room's definition), within one f32 rounding. The golden contract: only
/// `WHITEOUT_UPDATE_GOLDENS=1` with `lightmap` among `WHITEOUT_GOLDEN_SCENES`
/// (`ci/update-goldens.sh lightmap`) writes it, from the engine's bake
/// (`bake_point_light_f64`); otherwise a missing or different one puts that bake under the
/// target directory's `golden-report/` and fails. A bake that drifts from the definition fails
/// here however often it is written.
#[test]
fn built_in_room_light_map_is_its_f64_bake() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/lightmap_room.exr");
    let (w, h) = LIGHTMAP_SIZE;
    let expected = twin_map(DVec3::from(LIGHT), INTENSITY, w, h);
    let file = path.exists().then(|| whiteout_engine::assets::load_exr_rgb(&path).unwrap());
    // Stored as f32: one rounding (half an f32 epsilon, relative) of a value the twin computes
    // in another order of f64 operations (a few 1e-16 relative).
    let matches = file.as_ref().is_some_and(|f| {
        (f.width, f.height) == (w, h)
            && f.data.iter().zip(&expected).all(|(a, b)| (0..3).all(|c| (a[c] as f64 - b[c]).abs() <= b[c].abs() * f64::from(f32::EPSILON)))
    });
    if matches {
        return;
    }
    let baked = bake_point_light_f64(4.0, DVec3::from(LIGHT), INTENSITY, w, h);
    if whiteout_ci::update_requested("lightmap") {
        write_exr(&path, &baked, w, h).unwrap();
        eprintln!("WHITEOUT_UPDATE_GOLDENS=1: wrote {}", path.display());
        return;
    }
    let report = whiteout_ci::report_dir(Path::new(env!("CARGO_TARGET_TMPDIR")));
    std::fs::create_dir_all(&report).unwrap();
    write_exr(&report.join("lightmap_room.exr"), &baked, w, h).unwrap();
    let what = if file.is_some() { "differs from the room's light map:" } else { "is missing:" };
    panic!("{} {what} the engine's bake is in {} (ci/update-goldens.sh lightmap accepts it)", path.display(), report.display());
}

