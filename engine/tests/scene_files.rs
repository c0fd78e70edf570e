//! Scene files: the built-in ones parse, and each kind of mistake gives one
//! `PATH:LINE:COL: message` error at the right place.
use std::path::Path;
use whiteout_engine::scene::{MeshSource, Scene};

const GOOD: &str = r#"
[scene]
name = "t"

[[mesh]]
name = "torus"
torus = { major = 1.0, minor = 0.25 }

[[instance]]
mesh = "torus"

[[camera]]
name = "main"
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[[light]]
kind = "directional"
direction = [0.0, 1.0, 0.0]
color = [1.0, 1.0, 1.0]

[[shot]]
name = "a"
camera = "main"
duration = 2.0
"#;

fn parse(text: &str) -> Result<Scene, String> {
    Scene::parse("test.toml", text, Path::new(".")).map_err(|e| e.to_string())
}

/// GOOD with `from` replaced by `to` (which must occur exactly once).
fn broken(from: &str, to: &str) -> String {
    assert_eq!(GOOD.matches(from).count(), 1, "{from:?}");
    GOOD.replace(from, to)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn assert_error(text: &str, needle_line: &str, message_part: &str) {
    let e = parse(text).expect_err("must fail");
    let line = line_of(text, needle_line);
    assert!(e.starts_with(&format!("test.toml:{line}:")), "wrong position (want line {line}): {e}");
    assert!(e.contains(message_part), "message lacks {message_part:?}: {e}");
    assert_eq!(e.lines().count(), 1, "one line: {e}");
}

#[test]
fn good_scene_parses() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.meshes[0].source, MeshSource::Torus(whiteout_engine::scene::Torus { major: 1.0, minor: 0.25, rings: 96, sides: 48 }));
    assert_eq!((s.instances.len(), s.cameras.len(), s.lights.len(), s.shots.len()), (1, 1, 1, 1));
    assert_eq!(s.shots[0].luminance_scale, 100.0);
}

#[test]
fn every_built_in_scene_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            Scene::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 1);
}

#[test]
fn syntax_error_is_placed() {
    assert_error(&broken("duration = 2.0", "duration = = 2.0"), "duration = = 2.0", "invalid string; expected");
}

/// A file that is not UTF-8 is one error at its first bad byte, from the file as `load` reads
/// it (it used to be the reader's "stream did not contain valid UTF-8", with no position).
#[test]
fn bytes_that_are_not_utf8_are_placed() {
    let mut bytes = b"name = \"x\"\n# caf".to_vec();
    bytes.extend([0xe9, b'\n']);
    let e = Scene::parse_bytes("test.toml", &bytes, Path::new(".")).unwrap_err().to_string();
    assert!(e.starts_with("test.toml:2:6: byte 0xe9 is not UTF-8 text"), "{e}");
    let dir = std::env::temp_dir().join(format!("whiteout-scene-latin1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("latin1.toml"), &bytes).unwrap();
    let e = Scene::load(&dir.join("latin1.toml")).unwrap_err().to_string();
    assert!(e.contains("latin1.toml:2:6: byte 0xe9 is not UTF-8 text"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unknown_table_is_an_error() {
    let text = GOOD.to_string() + "\n[[fireflies]]\ncount = 3\n";
    let e = parse(&text).unwrap_err();
    assert!(e.contains("unknown field `fireflies`"), "{e}");
}

#[test]
fn misspelt_key_names_the_expected_ones() {
    let text = broken("duration = 2.0", "duration = 2.0\ndurration = 3.0");
    assert_error(&text, "durration", "unknown field `durration`");
}

#[test]
fn wrong_type_says_what_was_expected() {
    assert_error(&broken("duration = 2.0", "duration = \"long\""), "duration = \"long\"", "expected f32");
}

#[test]
fn missing_required_field_is_named() {
    let e = parse(&broken("position = [0.0, 0.0, 3.0]\n", "")).unwrap_err();
    assert!(e.contains("missing field `position`"), "{e}");
    assert!(e.starts_with("test.toml:"), "{e}");
}

#[test]
fn unknown_camera_reference_lists_the_cameras() {
    assert_error(&broken("camera = \"main\"", "camera = \"side\""), "camera = \"side\"", "unknown camera \"side\"; expected one of: main");
}

#[test]
fn unknown_mesh_reference_is_placed() {
    assert_error(&broken("mesh = \"torus\"", "mesh = \"cube\""), "mesh = \"cube\"", "unknown mesh \"cube\"");
}

#[test]
fn out_of_range_values_are_rejected() {
    assert_error(&broken("duration = 2.0", "duration = -1.0"), "duration = -1.0", "shot duration must be positive");
    assert_error(&broken("target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 0.0]\nfov_deg = 190.0"), "fov_deg = 190.0", "fov_deg must be in (0, 180)");
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", "torus = { major = 0.2, minor = 0.25 }"), "torus = { major = 0.2", "major > minor");
}

#[test]
fn duplicate_names_are_rejected() {
    let text = GOOD.replace("[[light]]", "[[camera]]\nname = \"main\"\nposition = [1.0, 0.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n\n[[light]]");
    let e = parse(&text).unwrap_err();
    assert!(e.contains("duplicate camera name \"main\""), "{e}");
}

#[test]
fn light_without_direction_is_rejected() {
    // Reported at the light's table header.
    assert_error(&broken("direction = [0.0, 1.0, 0.0]\n", ""), "[[light]]", "directional light needs `direction");
}

#[test]
fn mesh_needs_exactly_one_source_and_gltf_must_exist() {
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", "gltf = \"nowhere.glb\""), "gltf = \"nowhere.glb\"", "nowhere.glb not found");
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", ""), "name = \"torus\"", "needs exactly one source");
}

#[test]
fn missing_file_is_one_clear_error() {
    let e = Scene::load(Path::new("/no/such/scene.toml")).unwrap_err().to_string();
    assert!(e.starts_with("/no/such/scene.toml: cannot read scene file:"), "{e}");
}

#[test]
fn shots_play_in_order_and_loop() {
    let text = GOOD.to_string() + "\n[[shot]]\nname = \"b\"\ncamera = \"main\"\nduration = 3.0\n";
    let s = parse(&text).unwrap();
    assert_eq!(s.shot_at(0.5), (0, 0.5));
    assert_eq!(s.shot_at(2.5), (1, 0.5));
    assert_eq!(s.shot_at(5.5), (0, 0.5));
    assert_eq!(s.shot_start(1), 2.0);
}

#[test]
fn spot_light_needs_position_and_an_ordered_cone() {
    let spot = "kind = \"spot\"\ndirection = [0.0, 1.0, 0.0]\nposition = [0.0, 2.0, 0.0]\ninner_deg = 40.0\nouter_deg = 30.0\ncolor";
    assert_error(&broken("kind = \"directional\"\ndirection = [0.0, 1.0, 0.0]\ncolor", spot), "[[light]]", "0 <= inner_deg < outer_deg < 90");
    let no_pos = "kind = \"point\"\ncolor";
    assert_error(&broken("kind = \"directional\"\ndirection = [0.0, 1.0, 0.0]\ncolor", no_pos), "[[light]]", "point light needs `position");
}

#[test]
fn missing_shot_script_is_placed() {
    assert_error(&broken("duration = 2.0", "duration = 2.0\nscript = \"nowhere.lua\""), "script = \"nowhere.lua\"", "shot script");
}

#[test]
fn nan_and_inf_values_are_rejected() {
    assert_error(&broken("position = [0.0, 0.0, 3.0]", "position = [0.0, nan, 3.0]"), "name = \"main\"", "finite position");
    assert_error(&broken("[[instance]]\nmesh = \"torus\"", "[[instance]]\nmesh = \"torus\"\ntranslation = [inf, 0.0, 0.0]"), "mesh = \"torus\"", "must be finite");
    let fog = broken("duration = 2.0", "duration = 2.0\nfog = { color = [0.5, 0.5, 0.5], density = -1.0 }");
    assert_error(&fog, "duration = 2.0", "density >= 0");
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", "torus = { major = 1.0, minor = 0.25, sides = 100000 }"), "torus = {", "3 to 4096");
}

#[test]
fn material_values_are_range_checked() {
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", "torus = { major = 1.0, minor = 0.25 }\nroughness = 0.0"), "name = \"torus\"", "roughness in (0, 1]");
    assert_error(&broken("torus = { major = 1.0, minor = 0.25 }", "torus = { major = 1.0, minor = 0.25 }\nalbedo = [1.5, 0.2, 0.2]"), "name = \"torus\"", "albedo must be in [0, 1]");
}

#[test]
fn shot_tone_and_post_settings_parse_and_are_checked() {
    let s = parse(&broken("duration = 2.0", "duration = 2.0\ntone = { operator = \"curve\" }\npost = { saturation = 0.8, vignette = 0.3 }")).unwrap();
    assert_eq!(s.shots[0].tone.operator, whiteout_engine::scene::ToneOperator::Curve);
    assert_eq!((s.shots[0].post.saturation, s.shots[0].post.vignette), (0.8, 0.3));
    assert_eq!(parse(GOOD).unwrap().shots[0].tone.operator, whiteout_engine::scene::ToneOperator::WardCurve);
    assert_error(&broken("duration = 2.0", "duration = 2.0\ntone = { operator = \"reinhard\" }"), "tone = {", "unknown variant `reinhard`");
    assert_eq!(parse(GOOD).unwrap().shots[0].tone.ward_loop, whiteout_engine::scene::WardLoopKind::Strict);
    let radiance = parse(&broken("duration = 2.0", "duration = 2.0\ntone = { ward_loop = \"radiance\" }")).unwrap();
    assert_eq!(radiance.shots[0].tone.ward_loop, whiteout_engine::scene::WardLoopKind::Radiance);
    assert_error(&broken("duration = 2.0", "duration = 2.0\ntone = { ward_loop = \"loose\" }"), "tone = {", "unknown variant `loose`, expected `strict` or `radiance`");
    assert_error(&broken("duration = 2.0", "duration = 2.0\npost = { vignette = 2.0 }"), "duration = 2.0", "post.vignette in [0, 1]");
}

#[test]
fn prt_block_errors_are_placed() {
    let with = |prt: &str| format!("{GOOD}\n[prt]\n{prt}\n");
    let text = with("hero = \"teapot\"");
    assert_error(&text, "hero = \"teapot\"", "unknown mesh \"teapot\"; expected one of: torus");
    let text = with("hero = \"torus\"\norder = 5");
    assert_error(&text, "order = 5", "prt order 5: expected 2, 3 or 4 bands");
    let text = with("hero = \"torus\"\nface_size = 2");
    assert_error(&text, "face_size = 2", "prt face_size 2");
    let text = with("hero = \"torus\"\nwindow = \"gauss\"");
    assert_error(&text, "window = \"gauss\"", "unknown variant");
    let text = with("hero = \"torus\"\nsh_weights = \"exact\"");
    assert_error(&text, "sh_weights = \"exact\"", "unknown variant");
    let ok = parse(&with("hero = \"torus\"\nwindow = \"lanczos\"\nl1_per_pixel = true")).unwrap();
    let p = ok.prt.unwrap();
    assert_eq!((p.hero_instance, p.order, p.face_size), (0, 3, 64), "defaults: order 3, 64² faces");
    assert_eq!(p.sh_weights, whiteout_engine::scene::ShWeights::Table, "default: the seed's table");
    let analytic = parse(&with("hero = \"torus\"\nsh_weights = \"analytic\"")).unwrap().prt.unwrap();
    assert_eq!(analytic.sh_weights, whiteout_engine::scene::ShWeights::Analytic);
}

#[test]
fn light_cards_need_a_prt_block_and_a_positive_size() {
    let card = "[[light_card]]\nposition = [1.0, 0.0, 0.0]\nsize = 0.5\nradiance = [1.0, 1.0, 1.0]\n";
    assert_error(&format!("{GOOD}\n{card}"), "size = 0.5", "light_card needs a [prt] block");
    let bad = format!("{GOOD}\n[prt]\nhero = \"torus\"\n{}", card.replace("size = 0.5", "size = -1.0"));
    assert_error(&bad, "size = -1.0", "light_card: size must be positive");
}

#[test]
fn particle_blocks_are_checked() {
    let shadow = "[shadow]\nkind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncolor = [1.0, 1.0, 1.0]\n";
    let emitter = |count: &str| format!("[[emitter]]\nname = \"e\"\nkind = \"snow\"\ncount = {count}\nposition = [0.0, 1.0, 0.0]\nvelocity = [0.0, -1.0, 0.0]\nlifetime = 2.0\nsize = 0.01\n");
    let err = parse(&format!("{GOOD}\n[particles]\n{}", emitter("10"))).unwrap_err();
    assert!(err.contains("[particles] needs a [shadow] light"), "{err}");
    let err = parse(&format!("{GOOD}\n{shadow}\n{}", emitter("10"))).unwrap_err();
    assert!(err.contains("emitter needs a [particles] block"), "{err}");
    assert_error(&format!("{GOOD}\n{shadow}\n[particles]\n{}", emitter("0")), "count = 0", "count 0: expected 1 to");
    let many = format!("{GOOD}\n{shadow}\n[particles]\n{}{}", emitter("1000000"), emitter("1000000").replace("name = \"e\"", "name = \"f\""));
    assert!(parse(&many).unwrap_err().contains("particles over all emitters"));
    assert!(parse(&format!("{GOOD}\n{shadow}\n[particles]\n{}", emitter("10"))).unwrap().particles.is_some());
}

#[test]
fn shadow_normal_offset_defaults_to_the_least_offset_and_is_range_checked() {
    let shadow = "[shadow]\nkind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncolor = [1.0, 1.0, 1.0]\n";
    let s = parse(&format!("{GOOD}\n{shadow}")).unwrap().shadow.unwrap();
    assert_eq!((s.normal_offset, s.bias, s.slope_bias), (1.0, 0.0, 0.0));
    for (bad, says) in [("-0.5", "normal_offset is a multiple of the least self-shadowing offset"), ("17.0", "0..=16, got 17"), ("nan", "must be finite")] {
        let text = format!("{GOOD}\n{shadow}normal_offset = {bad}\n");
        let e = parse(&text).expect_err("must fail");
        assert!(e.contains(says), "{bad}: {e}");
        assert!(e.starts_with(&format!("test.toml:{}:", line_of(&text, "[shadow]"))), "{bad}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

#[test]
fn terrain_blocks_are_checked_and_placed() {
    let t = parse(&format!("{GOOD}\n[terrain]\nseed = 3\n")).unwrap().terrain.unwrap();
    assert_eq!((t.seed, t.samples, t.chunk, t.ridged), (3, 257, 32, true));
    for (bad, says) in [
        ("samples = 256", "samples 256: expected 2^n + 1"),
        ("chunk = 24", "chunk 24: expected a power of two"),
        ("noise = \"perlin\"", "noise \"perlin\": expected \"ridged\" or \"fbm\""),
        ("slope_rock = 0.9", "slope_rock < slope_snow"),
        ("heightmap = \"no-such-map.png\"", "no-such-map.png: no such file"),
        ("size = nan", "finite size > 0"),
        ("valley = -1.0", "valley must be a finite radius >= 0"),
    ] {
        let text = format!("{GOOD}\n[terrain]\n{bad}\n");
        let e = parse(&text).expect_err(bad);
        assert!(e.starts_with(&format!("test.toml:{}:", line_of(&text, "[terrain]"))), "{bad}: {e}");
        assert!(e.contains(says), "{bad}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

#[test]
fn snow_blocks_are_checked_and_follow_the_snow_emitters() {
    let s = parse(&format!("{GOOD}\n[snow]\nrate = 0.2\n")).unwrap().snow.unwrap();
    assert_eq!((s.start, s.rate, s.max, s.from_emitters), (0.0, 0.2, 1.0, false));
    for (bad, says) in [("start = 0.5\nmax = 0.2", "0 <= start <= max <= 1"), ("rate = -1.0", "rate must be finite and >= 0"), ("flakes_per_unit = 100.0", "needs a [particles] snow emitter")] {
        let text = format!("{GOOD}\n[snow]\n{bad}\n");
        let e = parse(&text).expect_err(bad);
        assert!(e.starts_with(&format!("test.toml:{}:", line_of(&text, "[snow]"))) && e.contains(says), "{bad}: {e}");
    }
    let shadow = "[shadow]\nkind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncolor = [1.0, 1.0, 1.0]\n";
    let emitter = "[[emitter]]\nname = \"e\"\nkind = \"snow\"\ncount = 400\nposition = [0.0, 1.0, 0.0]\nvelocity = [0.0, -1.0, 0.0]\nlifetime = 2.0\nsize = 0.01\n";
    let s = parse(&format!("{GOOD}\n{shadow}\n[particles]\n{emitter}\n[snow]\nflakes_per_unit = 4000.0\n")).unwrap().snow.unwrap();
    assert!(s.from_emitters && (s.rate - 0.05).abs() < 1e-7, "400 flakes / 2 s at 4000 per unit: {s:?}");
    // With an emitter and no rate, the deposit follows the flakes by default.
    let s = parse(&format!("{GOOD}\n{shadow}\n[particles]\n{emitter}\n[snow]\nstart = 0.1\n")).unwrap().snow.unwrap();
    assert!(s.from_emitters && (s.rate - 200.0 / 20_000.0).abs() < 1e-7, "{s:?}");
    assert!(parse(&format!("{GOOD}\n{shadow}\n[particles]\n{emitter}\n[snow]\nrate = 0.1\nflakes_per_unit = 10.0\n")).unwrap_err().contains("a rate or flakes_per_unit, not both"));
    assert_eq!(parse(&format!("{GOOD}\n[snow]\n")).unwrap().snow.unwrap().rate, 0.05);
}

#[test]
fn ice_blocks_are_checked_and_name_their_hero() {
    let base = "[ice]\nposition = [0.0, 0.0, 0.0]\nsize = [2.0, 1.0]\n";
    let ice = parse(&format!("{GOOD}\n{base}")).unwrap().block::<whiteout_engine::techniques::ice::Ice>().cloned().unwrap();
    assert_eq!((ice.rays, ice.hero, ice.hero_box), (12, None, None));
    for (bad, needle, says) in [
        ("size = [0.0, 1.0]", "[ice]", "size > 0"),
        ("rays = 0", "[ice]", "1..=1024 rays"),
        ("hero_half = [0.1, 0.1, 0.1]", "[ice]", "hero_centre and hero_half go together"),
        ("hero = \"nobody\"", "hero = ", "no mesh named \"nobody\""),
    ] {
        let text = format!("{GOOD}\n{}", base.replace("size = [2.0, 1.0]\n", &format!("size = [2.0, 1.0]\n{bad}\n")).replace("size = [2.0, 1.0]\nsize = [0.0, 1.0]", "size = [0.0, 1.0]"));
        let e = parse(&text).expect_err(bad);
        assert!(e.starts_with(&format!("test.toml:{}:", line_of(&text, needle))) && e.contains(says), "{bad}: {e}");
    }
}

#[test]
fn icicles_are_checked() {
    let text = format!("{GOOD}\n[ice]\nposition = [0.0, 0.0, 0.0]\nsize = [2.0, 1.0]\nicicles = {{ from = [0.0, 1.0, 0.0], to = [1.0, 1.0, 0.0], count = 0 }}\n");
    let e = parse(&text).expect_err("no icicles");
    assert!(e.starts_with(&format!("test.toml:{}:", line_of(&text, "[ice]"))) && e.contains("1..=256 of them"), "{e}");
    let ok = text.replace("count = 0", "count = 4");
    assert_eq!(parse(&ok).unwrap().block::<whiteout_engine::techniques::ice::Ice>().unwrap().icicles.unwrap().count, 4);
}

/// The morph, cloth and materials blocks and the face rig's mesh source: each mistake is one
/// error at the value that caused it.
#[test]
fn morph_cloth_and_materials_mistakes_are_placed() {
    let face = |v: &str| broken("torus = { major = 1.0, minor = 0.25 }", v);
    assert_error(&face("face = { targets = 0 }"), "face = { targets = 0 }", "1 to 1024 targets");
    assert_error(&face("face = { targets = 64, resolution = 4 }"), "face = { targets = 64", "resolution of 8 to 512");
    assert_error(&face("face = { targets = 64, eyes = 2 }"), "face = { targets = 64, eyes", "unknown field `eyes`");
    assert_error(&face("face = { targets = 64 }\nplane = { size = 1.0 }"), "name = \"torus\"", "exactly one source");
    let s = parse(&face("face = { targets = 300 }")).unwrap();
    assert_eq!(s.meshes[0].source, MeshSource::Face(whiteout_engine::scene::Face { targets: 300, resolution: 96 }));
    assert_error(&format!("{GOOD}\n[morph]\nskip_below = 1.5\n"), "[morph]", "skip_below must be in [0, 1)");
    assert_error(&format!("{GOOD}\n[morph]\nstorage = \"packed\"\n"), "storage = \"packed\"", "unknown variant `packed`");
    assert_error(&format!("{GOOD}\n[materials]\nlod_bias = 9.0\n"), "[materials]", "lod_bias must be within");
    assert_error(&format!("{GOOD}\n[cloth]\ncharacter = \"nobody\"\n"), "character = \"nobody\"", "unknown mesh \"nobody\"");
    assert_error(&format!("{GOOD}\n[cloth]\ncharacter = \"torus\"\n"), "character = \"torus\"", "must be a skinned glTF mesh");
    assert_error(&format!("{GOOD}\n[cloth]\ncharacter = \"torus\"\npath = \"cuda\"\n"), "path = \"cuda\"", "unknown variant `cuda`");
    assert_error(&format!("{GOOD}\n[cloth]\ncharacter = \"torus\"\ngain = -1.0\n"), "character = \"torus\"", "gain and wrinkle_repeat must be positive");
}
