//! The particle passes on the GPU against their f64 twins, under validation: `particles_sim`
//! (spawn on a cut, then steps) and its determinism, and `min_max_depth` (the MIN/MIN/ADD
//! blend of the sprites' depth offset maps, then the blur) against a CPU rasterization of the
//! same sprites from a directional light.
mod support;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use gpu_allocator::MemoryLocation;
use half::f16;
use rendergraph::executor::Executor;
use rendergraph::BufferDesc;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::display::{add_buffer_readback, add_readback};
use whiteout_engine::frame::{readback_import, FrameParams};
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::compile;
use whiteout_engine::scene::Scene;
use whiteout_engine::view::CameraState;
use whiteout_engine::techniques::particles::gpu::{particle_frame, ParticleBuffers};
use whiteout_engine::techniques::particles::min_max::{blur_f64, min_max_f64, MinMaxDepth, Sprite};
use whiteout_engine::techniques::particles::sim::{step_f64, Particle, ParticleSim};

const SIZE: u32 = 64;

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

fn scene(blur: u32) -> Scene {
    let text = format!(
        "[scene]\nname = \"p\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\n\
         [shadow]\nkind = \"directional\"\nposition = [0.5, 6.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\ncolor = [1.0, 1.0, 1.0]\nextent = 2.0\nnear = 0.5\nfar = 12.0\n\
         [particles]\nseed = 11\nwind = [0.3, 0.0, 0.0]\nground = 0.0\nmin_max_size = {SIZE}\nblur_radius = {blur}\n\
         [[emitter]]\nname = \"snow\"\nkind = \"snow\"\ncount = 300\nposition = [0.0, 1.5, 0.0]\nextent = [1.2, 0.6, 1.2]\nvelocity = [0.0, -0.5, 0.0]\nspread = 0.1\nlifetime = 4.0\nsize = 0.12\ndensity = 2.0\nopacity = 0.9\n\
         [[emitter]]\nname = \"smoke\"\nkind = \"smoke\"\ncount = 200\nposition = [0.3, 0.2, 0.0]\nextent = [0.1, 0.0, 0.1]\nvelocity = [0.0, 0.8, 0.0]\nspread = 0.3\nlifetime = 3.0\nsize = 0.2\ndensity = 1.0\nopacity = 0.5\nbuoyancy = 0.4\ng = 0.6\n"
    );
    Scene::parse("p.toml", &text, std::path::Path::new(".")).unwrap()
}

struct Run {
    state: Vec<Particle>,
    min_max: Vec<[f64; 4]>,
}

/// Runs `frames` (the first a cut) of sim + min/max depth and reads both back.
fn run(ctx: &Context, s: &Scene, frames: &[FrameParams]) -> Run {
    let p = s.particles.as_ref().unwrap();
    let sim = ParticleSim::new(ctx, p).unwrap();
    let mut buffers = ParticleBuffers::new(ctx, p).unwrap();
    let mm = MinMaxDepth::new(ctx, p.min_max_size, p.blur_radius).unwrap();
    let mut g = FrameGraph::typed();
    let state = sim.add_pass(&mut g);
    let target = mm.add_passes(&mut g, &state, sim.count, buffers.frame.buffer(0), buffers.emitters.buffer);
    let state_bytes = sim.count as u64 * 32;
    let image_bytes = u64::from(p.min_max_size).pow(2) * 8;
    let mut state_rb = g.import_buffer("state_rb", BufferDesc::new(state_bytes), readback_import());
    add_buffer_readback(&mut g, "readback_state", &state, &mut state_rb);
    g.export_buffer(&state_rb);
    let mut image_rb = g.import_buffer("image_rb", BufferDesc::new(image_bytes), readback_import());
    add_readback(&mut g, "readback_min_max", &target, &mut image_rb);
    g.export_buffer(&image_rb);
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let host = |n, size| Buffer::new(ctx, n, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    let (srb, irb) = (host("state_rb", state_bytes), host("image_rb", image_bytes));
    exec.bind_buffer(state.id(), sim.state.buffer);
    exec.bind_buffer(state_rb.id(), srb.buffer);
    exec.bind_buffer(image_rb.id(), irb.buffer);
    let slot = ctx.frame_slot("particles-test").unwrap();
    for f in frames {
        buffers.frame.write(0, &[particle_frame(s.shadow.as_ref().unwrap(), &CameraState::default(), p, 1, f.time)]).unwrap();
        ctx.begin_frame(&slot).unwrap();
        exec.record(&gpu, slot.cmd, &(*f).into()).unwrap();
        ctx.submit_frame(&slot, None, None).unwrap();
        ctx.wait_frame(&slot).unwrap();
    }
    let bytes = srb.read_bytes().unwrap();
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let state: Vec<Particle> = bytes.chunks_exact(32).map(|c| Particle { pos_age: std::array::from_fn(|k| f(&c[4 * k..])), vel_gen: std::array::from_fn(|k| f(&c[16 + 4 * k..])) }).collect();
    let min_max = irb.read_bytes().unwrap().chunks_exact(8).map(|c| std::array::from_fn(|k| f16::from_le_bytes([c[2 * k], c[2 * k + 1]]).to_f64())).collect();
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    for b in [srb, irb] {
        b.destroy(ctx);
    }
    sim.destroy(ctx);
    buffers.destroy(ctx);
    mm.destroy(ctx);
    assert_eq!(ctx.validation_counts().errors + ctx.validation_counts().warnings, 0, "{:?}", ctx.validation_messages());
    Run { state, min_max }
}

fn frames(n: usize, dt: f32) -> Vec<FrameParams> {
    (0..n).map(|k| FrameParams { time: k as f64 * dt as f64, dt: if k == 0 { 0.0 } else { dt }, reset: k == 0, width: 1, height: 1, ..Default::default() }).collect()
}

#[test]
fn particle_simulation_matches_its_f64_twin() {
    let ctx = ctx();
    let s = scene(0);
    let p = s.particles.as_ref().unwrap();
    // The cut alone, then the cut and one step.
    let spawned = run(&ctx, &s, &frames(1, 0.05)).state;
    let stepped = run(&ctx, &s, &frames(2, 0.05)).state;
    let mut i = 0usize;
    let mut checked = 0;
    // The largest error / tolerance of each check, printed: docs/checks.md's margins.
    let mut worst = [0.0f64; 5];
    let mut check = |which: usize, err: f64, tol: f64| {
        worst[which] = worst[which].max(err / tol);
        err < tol
    };
    for (k, e) in p.emitters.iter().enumerate() {
        for j in 0..e.count {
            let (pos, vel, age, _) = step_f64(&Particle::default(), e, p, k as u32, j, 0.0, true);
            let g = &spawned[i];
            for c in 0..3 {
                // pos = spawn + v·age in fp32: a few ulps of the magnitudes involved.
                let scale = 1.0 + vel[c].abs() * e.lifetime as f64;
                assert!(check(0, (g.pos_age[c] as f64 - pos[c]).abs(), 1e-5 * scale), "spawn {i}: {:?} vs {pos:?}", g.pos_age);
                assert!(check(1, (g.vel_gen[c] as f64 - vel[c]).abs(), 1e-6 * (1.0 + vel[c].abs())));
            }
            assert!(check(2, (g.pos_age[3] as f64 - age).abs(), 1e-6 * e.lifetime as f64));
            // One step from the GPU's own spawned state; respawn decisions within an ulp of the
            // lifetime could go either way, so those particles are skipped.
            if (g.pos_age[3] as f64 + 0.05 - e.lifetime as f64).abs() > 1e-4 {
                let (pos, _, age, generation) = step_f64(g, e, p, k as u32, j, 0.05f32 as f64, false);
                let h = &stepped[i];
                for c in 0..3 {
                    assert!(check(3, (h.pos_age[c] as f64 - pos[c]).abs(), 1e-5 * (1.0 + pos[c].abs())), "step {i}: {:?} vs {pos:?}", h.pos_age);
                }
                assert!(check(4, (h.pos_age[3] as f64 - age).abs(), 1e-5) && h.vel_gen[3] as f64 == generation);
                checked += 1;
            }
            i += 1;
        }
    }
    eprintln!("worst error / tolerance: spawn position {:.2e}, velocity {:.2e}, age {:.2e}; step position {:.2e}, age {:.2e}", worst[0], worst[1], worst[2], worst[3], worst[4]);
    assert!(checked > 400, "only {checked} particles were compared");
    // Some snow has settled on the ground and no particle is below it.
    assert!(stepped.iter().all(|q| q.pos_age[1] >= p.ground));
    support::finish_clean(ctx);
}

#[test]
fn particle_simulation_is_deterministic() {
    let ctx = ctx();
    let s = scene(1);
    let a = run(&ctx, &s, &frames(40, 1.0 / 30.0));
    let b = run(&ctx, &s, &frames(40, 1.0 / 30.0));
    let bits = |r: &Run| r.state.iter().flat_map(|q| q.pos_age.iter().chain(&q.vel_gen).map(|v| v.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b), "two runs differ");
    assert!(a.state.iter().any(|q| q.vel_gen[3] >= 1.0), "40 frames should respawn some particles");
    assert_eq!(a.min_max.iter().map(|t| t.map(f64::to_bits)).collect::<Vec<_>>(), b.min_max.iter().map(|t| t.map(f64::to_bits)).collect::<Vec<_>>());
    support::finish_clean(ctx);
}

/// f32 unit roundoff.
const U32: f64 = 1.0 / 16_777_216.0;

/// The sprites the twin rasterizes, from the GPU's own particle positions, placed by the
/// directional light's definition in f64 (an orthographic look-at from `position` to `target`,
/// world +y up, half-width `extent`, +y down on the map) rather than the engine's matrix; and per
/// sprite a bound (texels) on how far the GPU's f32 projection may put its centre from this
/// one. The GPU's matrix rows are unit vectors over `extent`: each entry within (γ₄ + 4u) of
/// itself plus 27u/extent (24u for a normalized cross product's components, 3u more for the
/// translation's dot with the eye, times |eye|₁; see shadow_map.rs `light_matrix`); its product
/// with the position takes γ₄ more, w is exactly 1, and the viewport's scale and offset two
/// roundings.
fn sprites(s: &Scene, state: &[Particle]) -> (Vec<Sprite>, Vec<f64>) {
    use glam::DVec3;
    let p = s.particles.as_ref().unwrap();
    let shadow = s.shadow.as_ref().unwrap();
    assert!(shadow.kind == whiteout_engine::scene::ShadowKind::Directional && shadow.keys.is_empty(), "a still directional light");
    let support::LookAt { eye, right: side, up, forward: fwd } = support::look_at(shadow.position, shadow.target);
    let (near, range, extent) = (f64::from(shadow.near), f64::from(shadow.far) - f64::from(shadow.near), f64::from(shadow.extent));
    let half = f64::from(p.min_max_size) / 2.0;
    let gamma4 = 4.0 * U32 / (1.0 - 4.0 * U32);
    let eye1 = eye.x.abs() + eye.y.abs() + eye.z.abs();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let mut i = 0;
    for e in &p.emitters {
        for _ in 0..e.count {
            let c = glam::Vec3::from_slice(&state[i].pos_age[..3]).as_dvec3();
            let q = c - eye;
            let ndc = [q.dot(side) / extent, -q.dot(up) / extent];
            let centre_px = [(ndc[0] + 1.0) * half, (ndc[1] + 1.0) * half];
            let bound = |axis: DVec3, ndc: f64| {
                let row = [axis.x / extent, axis.y / extent, axis.z / extent, -axis.dot(eye) / extent];
                let point = [c.x.abs(), c.y.abs(), c.z.abs(), 1.0];
                let entry = |k: usize| (gamma4 + 4.0 * U32) * row[k].abs() + 27.0 * U32 / extent * if k == 3 { eye1 } else { 1.0 };
                let clip: f64 = (0..4).map(|k| (gamma4 * (row[k].abs() + entry(k)) + entry(k)) * point[k]).sum();
                half * (clip + 2.0 * U32 * (ndc.abs() + 1.0))
            };
            // The centre moves along both axes at once.
            err.push(bound(side, ndc[0]).hypot(bound(up, ndc[1])));
            let depth = (q.dot(fwd) - near) / range;
            out.push(Sprite { centre_px, radius_px: e.size as f64 / extent * half, depth, radius_depth: e.size as f64 / range, density: (e.opacity * e.density) as f64 * range });
            i += 1;
        }
    }
    (out, err)
}

/// How many sprites cover each texel centre: the number of blended ADDs its A went through.
fn adds(sprites: &[Sprite], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for s in sprites {
        for (k, a) in out.iter_mut().enumerate() {
            let (u, v) = (((k % n) as f64 + 0.5 - s.centre_px[0]) / s.radius_px, ((k / n) as f64 + 0.5 - s.centre_px[1]) / s.radius_px);
            if u * u + v * v <= 1.0 {
                *a += 1.0;
            }
        }
    }
    out
}

/// Texels whose coverage the rasterizer's sub-pixel snapping, or the GPU's f32 placement of
/// the centre (`centre_err`, texels), could flip for some sprite: a centre moved by e changes
/// (u² + v²) near the rim by at most 2e/r + (e/r)².
fn ambiguous(sprites: &[Sprite], centre_err: &[f64], n: usize) -> Vec<bool> {
    let mut out = vec![false; n * n];
    for (s, e) in sprites.iter().zip(centre_err) {
        let delta = ambiguity(s, *e);
        for (k, flag) in out.iter_mut().enumerate() {
            let (u, v) = (((k % n) as f64 + 0.5 - s.centre_px[0]) / s.radius_px, ((k / n) as f64 + 0.5 - s.centre_px[1]) / s.radius_px);
            if ((u * u + v * v) - 1.0).abs() < delta {
                *flag = true;
            }
        }
    }
    out
}

/// How far from 1 a texel's ρ² = |texel − centre|²/r² may be for its coverage by sprite `s`
/// (centre within `e` texels of the twin's) to go either way.
fn ambiguity(s: &Sprite, e: f64) -> f64 {
    let moved = e / s.radius_px;
    4.0 / (256.0 * s.radius_px) + 1e-4 + 2.0 * moved + moved * moved
}

/// Per texel, how much the GPU's placement of the sprite centres (each within `centre_err`
/// texels of the twin's) may move its values: a centre moved by e changes ρ = |texel − centre|/r
/// by at most e/r, so a covering sprite's depth offset o = √(1 − ρ²)·radius_depth by at most the
/// difference of o over [ρ − e/r, ρ + e/r] (o decreases in ρ). The min/max depths are minima of
/// such terms (a minimum moves by at most the largest term's move), the optical depth A is their
/// sum times 2·density. Returns [for the depths, for A]. Texels whose coverage may change are
/// the ambiguous ones, skipped anyway.
fn placement_tol(sprites: &[Sprite], centre_err: &[f64], n: usize) -> Vec<[f64; 2]> {
    let mut out = vec![[0.0f64; 2]; n * n];
    for (s, e) in sprites.iter().zip(centre_err) {
        let moved = e / s.radius_px;
        let offset = |rho: f64| (1.0 - rho.clamp(0.0, 1.0).powi(2)).sqrt() * s.radius_depth;
        for (k, t) in out.iter_mut().enumerate() {
            let (u, v) = (((k % n) as f64 + 0.5 - s.centre_px[0]) / s.radius_px, ((k / n) as f64 + 0.5 - s.centre_px[1]) / s.radius_px);
            let rho = (u * u + v * v).sqrt();
            if rho > 1.0 {
                continue;
            }
            let d = offset(rho - moved) - offset(rho + moved);
            t[0] = t[0].max(d);
            t[1] += 2.0 * s.density * d;
        }
    }
    out
}

fn fp16_step(v: f64) -> f64 {
    // The spacing of float16 at |v| (10 fraction bits), at least the smallest normal's.
    let e = v.abs().max(6.1e-5).log2().floor();
    2f64.powf(e - 10.0)
}

/// The sparse scene's map: its sprites 19 texels across, so that their discs (area ∝ r²)
/// outweigh the rims the comparison skips (∝ r times the blur's reach).
const SPARSE: u32 = 256;

/// Eight large snow sprites in a finer map, far fewer than `scene`'s 500: sparse enough that
/// the bounds on the comparison's skipped and covered texels (`rim_bound`, `union_floor`) say
/// something.
fn sparse_scene(blur: u32) -> Scene {
    let text = format!(
        "[scene]\nname = \"sparse\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\n\
         [shadow]\nkind = \"directional\"\nposition = [0.5, 6.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\ncolor = [1.0, 1.0, 1.0]\nextent = 2.0\nnear = 0.5\nfar = 12.0\n\
         [particles]\nseed = 5\nground = -5.0\nmin_max_size = {SPARSE}\nblur_radius = {blur}\n\
         [[emitter]]\nname = \"flakes\"\nkind = \"snow\"\ncount = 8\nposition = [0.0, 0.5, 0.0]\nextent = [1.0, 0.2, 1.0]\nvelocity = [0.0, 0.0, 0.0]\nlifetime = 100.0\nsize = 0.3\ndensity = 2.0\nopacity = 0.9\n"
    );
    Scene::parse("sparse.toml", &text, std::path::Path::new(".")).unwrap()
}

#[test]
fn min_max_blend_state_reproduces_the_cpu_reference() {
    let ctx = ctx();
    for blur in [0u32, 2] {
        // The dense scene: 500 overlapping sprites, where the ADDs and MINs pile up.
        min_max_check(&ctx, &scene(blur), blur);
        // The sparse one, where the skipped and covered texels are bounded from the sprites
        // alone, so the comparison cannot thin out unseen (a mask that grows past the rims, or
        // sprites that leave the map or stop covering, fail here).
        let (sp, centre_err, compared, covered) = min_max_check(&ctx, &sparse_scene(blur), blur);
        let n = (SPARSE * SPARSE) as usize;
        let (skip_bound, floor) = (rim_bound(&sp, &centre_err, blur), union_floor(&sp, SPARSE as usize, blur));
        eprintln!("sparse, blur {blur}: skipped {} (bound {skip_bound:.0}); covered and compared {covered} (floor {:.0})", n - compared, floor - skip_bound);
        assert!(((n - compared) as f64) <= skip_bound, "blur {blur}: {} texels skipped, more than the rims hold ({skip_bound:.1})", n - compared);
        assert!(floor - skip_bound > 0.0, "the sparse scene's sprites should cover more than its rims skip");
        assert!(covered as f64 >= floor - skip_bound, "blur {blur}: {covered} covered texels compared, fewer than {:.1}", floor - skip_bound);
    }
    support::finish_clean(ctx);
}

/// Runs one frame of `s` and compares its min/max map with the twin, outside the texels whose
/// coverage may flip; returns the sprites, their centres' error bounds, the texels compared
/// and how many of those the twin covers.
fn min_max_check(ctx: &Context, s: &Scene, blur: u32) -> (Vec<Sprite>, Vec<f64>, usize, usize) {
    let r = run(ctx, s, &frames(1, 0.05));
    let (sp, centre_err) = sprites(s, &r.state);
    let (compared, covered) = min_max_compare(&r, &sp, &centre_err, blur);
    (sp, centre_err, compared, covered)
}

fn min_max_compare(r: &Run, sp: &[Sprite], centre_err: &[f64], blur: u32) -> (usize, usize) {
    let n = (r.min_max.len() as f64).sqrt() as usize;
    let mut cpu = min_max_f64(sp, n);
    let skip = ambiguous(sp, centre_err, n);
    let count = adds(sp, n);
    let placed = placement_tol(sp, centre_err, n);
    if blur == 0 {
        // One conversion of the stored value: up to a step (rounding or truncation).
        // A: one conversion per blended ADD, each ≤ a step of the running sum.
        let tol: Vec<[f64; 3]> = cpu.iter().zip(&count).zip(&placed).map(|((c, a), p)| [fp16_step(c[0]) + p[0], fp16_step(c[1]) + p[0], a.max(1.0) * fp16_step(c[3]) + p[1]]).collect();
        return compare(&r.min_max, &cpu, &skip, &tol, blur);
    }
    // A texel of the blurred image depends on the raw texels in its (2r+1)² window.
    let rr = blur as i64;
    let at = |x: i64, y: i64| ((y.clamp(0, n as i64 - 1)) as usize) * n + x.clamp(0, n as i64 - 1) as usize;
    let grown: Vec<bool> = (0..n * n).map(|k| {
        let (x, y) = ((k % n) as i64, (k / n) as i64);
        (-rr..=rr).any(|dy| (-rr..=rr).any(|dx| skip[at(x + dx, y + dy)]))
    }).collect();
    // Three float16 conversions reach a blurred texel: the raw texels it averages, the
    // horizontal pass's output and its own. Vulkan lets a conversion to float16 round
    // to nearest or toward zero (spec, "Floating-Point Conversions"; llvmpipe's storage
    // writes truncate), so each costs up to one step of the largest value in the window.
    let window_max: Vec<[f64; 6]> = (0..n * n)
        .map(|k| {
            let (x, y) = ((k % n) as i64, (k / n) as i64);
            let mut m = [0f64; 6];
            for dy in -rr..=rr {
                for dx in -rr..=rr {
                    let q = at(x + dx, y + dy);
                    let t = cpu[q];
                    m = [m[0].max(t[0]), m[1].max(t[1]), m[2].max(count[q]), m[3].max(t[3]), m[4].max(placed[q][0]), m[5].max(placed[q][1])];
                }
            }
            m
        })
        .collect();
    cpu = blur_f64(&blur_f64(&cpu, n, blur as usize, true), n, blur as usize, false);
    // A: each raw texel's ADDs (≤ one step each of its sum), then the two passes'
    // conversions. An average moves by at most its inputs' largest move: the window's
    // largest placement term.
    let tol: Vec<[f64; 3]> = window_max.iter().map(|m| [3.0 * fp16_step(m[0]) + m[4], 3.0 * fp16_step(m[1]) + m[4], (m[2] + 2.0) * fp16_step(m[3]) + m[5]]).collect();
    compare(&r.min_max, &cpu, &grown, &tol, blur)
}

/// Half a texel's diagonal: a unit cell lies within this of its centre.
const HALF_DIAGONAL: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// An upper bound on the texels `ambiguous` (grown by the blur's reach) can skip. A sprite
/// skips texel centres at ρ² within δ of 1, so at distances in [r√(1−δ), r√(1+δ)] from its
/// centre; a texel grown from one lies within blur·√2 more. Those centres' unit cells are
/// disjoint and lie in the annulus widened by half a diagonal each side, so they number at most
/// its area.
fn rim_bound(sprites: &[Sprite], centre_err: &[f64], blur: u32) -> f64 {
    let reach = blur as f64 * std::f64::consts::SQRT_2 + HALF_DIAGONAL;
    sprites.iter().zip(centre_err).map(|(s, e)| {
        let delta = ambiguity(s, *e);
        let outer = s.radius_px * (1.0 + delta).sqrt() + reach;
        let inner = (s.radius_px * (1.0 - delta).max(0.0).sqrt() - reach).max(0.0);
        std::f64::consts::PI * (outer * outer - inner * inner)
    }).sum()
}

/// A lower bound on the texel centres the twin's sprites cover, from their discs alone. A
/// disc of radius r holds at least π(r − √2/2)² centres (the cells of the centres inside it
/// cover the smaller disc); the blur spreads cover to every texel within `blur` texels
/// (Chebyshev, so at least the Euclidean disc grown by `blur`); two discs share at most the lens
/// of their discs widened by √2/2. Over a greedily chosen subset (each sprite kept if it adds
/// more than it shares with those kept), Bonferroni's sum less the pairs' shares bounds the
/// union. Every sprite must lie in the map for this to hold, and is asserted to.
fn union_floor(sprites: &[Sprite], n: usize, blur: u32) -> f64 {
    let size = n as f64;
    let grown = |s: &Sprite| s.radius_px + blur as f64;
    let mut kept: Vec<&Sprite> = Vec::new();
    let mut floor = 0.0;
    for (i, a) in sprites.iter().enumerate() {
        let [x, y] = a.centre_px;
        assert!(x - a.radius_px >= 0.0 && y - a.radius_px >= 0.0 && x + a.radius_px <= size && y + a.radius_px <= size, "sprite {i} leaves the map: {:?}", a.centre_px);
        let own = std::f64::consts::PI * (grown(a) - HALF_DIAGONAL).max(0.0).powi(2);
        let shared: f64 = kept.iter().map(|b| {
            let d = (a.centre_px[0] - b.centre_px[0]).hypot(a.centre_px[1] - b.centre_px[1]);
            lens_area(grown(a) + HALF_DIAGONAL, grown(b) + HALF_DIAGONAL, d)
        }).sum();
        if own > shared {
            floor += own - shared;
            kept.push(a);
        }
    }
    floor
}

/// The area two discs of radii `r1`, `r2` with centres `d` apart share.
fn lens_area(r1: f64, r2: f64, d: f64) -> f64 {
    use std::f64::consts::PI;
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        return PI * r1.min(r2).powi(2);
    }
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1)).clamp(-1.0, 1.0).acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2)).clamp(-1.0, 1.0).acos();
    r1 * r1 * (a1 - a1.sin() * a1.cos()) + r2 * r2 * (a2 - a2.sin() * a2.cos())
}

fn compare(gpu: &[[f64; 4]], cpu: &[[f64; 4]], skip: &[bool], tol: &[[f64; 3]], blur: u32) -> (usize, usize) {
    let (mut compared, mut covered) = (0, 0);
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        if skip[k] {
            continue;
        }
        compared += 1;
        covered += (c[0] < 1.0) as usize;
        for ch in [0, 1] {
            let tol = tol[k][ch] + 1e-6;
            assert!((g[ch] - c[ch]).abs() <= tol, "blur {blur} texel {k} ch {ch}: gpu {} cpu {} (tol {tol})", g[ch], c[ch]);
        }
        let t = tol[k][2] + 1e-6;
        assert!((g[3] - c[3]).abs() <= t, "blur {blur} texel {k} A: gpu {} cpu {} (tol {t})", g[3], c[3]);
    }
    let (skipped, twin_covered) = (skip.iter().filter(|&&s| s).count(), cpu.iter().filter(|c| c[0] < 1.0).count());
    eprintln!("blur {blur}: compared {compared} of {} texels, {covered} of them covered; skipped {skipped}; the twin covers {twin_covered}", gpu.len());
    (compared, covered)
}


#[test]
fn a_single_sprite_gives_the_thickness_of_its_depth_offset_map() {
    use whiteout_engine::techniques::particles::phase::{attenuation_f64, decode_min_max, receiver_attenuation_f64};
    let ctx = ctx();
    // One still particle (no velocity, no spread, no extent) at the light's aim point.
    let text = format!(
        "[scene]\nname = \"one\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\n\
         [shadow]\nkind = \"directional\"\nposition = [0.0, 6.0, 0.0]\ntarget = [0.0, 0.5, 0.0]\ncolor = [1.0, 1.0, 1.0]\nextent = 2.0\nnear = 0.5\nfar = 12.0\n\
         [particles]\nmin_max_size = {SIZE}\nblur_radius = 0\nground = -5.0\n\
         [[emitter]]\nname = \"one\"\nkind = \"snow\"\ncount = 1\nposition = [0.0, 0.5, 0.0]\nvelocity = [0.0, 0.0, 0.0]\nlifetime = 100.0\nsize = 0.25\ndensity = 2.0\nopacity = 1.0\n"
    );
    let s = Scene::parse("one.toml", &text, std::path::Path::new(".")).unwrap();
    let r = run(&ctx, &s, &frames(1, 0.05));
    let range = 12.0 - 0.5;
    let (z, radius) = ((5.5 - 0.5) / range, 0.25 / range);
    // The sprite is centred on the target: its centre texel's chord is nearly the sphere's
    // diameter (the texel centre is half a texel, 1/32 of the radius, off the exact centre).
    let centre = r.min_max[(SIZE / 2 * SIZE + SIZE / 2) as usize];
    let t = decode_min_max(centre);
    let off = (0.5f64 / (0.25 / 2.0 * SIZE as f64 / 2.0)).powi(2) * 2.0; // r² of the texel centre
    let chord = 2.0 * (1.0 - off).sqrt() * radius;
    let step = |v: f64| 2f64.powf(v.abs().log2().floor() - 10.0);
    assert!((t.min_z - (z - chord / 2.0)).abs() <= step(z), "front {} vs {}", t.min_z, z - chord / 2.0);
    assert!((t.max_z - (z + chord / 2.0)).abs() <= 2.0 * step(z), "back {} vs {}", t.max_z, z + chord / 2.0);
    let optical = 2.0 * range * chord; // density × chord in metres
    assert!((centre[3] - optical).abs() <= step(optical), "A {} vs {optical}", centre[3]);
    // A receiver behind it sees exp(−A); a particle at its middle half of that. Tolerance:
    // the largest change of either when each stored channel moves by one float16 step.
    let ideal = [z - chord / 2.0, 1.0 - (z + chord / 2.0), 1.0, optical];
    let spread = |f: &dyn Fn([f64; 4]) -> f64| {
        let mut worst: f64 = 0.0;
        for ch in [0usize, 1, 3] {
            for sign in [-1.0, 1.0] {
                let mut t = ideal;
                t[ch] += sign * step(ideal[ch]);
                worst = worst.max((f(t) - f(ideal)).abs());
            }
        }
        worst
    };
    let behind = receiver_attenuation_f64(centre);
    let tol = spread(&|t| receiver_attenuation_f64(t));
    assert!((behind - (-optical).exp()).abs() <= tol, "behind {behind} vs {} (tol {tol})", (-optical).exp());
    let middle = attenuation_f64(centre, z);
    let tol = spread(&|t| attenuation_f64(t, z));
    assert!((middle - (-optical / 2.0).exp()).abs() <= tol, "middle {middle} vs {} (tol {tol})", (-optical / 2.0).exp());
    // An empty texel (a corner) attenuates nothing.
    assert_eq!(attenuation_f64(r.min_max[0], 0.5), 1.0);
    support::finish_clean(ctx);
}
