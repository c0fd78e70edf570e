//! Bounded fuzzing with proptest (the toolchain is stable Rust, so no `cargo fuzz`): the scene
//! parser (from bytes, as `Scene::load` reads them), the `.prt` decoder, the glTF pre-check and
//! the glTF loader itself take arbitrary bytes and mutations of real files (byte flips,
//! truncations, splices; for the loader also structured mutations of a real glTF's JSON) and
//! must return a value or an error — never panic, never abort on an allocation a header asked
//! for. Each target runs a fixed number of cases from a fixed seed, so CI's time is bounded and
//! a failure reproduces. Each also counts the distinct kinds of error it reached: the
//! mutations must reach more kinds than random bytes alone do, so they get past the first
//! check.
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::Path;
use whiteout_engine::techniques::prt::bake::{decode, encode, PrtMesh};

const CASES: u32 = 4000;
/// Structured scene mutations go through every check of a scene (and its files' existence):
/// fewer cases per scene, four scenes.
const SCENE_CASES: u32 = 1000;

/// A runner with `cases` cases from a fixed seed.
fn runner(cases: u32) -> TestRunner {
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

/// Mutations of `seed`: up to 8 byte flips, then a truncation, or a splice of random bytes.
fn mutated(seed: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let n = seed.len().max(1);
    (prop::collection::vec((0..n, any::<u8>()), 0..8), 0..=n, prop::collection::vec(any::<u8>(), 0..64), any::<bool>()).prop_map(move |(flips, cut, splice, truncate)| {
        let mut b = seed.clone();
        for (at, v) in flips {
            if let Some(x) = b.get_mut(at) {
                *x ^= v;
            }
        }
        if truncate {
            b.truncate(cut);
        } else {
            let at = cut.min(b.len());
            b.splice(at..at, splice);
        }
        b
    })
}

/// Arbitrary bytes, or a mutation of one of `seeds`.
fn inputs(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let mutations: Vec<BoxedStrategy<Vec<u8>>> = seeds.into_iter().map(|s| mutated(s).boxed()).collect();
    prop_oneof![prop::collection::vec(any::<u8>(), 0..512).boxed(), prop::strategy::Union::new(mutations).boxed()]
}

/// Runs `target` on `cases` inputs from `strategy`; returns the distinct error kinds reached
/// (`target` names each error's kind), after asserting that every case ran.
fn kinds_reached<S: Strategy<Value = Vec<u8>>>(cases: u32, strategy: S, target: &impl Fn(&[u8]) -> Result<(), String>) -> std::collections::BTreeSet<String> {
    let (ran, kinds) = (std::cell::Cell::new(0u32), std::cell::RefCell::new(std::collections::BTreeSet::new()));
    runner(cases)
        .run(&strategy, |bytes| {
            ran.set(ran.get() + 1);
            if let Err(kind) = target(&bytes) {
                kinds.borrow_mut().insert(kind);
            }
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), cases, "every case ran");
    kinds.into_inner()
}

/// Fuzzes `target` with random bytes alone, then with random bytes and mutations of `seeds`;
/// the second must reach every kind the first does and at least `more` others (the mutations
/// reach checks behind the first one).
fn fuzz(seeds: Vec<Vec<u8>>, more: usize, target: impl Fn(&[u8]) -> Result<(), String>) {
    let random = kinds_reached(CASES, prop::collection::vec(any::<u8>(), 0..512), &target);
    let mutated = kinds_reached(CASES, inputs(seeds), &target);
    eprintln!("random bytes reached {} error kinds: {random:?}\nwith mutations, {}: {mutated:?}", random.len(), mutated.len());
    assert!(mutated.len() >= random.len() + more, "mutations reached {} kinds, random bytes {}: {mutated:?} / {random:?}", mutated.len(), random.len());
}

/// An error message's kind: the message up to its first colon, semicolon or parenthesis, with
/// quoted names and every word that holds a digit or a slash (numbers, byte values, positions, paths) taken out
/// ("unknown field", "not a PRT file", "byte is not text", ...).
fn kind_of(m: &str) -> String {
    let head = m.split([':', ';', '(']).next().unwrap_or("");
    let mut unquoted = String::new();
    let mut quoted = false;
    for c in head.chars() {
        match c {
            '`' | '"' => quoted = !quoted,
            _ if quoted => {}
            _ => unquoted.push(c),
        }
    }
    unquoted.split_whitespace().filter(|w| !w.chars().any(|c| c.is_ascii_digit() || c == '/')).collect::<Vec<_>>().join(" ")
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn the_scene_parser_takes_any_bytes_without_panicking() {
    let seeds = ["whiteout", "particles", "materials", "face"].map(|s| std::fs::read(repo().join(format!("demo/scenes/{s}.toml"))).unwrap()).to_vec();
    let dir = repo().join("demo/scenes");
    // Measured 2026-12-22 (the test prints its kinds): random bytes reach 4 kinds (UTF-8 and
    // TOML syntax, one missing field), mutations 19. The floor asks for 10 more than random.
    fuzz(seeds, 10, |bytes| whiteout_engine::scene::Scene::parse_bytes("fuzz.toml", bytes, &dir).map(|_| ()).map_err(|e| kind_of(&e.message)));
}

#[test]
fn the_prt_decoder_takes_any_bytes_without_panicking() {
    // A real file's bytes: a tiny bake, encoded.
    let positions = vec![[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let normals = vec![[0.0f32, 0.0, 1.0]; 3];
    let mesh = PrtMesh::new(positions, normals, vec![0, 1, 2]).unwrap();
    let settings = whiteout_engine::techniques::prt::bake::BakeSettings { order: 2, samples: 4, quiet: true, ..Default::default() };
    let bake = whiteout_engine::techniques::prt::bake::bake(&mesh, &settings).unwrap();
    let good = encode(&bake);
    assert!(decode(&good).is_ok(), "the seed file decodes");
    // Measured: random bytes reach 2 kinds (magic, truncation), mutations 4 (also the version
    // and the checksum, the checks behind the magic). The floor asks for both.
    fuzz(vec![good], 2, |bytes| decode(bytes).map(|_| ()).map_err(|e| kind_of(&e.to_string())));
}

#[test]
fn the_gltf_precheck_takes_any_bytes_without_panicking() {
    let models = Path::new("/usr/share/assimp/models/glTF2");
    let glb = models.join("BoxTextured-glTF-Binary/BoxTextured.glb");
    let embedded = models.join("BoxTextured-glTF-Embedded/BoxTextured.gltf");
    let seeds: Vec<Vec<u8>> = [&glb, &embedded].iter().map(|p| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e} (install assimp-testmodels)", p.display()))).collect();
    for (p, s) in [&glb, &embedded].iter().zip(&seeds) {
        assert!(whiteout_engine::assets::check_gltf_bytes(p, s).is_ok(), "{} passes the pre-check", p.display());
    }
    // Measured: random bytes 2 kinds (Json, NotFormat), mutations 4 (also Invalid, Truncated).
    fuzz(seeds, 2, |bytes| whiteout_engine::assets::check_gltf_bytes(&glb, bytes).map_err(asset_kind));
}

/// The glTF loader itself (not only its pre-check): byte mutations of the GLB, and structured
/// mutations of a real glTF's JSON (a number, string or array replaced, a key removed) that
/// parse as JSON and so reach the schema and the loader's own checks.
#[test]
fn the_gltf_loader_takes_mutated_files_without_panicking() {
    let models = Path::new("/usr/share/assimp/models/glTF2");
    let glb = models.join("BoxTextured-glTF-Binary/BoxTextured.glb");
    let skin = models.join("simple_skin/simple_skin.gltf");
    let read = |p: &Path| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e} (install assimp-testmodels)", p.display()));
    let (glb_bytes, skin_json) = (read(&glb), read(&skin));
    for (p, b) in [(&glb, &glb_bytes), (&skin, &skin_json)] {
        assert!(whiteout_engine::assets::load_gltf_bytes(p, b).is_ok(), "{} loads", p.display());
    }
    let kind = asset_kind;
    // Measured: random bytes 2 kinds, byte mutations 5 (also Decode, Invalid, Truncated).
    fuzz(vec![glb_bytes], 2, |bytes| whiteout_engine::assets::load_gltf_bytes(&glb, bytes).map(|_| ()).map_err(kind));
    let json: serde_json::Value = serde_json::from_slice(&skin_json).unwrap();
    let structured = kinds_reached(CASES, json_mutations(json, |v| serde_json::to_vec(v).unwrap()), &|bytes: &[u8]| whiteout_engine::assets::load_gltf_bytes(&skin, bytes).map(|_| ()).map_err(kind));
    eprintln!("structured mutations of simple_skin reached {structured:?}");
    // Valid JSON, so past the syntax check: the schema (Json), and the loader's own checks.
    for k in ["Json", "Invalid"] {
        assert!(structured.contains(k), "structured mutations never reached {k}: {structured:?}");
    }
}

/// Structured mutations of the built-in scenes: each parses as TOML (it is written from an edited
/// tree), so every error is the scene's own checks — a missing or mistyped field, a value out
/// of range, a name that refers to nothing, a file that is not there — never syntax.
#[test]
fn the_scene_checks_take_structured_mutations_without_panicking() {
    let dir = repo().join("demo/scenes");
    let mut kinds = std::collections::BTreeSet::new();
    for name in ["whiteout", "particles", "materials", "face"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        let tree = serde_json::to_value(toml::from_str::<toml::Value>(&text).unwrap()).unwrap();
        let to_toml = |v: &serde_json::Value| toml::to_string(v).expect("an edited tree is still TOML").into_bytes();
        kinds.extend(kinds_reached(SCENE_CASES, json_mutations(tree, to_toml), &|bytes: &[u8]| whiteout_engine::scene::Scene::parse_bytes("fuzz.toml", bytes, &dir).map(|_| ()).map_err(|e| kind_of(&e.message))));
    }
    eprintln!("structured mutations of the scenes reached {} kinds: {kinds:?}", kinds.len());
    // Measured 2026-12-22: 57 kinds (random bytes reach 4). The floor, 40, leaves room for
    // messages merged by a refactor; a mutation that stops parsing as TOML, or a parser that
    // stops before the checks, falls far below it.
    assert!(kinds.len() >= 40, "structured mutations reached only {} kinds: {kinds:?}", kinds.len());
}

/// Up to 4 edits of `json`, each at a random leaf or container: a number becomes another
/// (negative, huge, fractional or an index past the end), a string another, an array loses an
/// element, an object loses a key. `write` turns the edited tree into the file's bytes.
fn json_mutations(json: serde_json::Value, write: impl Fn(&serde_json::Value) -> Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let numbers = prop_oneof![Just(-1.0f64), Just(0.0), Just(1.0), Just(3.0), Just(1e9), Just(0.5), Just(65536.0), -10.0f64..1e4];
    prop::collection::vec((any::<u32>(), numbers, 0u8..4), 1..5).prop_map(move |edits| {
        let mut v = json.clone();
        for (at, number, what) in edits {
            edit(&mut v, at, number, what);
        }
        write(&v)
    })
}

/// One edit at the `at`-th node (counted in a depth-first walk, modulo the nodes).
fn edit(v: &mut serde_json::Value, at: u32, number: f64, what: u8) {
    fn count(v: &serde_json::Value) -> u32 {
        1 + match v {
            serde_json::Value::Array(a) => a.iter().map(count).sum(),
            serde_json::Value::Object(o) => o.values().map(count).sum(),
            _ => 0,
        }
    }
    fn walk(v: &mut serde_json::Value, k: &mut u32, number: f64, what: u8) -> bool {
        if *k == 0 {
            match v {
                serde_json::Value::Number(_) => *v = if number.fract() == 0.0 { serde_json::json!(number as i64) } else { serde_json::json!(number) },
                serde_json::Value::String(s) => *s = ["", "x", "../nowhere.bin", "data:application/octet-stream;base64,AAAA"][what as usize].to_string(),
                serde_json::Value::Array(a) if !a.is_empty() => drop(a.remove(what as usize % a.len())),
                serde_json::Value::Object(o) if !o.is_empty() => {
                    let key = o.keys().nth(what as usize % o.len()).unwrap().clone();
                    o.remove(&key);
                }
                _ => *v = serde_json::json!(number),
            }
            return true;
        }
        *k -= 1;
        match v {
            serde_json::Value::Array(a) => a.iter_mut().any(|c| walk(c, k, number, what)),
            serde_json::Value::Object(o) => o.values_mut().any(|c| walk(c, k, number, what)),
            _ => false,
        }
    }
    let mut k = at % count(v);
    walk(v, &mut k, number, what);
}

/// An asset error's kind. A panic the loader caught (`assets::guard` turns it into a Decode
/// error, "failed internally") is a failure of the fuzzed code, not a rejection.
fn asset_kind(e: whiteout_engine::assets::AssetError) -> String {
    assert!(!e.to_string().contains("failed internally"), "the decoder panicked: {e}");
    format!("{:?}", e.kind)
}
