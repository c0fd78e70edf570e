//! `whiteout bake-prt`: per-vertex PRT transfer of a glTF file's meshes into a `.prt` file
//! (`engine::techniques::prt::bake`). The mesh is every triangle of every node with a mesh, in
//! world space, skinned nodes in their bind pose (`PrtMesh::from_gltf`). Every check on the
//! arguments and the output path runs before the bake, so bad input costs nothing and writes
//! nothing; the file itself is written atomically.
use crate::cli::BakePrtArgs;
use anyhow::{anyhow, bail, Result};
use std::path::Path;
use whiteout_engine::techniques::prt::bake::{bake, write_prt, BakeSettings, PrtMesh};

fn settings(a: &BakePrtArgs) -> Result<BakeSettings> {
    let s = BakeSettings { order: a.order as usize, bounces: a.bounces, samples: a.samples, seed: a.seed, albedo: a.albedo, quiet: a.quiet };
    s.validate().map_err(|e| anyhow!("{}: cannot bake with --{e}", a.mesh.display()))?;
    Ok(s)
}

/// The output must be a `.prt` file name in a directory that exists.
fn check_out(out: &Path) -> Result<()> {
    if out.is_dir() {
        bail!("{}: is a directory (expected a .prt file name for --out)", out.display());
    }
    if out.extension().is_none_or(|e| !e.eq_ignore_ascii_case("prt")) {
        bail!("{}: --out must name a .prt file", out.display());
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        bail!("{}: the directory {} does not exist (expected an existing directory for --out)", out.display(), parent.display());
    }
    Ok(())
}

pub fn bake_prt_cmd(a: BakePrtArgs) -> Result<()> {
    let s = settings(&a)?;
    check_out(&a.out)?;
    let mesh = PrtMesh::load(&a.mesh)?;
    if mesh.triangle_count() == 0 {
        bail!("{}: no triangles to bake (expected a glTF with triangle meshes)", a.mesh.display());
    }
    let baked = bake(&mesh, &s)?;
    write_prt(&a.out, &baked)?;
    eprintln!(
        "baked {} vertices, {} triangles of {} (order {}, {} bounces, {} samples, seed {}, albedo {}) into {}",
        mesh.vertex_count(),
        mesh.triangle_count(),
        a.mesh.display(),
        s.order,
        s.bounces,
        s.samples,
        s.seed,
        s.albedo,
        a.out.display()
    );
    Ok(())
}
