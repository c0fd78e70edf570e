//! One module per technique (design.md): its knobs, the passes it adds to the frame graph, and
//! the f64 CPU twin of what those passes compute.
#![deny(unsafe_code)]
use crate::scene::blocks::BlockDecl;
use crate::scene::{Scene, SceneError};
use crate::seam::bench::BenchGroup;
use crate::seam::{Registration, ViewDecl};
use std::path::Path;

pub mod cloth;
pub mod forward;
pub mod frustum_view;
pub mod height_fog;
pub mod ice;
pub mod morph;
pub mod hdr;
pub mod particles;
pub mod prt;
pub mod shadow;
pub mod skinning;
pub mod sky;
pub mod snow;
pub mod terrain;
pub mod tonemap;

/// Every technique the frame can have, in the order their passes are declared at each stage
/// (`seam::STAGES`), each with the scene blocks it owns. Adding a technique is one line here;
/// its module says when the scene calls for it (`make` returns `None` otherwise).
pub const REGISTRY: &[Registration] = &[
    Registration { name: "morph", make: morph::make, blocks: &[morph::block::SCENE_BLOCK], views: &[], bench: &[] },
    Registration { name: "skinning", make: skinning::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "shadow", make: shadow::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "sky", make: sky::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "terrain", make: terrain::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "cloth", make: cloth::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "ice", make: ice::make, blocks: &[ice::SCENE_BLOCK], views: &[], bench: &[] },
    Registration { name: "height_fog", make: height_fog::make, blocks: &[height_fog::SCENE_BLOCK], views: &[], bench: &[height_fog::bench::GROUP] },
    Registration { name: "prt", make: prt::passes::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "hair", make: particles::hair::make, blocks: &[particles::hair::SCENE_BLOCK], views: &[particles::SHADOW_TERM_VIEW], bench: &[] },
    Registration { name: "particles", make: particles::passes::make, blocks: &[], views: &[particles::SHADOW_TERM_VIEW], bench: &[] },
    Registration { name: "forward", make: forward::make, blocks: &[], views: &[], bench: &[] },
    Registration { name: "shadow_frustum", make: frustum_view::make, blocks: &[], views: &[frustum_view::VIEW], bench: &[] },
    Registration { name: "tonemap", make: tonemap::make, blocks: &[tonemap::SCENE_BLOCK], views: &[tonemap::OVERLAY_VIEW], bench: &[] },
];

/// Every registered technique's scene blocks, in registration order.
pub fn blocks() -> Vec<&'static BlockDecl> {
    REGISTRY.iter().flat_map(|r| r.blocks.iter()).collect()
}

/// Every registered technique's debug views, each name once, in registration order.
pub fn views() -> Vec<&'static ViewDecl> {
    let mut out: Vec<&'static ViewDecl> = Vec::new();
    for v in REGISTRY.iter().flat_map(|r| r.views.iter()) {
        if !out.iter().any(|o| o.name == v.name) {
            out.push(v);
        }
    }
    out
}

/// Every registered technique's bench groups, with the technique's name.
pub fn bench_groups() -> Vec<(&'static str, &'static BenchGroup)> {
    REGISTRY.iter().flat_map(|r| r.bench.iter().map(move |g| (r.name, g))).collect()
}

/// The scene loader with every registered block: it lives here, beside the registry, because
/// `scene` may not know the techniques.
impl Scene {
    /// Reads and validates a scene file (`Scene::load_with` the registered blocks).
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with(path, &blocks())
    }

    /// Parses scene text; `dir` resolves relative asset paths.
    pub fn parse(path: &str, text: &str, dir: &Path) -> Result<Scene, SceneError> {
        Scene::parse_with(path, text, dir, &blocks())
    }

    /// Parses a scene file's bytes, as `load` reads them (bytes that are not UTF-8 are an error
    /// at their line and column).
    pub fn parse_bytes(path: &str, bytes: &[u8], dir: &Path) -> Result<Scene, SceneError> {
        Scene::parse_with(path, Scene::text_of(path, bytes)?, dir, &blocks())
    }
}
