//! The block seam with a made-up technique block: keys, needs, positions, defaults, equality.
use super::*;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LanternDef {
    glow: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Lantern {
    glow: f32,
    meshes: usize,
}

fn lantern(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(d) = cx.pick::<Spanned<LanternDef>>("lantern")? else { return Ok(None) };
    if !(d.get_ref().glow >= 0.0) {
        return Err(cx.err(d.span(), "[lantern] glow must be >= 0"));
    }
    Ok(Some(BlockValue::new(Lantern { glow: d.get_ref().glow, meshes: cx.scene.meshes.len() })))
}

const LANTERN: BlockDecl = BlockDecl { key: "lantern", needs: &[Need { key: "shadow", why: "it is seen from the shadow light" }], resolve: lantern };
const MOTH: BlockDecl = BlockDecl { key: "moth", needs: &[], resolve: |_| Ok(Some(BlockValue::new(7u32))) };

const CORE: &str = "[scene]\nname = \"t\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n";
const SHADOW: &str = "[shadow]\nkind = \"spot\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n";

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse_with("t.toml", text, Path::new("."), &[&LANTERN, &MOTH])
}

#[test]
fn a_registered_block_is_resolved_after_the_core_and_read_by_its_type() {
    let s = parse(&format!("{CORE}{SHADOW}[lantern]\nglow = 2.5\n")).unwrap();
    assert_eq!(s.block::<Lantern>(), Some(&Lantern { glow: 2.5, meshes: 0 }));
    assert_eq!(s.block::<u32>(), Some(&7), "a block with defaults is there when the file leaves it out");
    assert!(s.blocks.has("lantern") && s.blocks.has("moth"));
    let without = parse(CORE).unwrap();
    assert_eq!(without.block::<Lantern>(), None);
    assert_ne!(s, without, "scenes differ by their blocks");
    assert_eq!(s, parse(&format!("{CORE}{SHADOW}[lantern]\nglow = 2.5\n")).unwrap());
}

#[test]
fn an_unregistered_top_level_key_is_one_error_at_its_position_listing_the_known_ones() {
    let text = format!("{CORE}\n[lanterns]\nglow = 1.0\n");
    let e = parse(&text).unwrap_err();
    let line = text.lines().position(|l| l == "glow = 1.0").unwrap() + 1;
    assert!(e.line == line || e.line == line - 1, "{e}");
    assert!(e.message.starts_with("unknown field `lanterns`, expected one of: "), "{e}");
    assert!(e.message.contains("lantern,") && e.message.contains("camera") && e.message.contains("moth"), "{e}");
    // Without the registration, the block itself is unknown.
    let e = Scene::parse_with("t.toml", &format!("{CORE}{SHADOW}[lantern]\nglow = 1.0\n"), Path::new("."), &[]).unwrap_err();
    assert!(e.message.starts_with("unknown field `lantern`"), "{e}");
}

#[test]
fn a_block_error_keeps_path_line_and_column() {
    let text = format!("{CORE}{SHADOW}[lantern]\nglow = -1.0\n");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.to_string().split(':').next(), Some("t.toml"));
    assert_eq!(e.message, "[lantern] glow must be >= 0");
    let at = text.lines().position(|l| l == "[lantern]").unwrap() + 1;
    assert!(e.line >= at, "{e}");
    let e = parse(&format!("{CORE}{SHADOW}[lantern]\nglow = 1.0\nflicker = 2\n")).unwrap_err();
    assert!(e.message.contains("unknown field `flicker`"), "{e}");
    assert_eq!(e.line, CORE.lines().count() + SHADOW.lines().count() + 3, "{e}");
    assert_eq!(e.col, 1, "{e}");
}

#[test]
fn a_needed_block_that_is_missing_is_one_error_saying_why() {
    let e = parse(&format!("{CORE}[lantern]\nglow = 1.0\n")).unwrap_err();
    assert_eq!(e.message, "[lantern] needs a [shadow] block: it is seen from the shadow light");
    assert!(e.line > CORE.lines().count(), "{e}");
}

#[test]
fn the_core_keys_are_read_from_the_core_schema() {
    let keys = field_names::<super::super::file::SceneFile>();
    for k in ["scene", "mesh", "instance", "camera", "light", "shot", "shadow", "prt"] {
        assert!(keys.contains(&k), "{k} missing from {keys:?}");
    }
    assert!(!keys.contains(&"morph"), "[morph] is the morph technique's block");
}
