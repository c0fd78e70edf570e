//! `whiteout bench`'s morph and cloth rows.
//!
//! * `morph_targets`: the face rig (96², 256 targets) with 1, 16, 64, 128 or 256 targets at
//!   weight ½: the `morph` pass's time and its largest position error against the f64 twin
//!   (on llvmpipe the pass's timestamps do not measure it: `timestamp_check`).
//! * `morph_storage`: all 256 active, sparse against dense storage.
//! * `wrinkle_path`: the cloth scene's garment skinned at 1.4 s, `wrinkle_weight` on the
//!   geometry shader and on compute: the largest error of the per-vertex mean area ratio
//!   against the f64 twin, and the pass's time. The geometry-shader path is a draw: on llvmpipe
//!   its timestamps do not measure its rasterization (it bins draws and rasterizes later).
use super::common::{scene_path, Group, Knob, Output, Row, Setup, Timing};
use anyhow::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use whiteout_engine::rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, ResourceId};
use whiteout_engine::context::Context;
use whiteout_engine::frame::FrameParams;
use whiteout_engine::frame_state::{FrameGraph, FrameState};
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::SceneObjects;
use whiteout_engine::scene::{Scene, WrinklePath};
use whiteout_engine::seam::Bound;
use whiteout_engine::techniques::cloth::{resolve_path, wrinkle, ClothPass};
use whiteout_engine::techniques::morph::{face::face_rig, twin::blend_f64, Morph, Storage};
use whiteout_engine::techniques::skinning::Skinning;

pub(super) const MORPH: Group = Group {
    name: "morph",
    words: &["morph"],
    knobs: &[Knob { name: "morph_targets", technique: "morph", reference: "f64 twin" }, Knob { name: "morph_storage", technique: "morph", reference: "f64 twin" }],
    run: morph_rows,
};
pub(super) const CLOTH: Group = Group { name: "cloth", words: &["cloth", "wrinkle"], knobs: &[Knob { name: "wrinkle_path", technique: "cloth", reference: "f64 twin" }], run: cloth_rows };

/// Runs graph `g` `runs` times (each after `prepare`); returns the time of pass `name` (wall:
/// recording → fence) and the bytes of the last run's readback of `outputs`.
fn run_graph(ctx: &Context, mut g: FrameGraph, mut binds: Vec<(ResourceId, Bound)>, outputs: &[(&str, &BufferHandle)], runs: u32, name: &str, prepare: &mut dyn FnMut()) -> Result<(Timing, Vec<Vec<u8>>)> {
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut buffers = Vec::new();
    let made = outputs.iter().try_for_each(|(label, h)| -> Result<()> {
        let size = g.buffer_desc(h.id()).map_or(4, |d| d.size);
        let mut host = g.import_buffer(&format!("{label}_readback"), BufferDesc { size, usage: vk::BufferUsageFlags::empty() }, import);
        whiteout_engine::display::add_buffer_readback(&mut g, &format!("readback_{label}"), h, &mut host);
        g.export_buffer(&host);
        let buffer = Buffer::new(ctx, "bench_readback", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        binds.push((host.id(), Bound::Buffer(buffer.buffer)));
        buffers.push(buffer);
        Ok(())
    });
    let state: FrameState = FrameParams { width: 1, height: 1, ..Default::default() }.into();
    let result = made.and_then(|()| {
        let r = whiteout_engine::graph_run::run_graph(ctx, g, &binds, runs, &mut |_| {
            prepare();
            Ok(state)
        })?;
        anyhow::ensure!(r.names.iter().any(|n| n == name), "bench: pass {name} did not run");
        let bytes = buffers.iter().map(|b| b.read_bytes()).collect::<Result<Vec<_>, _>>()?;
        Ok((Timing::of(&r.picked_ms(&|n| n == name), &r.wall_ms), bytes))
    });
    buffers.into_iter().for_each(|b| b.destroy(ctx));
    result
}

fn floats(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// The largest |GPU − twin| of the blended positions.
fn morph_error(mesh: &whiteout_engine::geometry::morph::MorphMesh, weights: &[f32], skip: f32, out: &[f32]) -> f64 {
    let base: Vec<_> = mesh.base.iter().zip(&mesh.tangents).map(|(v, t)| (v.position, v.normal, [t[0], t[1], t[2]])).collect();
    let twin = blend_f64(&base, &mesh.targets, weights, skip);
    twin.iter().enumerate().flat_map(|(v, r)| (0..3).map(move |c| (out[8 * v + c] as f64 - r.position[c]).abs())).fold(0.0, f64::max)
}

fn morph_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, mut out) = (setup.ctx, setup.runs, Output::default());
    let face = face_rig("bench_face", 96, 256);
    let skip = 1e-3;
    let one = |active: usize, storage: Storage| -> Result<(Timing, f64, u32)> {
        let mut morph = Morph::new(ctx, std::slice::from_ref(&face), skip, storage)?;
        let weights: Vec<f32> = (0..256).map(|t| if t < active { 0.5 } else { 0.0 }).collect();
        morph.set_weights(0, &weights, 0)?;
        let (mut g, mut binds) = (FrameGraph::typed(), Vec::new());
        let outs = morph.add_pass(&mut g, &mut binds, 0);
        let run = run_graph(ctx, g, binds, &[("morphed", &outs[0])], runs, "morph", &mut || {});
        let visited = morph.visited(0);
        morph.destroy(ctx);
        let (ms, bytes) = run?;
        Ok((ms, morph_error(&face, &weights, skip, &floats(&bytes[0])), visited?[0]))
    };
    for active in [1usize, 16, 64, 128, 256] {
        let (ms, err, visited) = one(active, Storage::Sparse)?;
        let metric = format!("face rig 96², max position error vs the f64 twin (m); {visited} chunks visited");
        // A workload, not a setting: no default.
        out.rows.push(Row { knob: "morph_targets", value: format!("{active} active"), error: err, metric, time: ms, default: false });
    }
    for (value, storage) in [("sparse", Storage::Sparse), ("dense", Storage::Dense)] {
        let (ms, err, visited) = one(256, storage)?;
        let metric = format!("face rig 96², 256 active: max position error vs the f64 twin (m); {visited} chunks visited");
        let default = storage == whiteout_engine::techniques::morph::storage(whiteout_engine::techniques::morph::StorageKind::default());
        out.rows.push(Row { knob: "morph_storage", value: value.into(), error: err, metric, time: ms, default });
    }
    Ok(out)
}

/// One wrinkle path's time and its error against the f64 twin: the garment skinned by
/// `skinning`, then `cloth`'s wrinkle pass, both made for `objects`' scene.
fn wrinkle_row(ctx: &Context, objects: &mut SceneObjects, cloth: &ClothPass, skinning: &Skinning, runs: u32, params: &FrameParams) -> Result<(Timing, f64)> {
    let k = cloth.garment();
    let garment = &objects.geometry.skinned[k];
    let bind: Vec<[f32; 3]> = garment.vertices.iter().map(|v| [v.position[0], v.position[1], v.position[2]]).collect();
    let indices = garment.indices.clone();
    let mut g = FrameGraph::typed();
    let skinned = skinning.add_pass(&mut g, &objects.geometry.skinned, 0);
    let accum = cloth.wrinkle_pass().add_pass(&mut g, &skinned[k]);
    let (w, h) = wrinkle::extent(bind.len());
    let mut accum_buffer = g.create_buffer("accum_copy", BufferDesc { size: w as u64 * h as u64 * 16, usage: vk::BufferUsageFlags::empty() });
    whiteout_engine::display::add_readback(&mut g, "copy_accum", &accum, &mut accum_buffer);
    let (ms, bytes) = run_graph(ctx, g, Vec::new(), &[("accum", &accum_buffer), ("garment", &skinned[k])], runs, "wrinkle_weight", &mut || {
        let _ = objects.prepare_frame(params);
    })?;
    let (acc, skin) = (floats(&bytes[0]), floats(&bytes[1]));
    let deformed: Vec<[f32; 3]> = skin.chunks_exact(8).map(|v| [v[0], v[1], v[2]]).collect();
    let twin = wrinkle::accumulate_f64(&bind, &deformed, &indices);
    let err = twin.iter().enumerate().filter(|(_, t)| t.1 > 0).map(|(v, t)| (acc[4 * v] as f64 / acc[4 * v + 1] as f64 - t.0 / t.1 as f64).abs()).fold(0.0, f64::max);
    Ok((ms, err))
}

fn cloth_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, mut out) = (setup.ctx, setup.runs, Output::default());
    let path = scene_path("cloth.toml");
    let params = FrameParams { time: 1.4, width: 16, height: 16, ..Default::default() };
    for (value, p) in [("gs", WrinklePath::Gs), ("compute", WrinklePath::Compute)] {
        if p == WrinklePath::Gs && resolve_path(ctx, p).is_err() {
            continue;
        }
        let mut scene = Scene::load(&path)?;
        scene.cloth.as_mut().expect("the cloth scene has [cloth]").path = p;
        let mut objects = SceneObjects::new(ctx, &scene)?;
        let measured = (|| -> Result<(Timing, f64)> {
            let shared = objects.shared_without_sky();
            let cloth = whiteout_engine::techniques::cloth::build(ctx, &shared)?.expect("the cloth scene has [cloth]");
            let skinning = match whiteout_engine::techniques::skinning::build(ctx, &shared) {
                Ok(s) => s.expect("the garment is skinned"),
                Err(e) => {
                    cloth.destroy(ctx);
                    return Err(e.into());
                }
            };
            let row = wrinkle_row(ctx, &mut objects, &cloth, &skinning, runs, &params);
            cloth.destroy(ctx);
            skinning.destroy(ctx);
            row
        })();
        objects.destroy(ctx);
        let (ms, err) = measured?;
        let metric = "cloth garment at 1.4 s: max |mean A/A_bind − f64 twin| per vertex".to_string();
        // The default (`auto`) takes the geometry shader where the device has one.
        let default = resolve_path(ctx, WrinklePath::default()).is_ok_and(|r| r == p);
        out.rows.push(Row { knob: "wrinkle_path", value: value.into(), error: err, metric, time: ms, default });
    }
    Ok(out)
}
