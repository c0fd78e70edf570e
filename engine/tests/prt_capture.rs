//! `cube_capture` → `sh_project` in a real frame graph, under validation: a light card's
//! coefficients against an f64 twin that rasterizes the same card into the same atlas texels
//! (so face orientation, the face matrices and the card's placement are all checked), and the
//! coefficients following the card as it orbits. The hero is a torus whose bake is cached in
//! the tests' own directory (`support::test_cache`).
mod support;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;
use whiteout_engine::sh::basis::coefficient_count;
use whiteout_engine::sh::cube::{atlas_texel, face_direction};
use whiteout_engine::techniques::prt::sh_project::{sh_project_f64, tree_error_bound};
use whiteout_engine::techniques::prt::sh_twin::texel_weights;

const FACE: usize = 32;
const RADIANCE: f64 = 8.0; // exact in float16

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    support::test_cache();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

/// A torus hero at the origin (captured from (0, 0.2, 0)), black surroundings, one card.
fn scene(card: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"capture_test\"\nambient = [0.0, 0.0, 0.0]\nbackground = [0.0, 0.0, 0.0]\n\
         [[mesh]]\nname = \"hero\"\ntorus = {{ major = 0.3, minor = 0.1, rings = 16, sides = 8 }}\n\
         [[instance]]\nmesh = \"hero\"\n\
         [[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [prt]\nhero = \"hero\"\norder = 4\nface_size = {FACE}\nsamples = 8\nbounces = 0\ncapture_offset = [0.0, 0.2, 0.0]\n\
         [[light_card]]\n{card}\nradiance = [{RADIANCE}, {h}, {q}]\n",
        h = RADIANCE / 2.0,
        q = RADIANCE / 4.0
    );
    Scene::parse("capture_test.toml", &text, std::path::Path::new(".")).unwrap()
}

/// Whether the ray from `eye` along `d` hits the square of half-size `h` at `c` facing `eye`
/// (the construction of light_card.vert, in f64).
fn hits_card(eye: [f64; 3], d: [f64; 3], c: [f64; 3], h: f64) -> bool {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let norm = |a: [f64; 3]| { let l = dot(a, a).sqrt(); a.map(|v| v / l) };
    let dir = norm(sub(eye, c));
    let up = if dir[1].abs() < 0.99 { [0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0] };
    let right = norm(cross(up, dir));
    let up2 = cross(dir, right);
    let denom = dot(d, dir);
    if denom >= 0.0 {
        return false;
    }
    let t = dot(sub(c, eye), dir) / denom;
    let p = [eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]];
    let q = sub(p, c);
    dot(q, right).abs() <= h && dot(q, up2).abs() <= h
}

/// The f64 twin of a capture whose texel sees `hit(direction)` at its centre and shows
/// `radiance(hit)`: the SH coefficients, and per coefficient a tolerance of the tree's rounding
/// bound plus the weight (at `scale`) of texels whose hit a hundredth of a texel could change.
fn capture_twin<T: PartialEq>(hit: impl Fn([f64; 3]) -> T, radiance: impl Fn(&T) -> [f64; 3], scale: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let k = coefficient_count(4);
    let mut atlas = vec![[0.0; 3]; 6 * FACE * FACE];
    let mut ambiguous = vec![0.0; k];
    for (t, texel) in atlas.iter_mut().enumerate() {
        let (f, i, j) = atlas_texel(t, FACE);
        let at = |di: f64, dj: f64| {
            let u = 2.0 * (i as f64 + 0.5 + di) / FACE as f64 - 1.0;
            let v = 2.0 * (j as f64 + 0.5 + dj) / FACE as f64 - 1.0;
            hit(face_direction(f, u, v))
        };
        let centre = at(0.0, 0.0);
        *texel = radiance(&centre);
        if [(0.01, 0.0), (-0.01, 0.0), (0.0, 0.01), (0.0, -0.01)].iter().any(|&(di, dj)| at(di, dj) != centre) {
            for (a, w) in ambiguous.iter_mut().zip(texel_weights(4, FACE, t)) {
                *a += w.abs() * scale;
            }
        }
    }
    let coeffs = sh_project_f64(4, FACE, &atlas, None);
    let bound = tree_error_bound(4, FACE, &atlas, None);
    (coeffs, ambiguous.iter().zip(&bound).map(|(a, b)| a + b[0]).collect())
}

/// The f64 twin of the capture of one card: texel centres inside it get its radiance.
fn twin(eye: [f64; 3], centre: [f64; 3], half: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let card = [RADIANCE, RADIANCE / 2.0, RADIANCE / 4.0];
    capture_twin(|d| hits_card(eye, d, centre, half), |&hit| if hit { card } else { [0.0; 3] }, RADIANCE)
}

fn capture(ctx: &Context, s: Scene, time: f64) -> Vec<[f32; 3]> {
    let req = CaptureRequest { time: Some(time), ..CaptureRequest::new(s, 32, 18) };
    let (_, stats) = render_frames(ctx, &req).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings), (0, 0), "validation: {:?}", ctx.validation_messages());
    for p in ["cube_capture", "sh_project", "prt_transfer", "forward"] {
        assert!(stats.passes.iter().any(|q| q == p), "{p} not live in {:?}", stats.passes);
    }
    stats.sh_coefficients.expect("a PRT scene reports its SH coefficients")
}

#[test]
fn cube_capture_of_a_light_card_matches_its_f64_twin() {
    let ctx = ctx();
    // The card 1.5 m from the capture point towards +x, a little up and behind: it lands on
    // the +X face, off centre, so a wrong face orientation or matrix moves it.
    let gpu = capture(&ctx, scene("position = [1.5, 0.5, -0.4]\nsize = 0.6"), 0.0);
    let (cpu, tol) = twin([0.0, 0.2, 0.0], [1.5, 0.5, -0.4], 0.3);
    assert!(cpu[0][0] > 0.1, "the twin sees the card: c0 = {}", cpu[0][0]);
    for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
        // Red carries RADIANCE; green and blue are halves and quarters, so the tolerance scales.
        for (ch, scale) in [1.0, 0.5, 0.25].iter().enumerate() {
            let e = (g[ch] as f64 - c[ch]).abs();
            assert!(e <= tol[i] * scale, "c{i}[{ch}]: gpu {} twin {} (tolerance {})", g[ch], c[ch], tol[i] * scale);
        }
    }
    // The card is at +x: Y11 = −K·x, so c3 is negative, as large as band 1 gets.
    assert!(gpu[3][0] < 0.0 && gpu[3][0].abs() > gpu[1][0].abs() && gpu[3][0].abs() > gpu[2][0].abs(), "{:?}", &gpu[..4]);
    support::finish_clean(ctx);
}

#[test]
fn sh_lighting_follows_an_orbiting_light_card() {
    let ctx = ctx();
    // An orbit of radius 1.5 about (0, 0.4, 0) at 1 rad/s: at t = 0 the card is at +x, at
    // t = π/2 at +z (orbit angle a: (r·cos a, ·, r·sin a)).
    let s = scene("position = [0.0, 0.4, 0.0]\nsize = 0.5\norbit = { radius = 1.5, speed = 1.0 }");
    let a = capture(&ctx, s.clone(), 0.0);
    let b = capture(&ctx, s, std::f64::consts::FRAC_PI_2);
    // Band 1 points at the card: (−c11, −c1−1, c10) ∝ its direction.
    let dir = |c: &[[f32; 3]]| [-c[3][0], -c[1][0], c[2][0]];
    let (da, db) = (dir(&a), dir(&b));
    assert!(da[0] > 0.0 && da[0] > da[2].abs() * 5.0, "t = 0: band 1 should point to +x: {da:?}");
    assert!(db[2] > 0.0 && db[2] > db[0].abs() * 5.0, "t = π/2: band 1 should point to +z: {db:?}");
    // The same card at the same distance: c0 is unchanged to within the capture's texel
    // coverage (a few per cent at 32²).
    eprintln!("c0 at t = 0 and π/2: {} and {} (relative difference {:.2e}, tolerance 0.1)", a[0][0], b[0][0], ((a[0][0] - b[0][0]) / a[0][0]).abs());
    assert!((a[0][0] - b[0][0]).abs() < 0.1 * a[0][0], "c0 {} vs {}", a[0][0], b[0][0]);
    support::finish_clean(ctx);
}

/// The torus hero under the sunrise sky (sun extracted and added back as a cone), seen close.
fn lit_scene(knobs: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"prt_knobs\"\nambient = [0.0, 0.0, 0.0]\n\
         [sky]\nexr = \"/usr/share/blender/datafiles/studiolights/world/sunrise.exr\"\nintensity = 0.15\n\
         [[mesh]]\nname = \"hero\"\ntorus = {{ major = 0.5, minor = 0.2, rings = 24, sides = 12 }}\nalbedo = [0.8, 0.8, 0.8]\nroughness = 0.9\n\
         [[instance]]\nmesh = \"hero\"\nrotation_deg = [70.0, 0.0, 0.0]\n\
         [[camera]]\nname = \"c\"\nposition = [0.0, 0.3, 1.8]\ntarget = [0.0, 0.0, 0.0]\n\
         [prt]\nhero = \"hero\"\norder = 3\nface_size = 16\nsamples = 16\nbounces = 0\n{knobs}\n"
    );
    Scene::parse("prt_knobs.toml", &text, std::path::Path::new(".")).unwrap()
}

fn frame(ctx: &Context, s: Scene) -> Vec<u8> {
    let (f, stats) = render_frames(ctx, &CaptureRequest::new(s, 96, 64)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
    f.ldr
}

fn max_code_difference(a: &[u8], b: &[u8]) -> u8 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

#[test]
fn band_one_per_pixel_without_a_bump_equals_the_per_vertex_dot_product() {
    let ctx = ctx();
    // Interpolation is linear, so dotting band 1 per pixel with the unrotated transfer gives
    // what the vertex shader's dot product interpolates to: equal up to fp32 rounding.
    let vertex = frame(&ctx, lit_scene("l1_per_pixel = false"));
    let pixel = frame(&ctx, lit_scene("l1_per_pixel = true\nbump = 0.0"));
    assert!(max_code_difference(&vertex, &pixel) <= 1, "per-pixel band 1 differs by {} code values", max_code_difference(&vertex, &pixel));
    // A bump rotates band 1 per pixel: the picture changes.
    let bumped = frame(&ctx, lit_scene("l1_per_pixel = true\nbump = 0.5"));
    assert!(max_code_difference(&vertex, &bumped) > 4, "the bump does not change the shading");
    // So does the ringing window on the transfer.
    let hann = frame(&ctx, lit_scene("window = \"hann\""));
    assert!(max_code_difference(&vertex, &hann) > 2, "the window does not change the shading");
    support::finish_clean(ctx);
}

#[test]
fn a_corrupt_prt_cache_is_reported_and_rebaked() {
    let ctx = ctx();
    // Its own name, so its cache file is not one the other tests read concurrently.
    let s = Scene { name: "corrupt_cache_test".into(), ..scene("position = [1.5, 0.5, -0.4]\nsize = 0.6") };
    let path = whiteout_engine::techniques::prt::transfer::cache_path(&s, s.prt.as_ref().unwrap());
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, b"WPRT but not really a PRT file").unwrap();
    let objects = whiteout_engine::renderer::SceneObjects::new(&ctx, &s).unwrap();
    let bake = objects.technique_stats(0).unwrap()["prt_bake"].clone();
    objects.destroy(&ctx);
    assert_eq!(bake["cached"], false, "a corrupt cache must be re-baked, not used: {bake}");
    let why = bake["baked_because"].as_str().expect("the reason is given").to_string();
    assert!(why.contains(&path.display().to_string()), "the reason names the file: {why}");
    // The re-bake replaced it with a good file, which the next load uses as it is.
    let again = whiteout_engine::renderer::SceneObjects::new(&ctx, &s).unwrap();
    let bake = again.technique_stats(0).unwrap()["prt_bake"].clone();
    assert_eq!((bake["cached"].clone(), bake["baked_because"].clone()), (serde_json::Value::Bool(true), serde_json::Value::Null), "{bake}");
    again.destroy(&ctx);
    support::finish_clean(ctx);
}

/// simple_skin (assimp-testmodels) with TEXCOORD_0 (its bind-pose x, y) and a material whose
/// normal texture is a 32² map of `tilt` ripples (0: flat) at `scale`, written into a scratch
/// directory.
fn skinned_hero_with_normal_map(name: &str, tilt: f64, scale: f64) -> std::path::PathBuf {
    let n = 32usize;
    let texels: Vec<u8> = (0..n * n)
        .flat_map(|i| {
            let (u, v) = ((i % n) as f64 / n as f64, (i / n) as f64 / n as f64);
            let t = [tilt * (std::f64::consts::TAU * 3.0 * u).sin(), tilt * (std::f64::consts::TAU * 2.0 * v).cos(), 1.0];
            let l = (t[0] * t[0] + t[1] * t[1] + 1.0).sqrt();
            let q = |c: f64| ((c / l * 0.5 + 0.5) * 255.0).round() as u8;
            [q(t[0]), q(t[1]), q(t[2]), 255]
        })
        .collect();
    skinned_hero_file(&format!("prt-normal-map-{name}"), &texels, n, serde_json::json!({ "normalTexture": { "index": 0, "scale": scale } }))
}

/// simple_skin with TEXCOORD_0 and a material whose base colour texture is one `rgb` colour
/// (4²) times `factor`.
fn skinned_hero_with_base_color(name: &str, rgb: [u8; 3], factor: f64) -> std::path::PathBuf {
    let texels: Vec<u8> = (0..16).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect();
    // A dielectric of the scene's default roughness: glTF's defaults (metallic 1, roughness 1)
    // are not what the flat comparison draws.
    let material = serde_json::json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "baseColorFactor": [factor, factor, factor, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.45 } });
    skinned_hero_file(&format!("prt-base-color-{name}"), &texels, 4, material)
}

/// simple_skin with TEXCOORD_0 and `material` (`support::skinned_gltf`).
fn skinned_hero_file(dir_name: &str, texels: &[u8], n: usize, material: serde_json::Value) -> std::path::PathBuf {
    support::skinned_gltf::with_material(&std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir_name), texels, n, material)
}

fn skinned_hero_scene(name: &str, hero: &std::path::Path, knobs: &str) -> Scene {
    skinned_hero_scene_with(name, hero, "albedo = [0.8, 0.8, 0.8]\nroughness = 0.9", knobs)
}

/// The hero scene with `material` lines on the hero mesh (none: the file's material).
fn skinned_hero_scene_with(name: &str, hero: &std::path::Path, material: &str, knobs: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"{name}\"\nambient = [0.0, 0.0, 0.0]\n\
         [sky]\nexr = \"/usr/share/blender/datafiles/studiolights/world/sunrise.exr\"\nintensity = 0.15\n\
         [[mesh]]\nname = \"hero\"\ngltf = \"{}\"\n{material}\n\
         [[instance]]\nmesh = \"hero\"\nrotation_deg = [0.0, 20.0, 0.0]\n\
         [[camera]]\nname = \"c\"\nposition = [0.5, 1.0, 3.0]\ntarget = [0.5, 1.0, 0.0]\nfov_deg = 45.0\n\
         [prt]\nhero = \"hero\"\norder = 3\nface_size = 16\nsamples = 16\nbounces = 0\n{knobs}\n",
        hero.display()
    );
    Scene::parse("prt_normal_map.toml", &text, std::path::Path::new(".")).unwrap()
}

/// A hero file whose material is `pbr` (pbrMetallicRoughness) plus `extra` (occlusion,
/// emissive), its texture 0 a 4² image of one colour.
fn skinned_hero_with_material(name: &str, rgb: [u8; 3], pbr: serde_json::Value, extra: serde_json::Value) -> std::path::PathBuf {
    let texels: Vec<u8> = (0..16).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect();
    let mut material = extra;
    material["pbrMetallicRoughness"] = pbr;
    skinned_hero_file(&format!("prt-material-{name}"), &texels, 4, material)
}

/// The hero's resolved HDR frame (RGB) with the file's material, a fixed exposure and `extra`
/// scene tables.
fn hero_hdr_with(ctx: &Context, name: &str, hero: &std::path::Path, extra: &str) -> Vec<[f32; 3]> {
    let fixed = format!("[[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n[shot.tone]\noperator = \"curve\"\n{extra}");
    let (f, stats) = render_frames(ctx, &CaptureRequest::new(skinned_hero_scene_with(name, hero, "", &fixed), 96, 64)).unwrap();
    assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
    f.hdr.chunks_exact(4).map(|p| [p[0].to_f32(), p[1].to_f32(), p[2].to_f32()]).collect()
}

fn hero_hdr(ctx: &Context, name: &str, hero: &std::path::Path) -> Vec<[f32; 3]> {
    hero_hdr_with(ctx, name, hero, "")
}

/// The bound on comparing two linear values each stored as float16 twice (the MSAA target and
/// its resolve), each rounding within 2⁻¹¹ of the value: 2 · 2⁻¹¹ · (|a| + |b|).
fn fp16_bound(a: f32, b: f32) -> f32 {
    2.0 * 2f32.powi(-11) * (a.abs() + b.abs()) + 1e-7
}

/// The file's metallic-roughness material on the PRT hero. The test scene's only direct light
/// is the sun, which the hero skips (it is in the SH), so all the hero's light is the PRT's and
/// the capture's: indirect light, which occlusion scales and emission adds to.
#[test]
fn a_skinned_hero_s_file_material_drives_metal_roughness_occlusion_and_emission() {
    let ctx = ctx();
    let dielectric = serde_json::json!({ "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.45 });
    let none = serde_json::json!({});
    let plain = hero_hdr(&ctx, "prt_mat_plain", &skinned_hero_with_material("plain", [255, 255, 255], dielectric.clone(), none.clone()));
    // Emission: a red emissive texture × (0.5, 0.25, 0.125) adds exactly (0.5, 0, 0) where the
    // hero covers a pixel, a share of it at its edges, nothing elsewhere.
    let e = [0.5f32, 0.0, 0.0];
    let emissive = hero_hdr(&ctx, "prt_mat_emissive", &skinned_hero_with_material("emissive", [255, 0, 0], dielectric.clone(), serde_json::json!({ "emissiveTexture": { "index": 0 }, "emissiveFactor": [0.5, 0.25, 0.125] })));
    let mut covered = 0;
    for (a, b) in plain.iter().zip(&emissive) {
        let d: Vec<f32> = (0..3).map(|c| b[c] - a[c]).collect();
        assert!((0..3).all(|c| d[c] >= -fp16_bound(a[c], b[c]) && d[c] <= e[c] + fp16_bound(a[c], b[c])), "emission must add between 0 and e: {a:?} → {b:?}");
        covered += (0..3).all(|c| (d[c] - e[c]).abs() <= fp16_bound(a[c], b[c])) as usize;
    }
    assert!(covered > 100, "only {covered} pixels gained exactly the emissive factor");
    // Occlusion: black at strength ½ halves the hero's (indirect) light; at strength 0 it
    // changes nothing, bit for bit.
    let occluded = |name: &str, strength: f64| hero_hdr(&ctx, name, &skinned_hero_with_material(name, [0, 0, 0], dielectric.clone(), serde_json::json!({ "occlusionTexture": { "index": 0, "strength": strength } })));
    let half = occluded("prt_mat_occ_half", 0.5);
    let mut halved = 0;
    for (a, b) in plain.iter().zip(&half) {
        assert!((0..3).all(|c| b[c] <= a[c] + fp16_bound(a[c], b[c]) && b[c] >= 0.5 * a[c] - fp16_bound(a[c], b[c])), "occlusion ½ must scale a pixel by ½ … 1: {a:?} → {b:?}");
        halved += (a[0] > 0.01 && (0..3).all(|c| (b[c] - 0.5 * a[c]).abs() <= fp16_bound(0.5 * a[c], b[c]))) as usize;
    }
    assert!(halved > 100, "only {halved} pixels were halved");
    assert_eq!(occluded("prt_mat_occ_zero", 0.0), plain, "occlusion at strength 0 must change nothing");
    // Metallic (B) and roughness (G) from their texture × the factors: B = 0 and G = 1 times
    // metallic 1 and roughness 0.45 is the plain dielectric, bit for bit.
    // Roughness shows in the highlights of a direct light the hero does not skip.
    let light = "[[light]]\nkind = \"directional\"\ndirection = [0.3, 0.5, 1.0]\ncolor = [2.0, 2.0, 2.0]";
    let mr = |name: &str, rgb: [u8; 3], extra: &str| {
        let pbr = serde_json::json!({ "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.45, "metallicRoughnessTexture": { "index": 0 } });
        hero_hdr_with(&ctx, name, &skinned_hero_with_material(name, rgb, pbr, none.clone()), extra)
    };
    assert_eq!(mr("prt_mat_mr_dielectric", [0, 255, 0], ""), plain, "metallic × B = 0, roughness × G = 1 must draw the dielectric");
    let differs = |x: &[[f32; 3]], y: &[[f32; 3]]| x.iter().zip(y).filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > fp16_bound(a[c], b[c]))).count();
    let metal = differs(&plain, &mr("prt_mat_mr_metal", [0, 255, 255], ""));
    assert!(metal > 100, "a metal hero (B = 1) differs from the dielectric on only {metal} pixels");
    let lit_plain = mr("prt_mat_mr_dielectric", [0, 255, 0], light);
    let smooth = differs(&lit_plain, &mr("prt_mat_mr_smooth", [0, 0, 0], light));
    assert!(smooth > 50, "roughness 0 (G = 0) differs from 0.45 under a direct light on only {smooth} pixels");
    support::finish_clean(ctx);
}

/// One pipeline and one material block draw the whole hero: a file whose skinned primitives use
/// two materials is one clear error naming the file when the scene leaves the material to it,
/// and draws when the scene gives the hero its own albedo.
#[test]
fn a_hero_with_two_file_materials_is_an_error_unless_the_scene_gives_its_material() {
    let ctx = ctx();
    let one = skinned_hero_with_material("two-materials", [255, 255, 255], serde_json::json!({ "metallicFactor": 0.0 }), serde_json::json!({}));
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&one).unwrap()).unwrap();
    let mut second = doc["meshes"][0]["primitives"][0].clone();
    second["material"] = serde_json::json!(1);
    doc["meshes"][0]["primitives"].as_array_mut().unwrap().push(second);
    doc["materials"].as_array_mut().unwrap().push(serde_json::json!({ "pbrMetallicRoughness": { "metallicFactor": 1.0 } }));
    let two = one.with_file_name("hero-two-materials.gltf");
    std::fs::write(&two, serde_json::to_string(&doc).unwrap()).unwrap();
    let err = support::setup_error(&ctx, &skinned_hero_scene_with("prt_two_materials", &two, "", ""), "two file materials on the hero must be an error");
    assert!(err.contains(&two.display().to_string()) && err.contains("one material") && err.contains("materials 0, 1"), "{err}");
    let objects = whiteout_engine::renderer::SceneObjects::new(&ctx, &skinned_hero_scene("prt_two_materials_albedo", &two, "")).expect("with a scene albedo the hero draws");
    objects.destroy(&ctx);
    support::finish_clean(ctx);
}

/// The seed's normal-mapped PRT with the hero's own normal texture: band 1 is rotated per pixel
/// to the texture's normals (a flat map leaves the per-vertex picture; a rippled one changes
/// it), and the procedural bump, for heroes without a map, is then ignored.
#[test]
fn a_skinned_hero_s_normal_texture_rotates_band_one_per_pixel() {
    let ctx = ctx();
    let flat = skinned_hero_with_normal_map("flat", 0.0, 1.0);
    let rippled = skinned_hero_with_normal_map("rippled", 0.8, 1.0);
    let objects = whiteout_engine::renderer::SceneObjects::new(&ctx, &skinned_hero_scene("prt_nm_flat", &flat, "")).unwrap();
    let material = objects.technique_stats(0).unwrap()["prt_hero_material"].clone();
    assert!(material["normal_map"] == true && material["file_material"] == false, "the hero's normal texture is loaded (its scene gives the rest of the material): {material}");
    objects.destroy(&ctx);
    let vertex = frame(&ctx, skinned_hero_scene("prt_nm_flat", &flat, "l1_per_pixel = false"));
    let flat_pixel = frame(&ctx, skinned_hero_scene("prt_nm_flat", &flat, "l1_per_pixel = true"));
    // A flat map (128, 128, 255 is within half a code value of flat) leaves the per-vertex dot product.
    assert!(max_code_difference(&vertex, &flat_pixel) <= 2, "a flat normal map changes the hero by {} code values", max_code_difference(&vertex, &flat_pixel));
    let rippled_pixel = frame(&ctx, skinned_hero_scene("prt_nm_rippled", &rippled, "l1_per_pixel = true"));
    assert!(max_code_difference(&vertex, &rippled_pixel) > 4, "the rippled normal map does not change the shading");
    // The texture's scale multiplies its tangent-space x and y: at 0 the ripples flatten out.
    let unscaled = skinned_hero_with_normal_map("rippled-scale-0", 0.8, 0.0);
    let unscaled_pixel = frame(&ctx, skinned_hero_scene("prt_nm_unscaled", &unscaled, "l1_per_pixel = true"));
    assert!(max_code_difference(&vertex, &unscaled_pixel) <= 2, "a rippled map at scale 0 changes the hero by {} code values", max_code_difference(&vertex, &unscaled_pixel));
    let rippled_bumped = frame(&ctx, skinned_hero_scene("prt_nm_rippled", &rippled, "l1_per_pixel = true\nbump = 0.5"));
    assert_eq!(max_code_difference(&rippled_pixel, &rippled_bumped), 0, "with a normal texture the procedural bump must not apply");
    support::finish_clean(ctx);
}

/// A 4 × 4 glTF floor at y = −1 (facing up, UV u = (x + 2)/4) whose 2 × 1 base colour texture
/// is red on its −x half and blue on its +x half, sampled nearest, with metallic 0.
fn two_colour_floor() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("prt-capture-textured-floor");
    std::fs::create_dir_all(&dir).unwrap();
    image::save_buffer(dir.join("halves.png"), &[255, 0, 0, 255, 0, 0, 255, 255], 2, 1, image::ExtendedColorType::Rgba8).unwrap();
    let positions: [[f32; 3]; 4] = [[-2.0, -1.0, -2.0], [2.0, -1.0, -2.0], [2.0, -1.0, 2.0], [-2.0, -1.0, 2.0]];
    let normals = [[0.0f32, 1.0, 0.0]; 4];
    let uvs: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let indices: [u16; 6] = [0, 2, 1, 0, 3, 2];
    let mut bin: Vec<u8> = Vec::new();
    bin.extend(positions.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(normals.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.join("floor.bin"), &bin).unwrap();
    let json = serde_json::json!({
        "asset": { "version": "2.0" }, "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 }, "indices": 3, "material": 0 }] }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0, "roughnessFactor": 1.0 } }],
        "textures": [{ "source": 0, "sampler": 0 }],
        "samplers": [{ "magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071 }],
        "images": [{ "uri": "halves.png" }],
        "buffers": [{ "uri": "floor.bin", "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 }, { "buffer": 0, "byteOffset": 48, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 96, "byteLength": 32 }, { "buffer": 0, "byteOffset": 128, "byteLength": 12 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, -1, -2], "max": [2, -1, 2] },
            { "bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2" },
            { "bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ]
    });
    std::fs::write(dir.join("floor.gltf"), serde_json::to_string(&json).unwrap()).unwrap();
    dir.join("floor.gltf")
}

/// The capture's f64 twin of the floor under ambient `a` only: a texel that sees the floor gets
/// a·(sRGB-decoded texel), red where u < ½, blue beyond; the tolerance per coefficient adds
/// the texels whose floor edge or colour edge a hundredth of a texel could cross.
fn floor_twin(eye: [f64; 3], a: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let sees = |d: [f64; 3]| -> Option<bool> {
        if d[1] >= 0.0 {
            return None;
        }
        let t = (-1.0 - eye[1]) / d[1];
        let (x, z) = (eye[0] + t * d[0], eye[2] + t * d[2]);
        (x.abs() <= 2.0 && z.abs() <= 2.0).then_some((x + 2.0) / 4.0 < 0.5)
    };
    let colour = |hit: &Option<bool>| match hit {
        Some(true) => [a, 0.0, 0.0],
        Some(false) => [0.0, 0.0, a],
        None => [0.0; 3],
    };
    capture_twin(sees, colour, a)
}

/// The capture shades glTF parts with their textured material: a floor red on one half and
/// blue on the other projects to band-1 x coefficients of opposite sign in red and blue, as
/// the twin says (a flat or mean colour would give them the same sign).
#[test]
fn cube_capture_samples_a_gltf_part_s_base_colour_texture() {
    let ctx = ctx();
    let floor = two_colour_floor();
    let text = format!(
        "[scene]\nname = \"capture_textured\"\nambient = [{RADIANCE}, {RADIANCE}, {RADIANCE}]\nbackground = [0.0, 0.0, 0.0]\n\
         [[mesh]]\nname = \"hero\"\ntorus = {{ major = 0.3, minor = 0.1, rings = 16, sides = 8 }}\n\
         [[mesh]]\nname = \"floor\"\ngltf = \"{}\"\n\
         [[instance]]\nmesh = \"hero\"\n[[instance]]\nmesh = \"floor\"\n\
         [[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [prt]\nhero = \"hero\"\norder = 4\nface_size = {FACE}\nsamples = 8\nbounces = 0\ncapture_offset = [0.0, 0.2, 0.0]\n",
        floor.display()
    );
    let s = Scene::parse("capture_textured.toml", &text, std::path::Path::new(".")).unwrap();
    assert!(s.meshes[1].gltf_materials, "the floor is drawn with its glTF material");
    let gpu = capture(&ctx, s, 0.0);
    let (cpu, tol) = floor_twin([0.0, 0.2, 0.0], RADIANCE);
    for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
        for ch in 0..3 {
            let e = (g[ch] as f64 - c[ch]).abs();
            assert!(e <= tol[i], "c{i}[{ch}]: gpu {} twin {} (tolerance {})", g[ch], c[ch], tol[i]);
        }
    }
    // Y11 = −K·x: red (the −x half) has c3 > 0, blue (+x) c3 < 0; green sees nothing.
    assert!(gpu[3][0] > 0.1 && gpu[3][2] < -0.1 && gpu[0][1].abs() < 1e-3, "{:?}", &gpu[..4]);
    support::finish_clean(ctx);
}

/// KHR_texture_transform applies to the hero's textures as to every material's (the hero's
/// material is one of the scene's, `geometry::hero_material`): a red | green base colour
/// texture mapped by scale 0 and offset (¼, ½) onto its red texel's centre draws the hero as an
/// all-red texture does, bit for bit, and differs from the same texture without the transform.
#[test]
fn a_skinned_hero_s_texture_transform_maps_its_uvs() {
    let ctx = ctx();
    let pbr = |texture: serde_json::Value| serde_json::json!({ "pbrMetallicRoughness": { "baseColorTexture": texture, "metallicFactor": 0.0, "roughnessFactor": 0.45 } });
    let red_green: Vec<u8> = (0..4).flat_map(|i| if i % 2 == 0 { [255, 0, 0, 255] } else { [0, 255, 0, 255] }).collect();
    let red: Vec<u8> = (0..4).flat_map(|_| [255, 0, 0, 255]).collect();
    let mapped = serde_json::json!({ "index": 0, "extensions": { "KHR_texture_transform": { "offset": [0.25, 0.5], "scale": [0.0, 0.0] } } });
    let hdr = |dir: &str, texels: &[u8], texture: serde_json::Value| hero_hdr(&ctx, dir, &skinned_hero_file(dir, texels, 2, pbr(texture)));
    let transformed = hdr("prt_tt_mapped", &red_green, mapped);
    let all_red = hdr("prt_tt_red", &red, serde_json::json!({ "index": 0 }));
    let untransformed = hdr("prt_tt_none", &red_green, serde_json::json!({ "index": 0 }));
    let differ = |a: &[[f32; 3]], b: &[[f32; 3]]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert_eq!(differ(&transformed, &all_red), 0, "the transformed texture must sample its red texel everywhere");
    assert!(differ(&untransformed, &all_red) > 100, "without the transform the green texels must show ({} pixels differ)", differ(&untransformed, &all_red));
    support::finish_clean(ctx);
}

/// The PRT hero drawn with its file's material takes its base colour from the glTF texture ×
/// factor: white × 0.8 is the scene's flat 0.8, a red texture takes green and blue out of the
/// diffuse PRT light, and a scene `albedo` keeps the flat colour (the file's material unused).
#[test]
fn a_skinned_hero_s_base_colour_texture_is_its_albedo() {
    let ctx = ctx();
    let white = skinned_hero_with_base_color("white", [255, 255, 255], 0.8);
    let red = skinned_hero_with_base_color("red", [255, 0, 0], 0.8);
    let flat_roughness = "roughness = 0.45"; // the scene default the file's material keeps
    // The S-curve alone: a fixed exposure, so a darker hero does not brighten the frame.
    let fixed = "[[shot]]\nname = \"s\"\ncamera = \"c\"\nduration = 1.0\n[shot.tone]\noperator = \"curve\"";
    let flat = frame(&ctx, skinned_hero_scene_with("prt_bc_flat", &white, &format!("albedo = [0.8, 0.8, 0.8]\n{flat_roughness}"), fixed));
    let textured_white = frame(&ctx, skinned_hero_scene_with("prt_bc_white", &white, "", fixed));
    assert!(max_code_difference(&flat, &textured_white) <= 1, "white × 0.8 differs from flat 0.8 by {} code values", max_code_difference(&flat, &textured_white));
    // In linear HDR: the red channel's albedo is 0.8 either way, green and blue go to 0 in the
    // red one (what is left of them is the reflection, which no albedo scales).
    let hdr = |scene: Scene| {
        let (f, stats) = render_frames(&ctx, &CaptureRequest::new(scene, 96, 64)).unwrap();
        assert_eq!((stats.validation_errors, stats.validation_warnings, stats.nonfinite_pixels), (0, 0, 0));
        f.hdr.chunks_exact(4).map(|p| [p[0].to_f32(), p[1].to_f32(), p[2].to_f32()]).collect::<Vec<_>>()
    };
    let (w, r) = (hdr(skinned_hero_scene_with("prt_bc_white", &white, "", fixed)), hdr(skinned_hero_scene_with("prt_bc_red", &red, "", fixed)));
    let red_changed = w.iter().zip(&r).filter(|(a, b)| a[0] != b[0]).count();
    let darker_green = w.iter().zip(&r).filter(|(a, b)| b[1] < 0.5 * a[1]).count();
    assert!(darker_green > 100 && red_changed == 0, "a red base colour should halve green at least ({darker_green} pixels) and leave red alone ({red_changed} pixels differ)");
    let red_scene_albedo = frame(&ctx, skinned_hero_scene_with("prt_bc_red_flat", &red, &format!("albedo = [0.8, 0.8, 0.8]\n{flat_roughness}"), fixed));
    assert_eq!(max_code_difference(&flat, &red_scene_albedo), 0, "a scene albedo must keep the flat colour");
    support::finish_clean(ctx);
}

/// The PRT hero given the scene's material draws only its file's normal texture, so its file's
/// images are decoded only when some material has one (`images_only_for_normal_textures`).
#[test]
fn a_hero_file_s_images_are_decoded_only_for_a_normal_texture() {
    use whiteout_engine::assets::{load_gltf_with, LoadOptions};
    let only = LoadOptions { images_only_for_normal_textures: true, ..Default::default() };
    let colour = skinned_hero_with_base_color("decode-colour-only", [200, 40, 40], 1.0);
    assert!(load_gltf_with(&colour, &only).unwrap().images.is_empty(), "a base colour texture alone is not decoded");
    assert_eq!(load_gltf_with(&colour, &LoadOptions::default()).unwrap().images.len(), 1, "without the option it is");
    let normal = skinned_hero_with_normal_map("decode-normal", 0.3, 1.0);
    assert_eq!(load_gltf_with(&normal, &only).unwrap().images.len(), 1, "a normal texture is decoded");
}
