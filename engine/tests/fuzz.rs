//! Bounded fuzzing with proptest (the toolchain is stable Rust, so no `cargo fuzz`): the scene
//! parser, the `.prt` decoder and the glTF pre-check take arbitrary bytes and mutations of
//! real files (byte flips, truncations, splices) and must return a value or an error — never
//! panic, never abort on an allocation a header asked for. Each target runs a fixed number of
//! cases from a fixed seed, so CI's time is bounded and a failure reproduces.
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::Path;
use whiteout_engine::techniques::prt::bake::{decode, encode, PrtMesh};

const CASES: u32 = 4000;

/// A runner with `CASES` cases from a fixed seed.
fn runner() -> TestRunner {
    let config = Config { cases: CASES, failure_persistence: None, ..Config::default() };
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

/// Runs `target` on `CASES` inputs; asserts that every case ran and that some were rejected
/// (the mutations reach the checks).
fn fuzz<E>(seeds: Vec<Vec<u8>>, target: impl Fn(&[u8]) -> Result<(), E>) {
    let (ran, rejected) = (std::cell::Cell::new(0u32), std::cell::Cell::new(0u32));
    runner()
        .run(&inputs(seeds), |bytes| {
            ran.set(ran.get() + 1);
            if target(&bytes).is_err() {
                rejected.set(rejected.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES, "every case ran");
    assert!(rejected.get() > CASES / 4, "only {} of {CASES} inputs were rejected", rejected.get());
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn the_scene_parser_takes_any_bytes_without_panicking() {
    let seeds = ["whiteout", "particles", "materials", "face"].map(|s| std::fs::read(repo().join(format!("demo/scenes/{s}.toml"))).unwrap()).to_vec();
    let dir = repo().join("demo/scenes");
    fuzz(seeds, |bytes| whiteout_engine::scene::Scene::parse("fuzz.toml", &String::from_utf8_lossy(bytes), &dir).map(|_| ()));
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
    fuzz(vec![good], |bytes| decode(bytes).map(|_| ()));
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
    fuzz(seeds, |bytes| whiteout_engine::assets::check_gltf_bytes(&glb, bytes));
}
