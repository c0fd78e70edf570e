//! The offline PRT baker: per-vertex shadowed and interreflected diffuse transfer vectors and
//! visibility bands, by Monte Carlo ray casting against the mesh itself (Sloan, Kautz & Snyder,
//! SIGGRAPH 2002), written to a checked `.prt` file (`prt_file`).
//!
//! **What the transfer means.** For SH lighting L(ω) = Σ L_i Y_i(ω) (conventions.md: real
//! basis, CS phase, polar axis z, world space), a vertex with albedo ρ shades as
//! `exit radiance = ρ · Σ_i T_i · L_i`. T includes the Lambertian 1/π but *not* the vertex's
//! own albedo, so one bake serves any diffuse texture or tint: Σ T_i L_i is the exit radiance
//! for albedo 1. The bounces do carry an albedo, [`BakeSettings::albedo`], of the surfaces the
//! light bounces off (one value for the mesh: the bake does not read textures). The estimators
//! are in `transfer`.
//!
//! **Visibility bands.** V_i = ∫_{n·ω>0} V(ω) Y_i(ω) dω for i < 4 (no cosine, no 1/π): the input
//! of the visibility aperture (bent normal and cone, `reference/techniques.md`), which needs
//! visibility rather than cosine-weighted transfer.
//!
//! **Determinism.** Vertex v's directions come from (seed, v) alone and every sum runs in a
//! fixed order, so the same mesh and settings give a bit-identical file on any number of
//! threads.
//!
//! **Cost.** (bounces + 1) × samples rays per vertex, on all cores (rayon). A progress bar
//! goes to stderr while it is a terminal and [`BakeSettings::quiet`] is off.

mod bvh;
mod cache;
mod error;
mod mesh;
mod prt_file;
mod sampling;
mod transfer;
mod triangle;
#[cfg(test)]
mod file_tests;
#[cfg(test)]
mod tests;

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

pub use cache::{load_or_bake, PrtSource};
pub use error::{FileError, PrtError};
pub use mesh::{Fnv1a64, PrtMesh};
pub use prt_file::{decode, encode, file_len, read_prt, read_prt_for, write_prt, HEADER_BYTES, MAGIC, VERSION};
pub use transfer::ray_epsilon;

use transfer::BakeScene;

/// The SH orders (bands) a bake may have: 4 to 16 coefficients.
pub const MIN_ORDER: usize = 2;
pub const MAX_ORDER: usize = crate::sh::MAX_ORDER;
/// More bounces than this add less than ρ^64 of the first: a typo, not a wish.
pub const MAX_BOUNCES: u32 = 64;
/// Samples per vertex above this are a typo (2^20 rays per vertex per pass).
pub const MAX_SAMPLES: u32 = 1 << 20;
/// The baker's version, written into every `.prt`: bump it in the same commit as any change
/// to what the baker computes (sampling, the transfer's integrand, visibility bands, the
/// BVH's hit rules), so that caches and the `prt` golden are never rendered from a bake by
/// another baker. `load_or_bake` re-bakes a file whose baker differs.
pub const BAKER_VERSION: u32 = 1;

/// The baker's knobs.
#[derive(Clone, Debug, PartialEq)]
pub struct BakeSettings {
    /// SH bands, 2..=4 (order² coefficients per vertex).
    pub order: usize,
    /// Interreflection bounces after the direct pass; 0 = shadowed transfer only. Default 1.
    pub bounces: u32,
    /// Directions per vertex (per pass). Default 256: the Monte Carlo error of a coefficient
    /// is then at most ~(1/√256)·its scale, less with the stratified set.
    pub samples: u32,
    /// Seeds every vertex's directions, with the vertex index. Default 0.
    pub seed: u64,
    /// Diffuse albedo of the surfaces light bounces off, in [0, 1]. Default 0.8.
    pub albedo: f32,
    /// No progress bar, whatever stderr is (tests, logs).
    pub quiet: bool,
}

impl Default for BakeSettings {
    fn default() -> Self {
        BakeSettings { order: 3, bounces: 1, samples: 256, seed: 0, albedo: 0.8, quiet: false }
    }
}

impl BakeSettings {
    /// Every knob in range, or one line saying which is not and what it should be.
    pub fn validate(&self) -> Result<(), PrtError> {
        let bad = |m: String| Err(PrtError::Settings(m));
        if !(MIN_ORDER..=MAX_ORDER).contains(&self.order) {
            return bad(format!("order {} (expected {MIN_ORDER}, 3 or {MAX_ORDER} SH bands)", self.order));
        }
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return bad(format!("samples {} (expected 1..={MAX_SAMPLES})", self.samples));
        }
        if self.bounces > MAX_BOUNCES {
            return bad(format!("bounces {} (expected 0..={MAX_BOUNCES})", self.bounces));
        }
        if !(0.0..=1.0).contains(&self.albedo) {
            return bad(format!("albedo {} (expected 0..=1)", self.albedo));
        }
        Ok(())
    }
}

/// What a bake was made from; the `.prt` header.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrtHeader {
    pub order: u32,
    pub vertex_count: u32,
    pub bounces: u32,
    pub samples: u32,
    pub albedo: f32,
    pub seed: u64,
    /// [`PrtMesh::hash`] of the mesh it was baked for.
    pub mesh_hash: u64,
    /// [`BAKER_VERSION`] of the build that baked it: a cache from another baker is stale.
    pub baker: u32,
}

/// A bake: per vertex, order² transfer coefficients and 4 visibility coefficients (f32).
#[derive(Clone, Debug, PartialEq)]
pub struct PrtBake {
    pub header: PrtHeader,
    /// Vertex-major: vertex v's coefficients are `transfer[v·n² .. (v+1)·n²]`.
    pub transfer: Vec<f32>,
    pub visibility: Vec<[f32; 4]>,
}

impl PrtBake {
    pub fn coefficient_count(&self) -> usize {
        (self.header.order * self.header.order) as usize
    }

    /// The transfer vector of vertex `v`.
    pub fn transfer_of(&self, v: usize) -> &[f32] {
        let n = self.coefficient_count();
        &self.transfer[v * n..(v + 1) * n]
    }
}

fn progress_bar(quiet: bool, len: u64) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("baking PRT {bar:40} {pos}/{len} vertex passes, {eta} left") {
        bar.set_style(style);
    }
    bar
}

/// Bakes `mesh` (see the module docs for what the numbers mean).
pub fn bake(mesh: &PrtMesh, settings: &BakeSettings) -> Result<PrtBake, PrtError> {
    settings.validate()?;
    let s = settings;
    let (order, count, n) = (s.order, s.order * s.order, mesh.vertex_count());
    let scene = BakeScene::new(mesh);
    let bar = progress_bar(s.quiet, n as u64 * (s.bounces as u64 + 1));
    let direct: Vec<_> = (0..n)
        .into_par_iter()
        .map(|v| {
            let d = scene.direct(v, order, s.seed, s.samples);
            bar.inc(1);
            d
        })
        .collect();
    let visibility = direct.iter().map(|d| d.visibility.map(|x| x as f32)).collect();
    let mut previous: Vec<f64> = direct.into_iter().flat_map(|d| d.transfer).collect();
    let mut total = previous.clone();
    for _ in 0..s.bounces {
        let albedo = s.albedo as f64;
        let next: Vec<f64> = (0..n)
            .into_par_iter()
            .flat_map_iter(|v| {
                let t = scene.bounce(v, count, s.seed, s.samples, albedo, &previous);
                bar.inc(1);
                t
            })
            .collect();
        total.iter_mut().zip(&next).for_each(|(t, x)| *t += x);
        previous = next;
    }
    bar.finish_and_clear();
    let header = PrtHeader {
        order: order as u32,
        vertex_count: n as u32,
        bounces: s.bounces,
        samples: s.samples,
        albedo: s.albedo,
        seed: s.seed,
        mesh_hash: mesh.hash(),
        baker: BAKER_VERSION,
    };
    Ok(PrtBake { header, transfer: total.iter().map(|&t| t as f32).collect(), visibility })
}
