//! `particles_sim`: every emitter's particles in one persistent state buffer, stepped in
//! compute once per frame (`glsl/particles/sim.comp`), and its f64 twin.
use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::Result;
use crate::memory::Buffer;
use crate::scene::{Emitter, EmitterKind, Particles};
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, PassKind, Stage};

/// Bytes of one particle (`Particle` in particle_sim.glsl: two vec4).
pub const PARTICLE_BYTES: u64 = 32;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct SimPush {
    position: [f32; 4],
    extent: [f32; 4],
    velocity: [f32; 4],
    wind: [f32; 4],
    params: [f32; 4],
    first: u32,
    count: u32,
    seed_lo: u32,
    seed_hi: u32,
    emitter: u32,
}

/// One particle as the state buffer holds it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Particle {
    pub pos_age: [f32; 4],
    pub vel_gen: [f32; 4],
}

pub struct ParticleSim {
    pipeline: Pipeline,
    pub state: Buffer,
    pub count: u32,
    particles: Particles,
}

/// The PCG hash of particle_sim.glsl (Jarzynski & Olano 2020).
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// The top 24 bits as a float in [0, 1): exact in f32 and f64 alike.
pub fn hash_unit(h: u32) -> f64 {
    (h >> 8) as f64 / 16_777_216.0
}

fn seed_of(seed: u64, emitter: u32, i: u32, generation: u32) -> u32 {
    let (lo, hi) = (seed as u32, (seed >> 32) as u32);
    pcg_hash(lo ^ pcg_hash(hi ^ pcg_hash(emitter.wrapping_mul(2_654_435_769) ^ pcg_hash(i ^ pcg_hash(generation)))))
}

/// The f64 twin of `spawn`: position and velocity of particle `i` of emitter `emitter` in its
/// `generation`.
pub fn spawn_f64(e: &Emitter, seed: u64, emitter: u32, i: u32, generation: u32) -> ([f64; 3], [f64; 3]) {
    let mut h = seed_of(seed, emitter, i, generation);
    let mut next = || {
        h = pcg_hash(h);
        hash_unit(h)
    };
    let r = [next(), next(), next()];
    let s = [next(), next(), next()];
    let pos = std::array::from_fn(|k| e.position[k] as f64 + (2.0 * r[k] - 1.0) * e.extent[k] as f64);
    let vel = std::array::from_fn(|k| e.velocity[k] as f64 + (2.0 * s[k] - 1.0) * e.spread as f64);
    (pos, vel)
}

/// The staggered age of a particle spawned on a cut.
pub fn first_age_f64(e: &Emitter, seed: u64, emitter: u32, i: u32) -> f64 {
    hash_unit(pcg_hash(seed_of(seed, emitter, i, 0) ^ 0x5bd1_e995)) * e.lifetime as f64
}

fn collide(kind: EmitterKind, ground: f64, pos: &mut [f64; 3], vel: &mut [f64; 3]) {
    if pos[1] < ground {
        pos[1] = ground;
        *vel = match kind {
            EmitterKind::Snow => [0.0; 3],
            EmitterKind::Smoke => [0.8 * vel[0], 0.3 * vel[1].abs(), 0.8 * vel[2]],
        };
    }
}

/// The f64 twin of one `particles_sim` invocation: the particle after a step of `dt` (or, on
/// a cut, freshly spawned).
pub fn step_f64(p: &Particle, e: &Emitter, ps: &Particles, emitter: u32, i: u32, dt: f64, reset: bool) -> ([f64; 3], [f64; 3], f64, f64) {
    let ground = ps.ground as f64;
    if reset {
        let (mut pos, mut vel) = spawn_f64(e, ps.seed, emitter, i, 0);
        let age = first_age_f64(e, ps.seed, emitter, i);
        for k in 0..3 {
            pos[k] += vel[k] * age;
        }
        collide(e.kind, ground, &mut pos, &mut vel);
        return (pos, vel, age, 0.0);
    }
    let mut pos = [0, 1, 2].map(|k| p.pos_age[k] as f64);
    let mut vel = [0, 1, 2].map(|k| p.vel_gen[k] as f64);
    let (mut age, mut generation) = (p.pos_age[3] as f64, p.vel_gen[3] as f64);
    let snow = e.kind == EmitterKind::Snow;
    if !(snow && pos[1] <= ground) {
        for k in 0..3 {
            let target = ps.wind[k] as f64 + if snow { e.velocity[k] as f64 } else { 0.0 };
            let lift = if k == 1 && !snow { e.buoyancy as f64 } else { 0.0 };
            vel[k] += (e.drag as f64 * (target - vel[k]) + lift) * dt;
            pos[k] += vel[k] * dt;
        }
        collide(e.kind, ground, &mut pos, &mut vel);
    }
    age += dt;
    if age >= e.lifetime as f64 {
        generation += 1.0;
        (pos, vel) = spawn_f64(e, ps.seed, emitter, i, generation as u32);
        age = 0.0;
    }
    (pos, vel, age, generation)
}

impl ParticleSim {
    pub fn new(ctx: &Context, particles: &Particles) -> Result<Self> {
        let slot = SlotDesc { binding: 0, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
        let pipeline = ctx.compute_pipeline("particles.sim", whiteout_spirv::get("particles/sim.comp")?, &[slot], std::mem::size_of::<SimPush>() as u32)?;
        let count = particles.total();
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
        let state = match Buffer::new(ctx, "particle_state", count as u64 * PARTICLE_BYTES, usage, MemoryLocation::GpuOnly) {
            Ok(b) => b,
            Err(e) => {
                ctx.release_pipeline(&pipeline);
                return Err(e);
            }
        };
        Ok(ParticleSim { pipeline, state, count, particles: particles.clone() })
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
        self.state.destroy(ctx);
    }

    /// Imports the persistent state (bound once by the renderer) and adds `particles_sim`.
    /// The state carries over from the last frame; a cut (`FrameParams::reset`) respawns all.
    pub fn add_pass(&self, g: &mut FrameGraph) -> BufferHandle {
        let import = BufferImport { initial: Some(Access::StorageRead(Stage::Vertex)), final_access: Access::StorageRead(Stage::Vertex), read_only: false };
        let mut state = g.import_buffer("particle_state", BufferDesc::new(self.state.size), import);
        let (pipeline, id, ps) = (self.pipeline, state.id(), self.particles.clone());
        let mut pass = g.add_pass("particles_sim", PassKind::Compute);
        pass.write_buffer(&mut state, Access::StorageReadWrite(Stage::Compute));
        pass.record(move |ctx| {
            let f = ctx.frame().params;
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer: id }]);
            let mut first = 0;
            for (k, e) in ps.emitters.iter().enumerate() {
                let push = sim_push(&ps, e, k as u32, first, f.dt as f64, f.reset);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
                ctx.dispatch(e.count.div_ceil(64), 1, 1);
                first += e.count;
            }
        });
        state
    }
}

fn sim_push(ps: &Particles, e: &Emitter, emitter: u32, first: u32, dt: f64, reset: bool) -> SimPush {
    let v4 = |v: [f32; 3], w: f32| [v[0], v[1], v[2], w];
    let kind = match e.kind {
        EmitterKind::Snow => 0.0,
        EmitterKind::Smoke => 1.0,
    };
    SimPush {
        position: v4(e.position, e.lifetime),
        extent: v4(e.extent, e.spread),
        velocity: v4(e.velocity, e.drag),
        wind: v4(ps.wind, ps.ground),
        params: [e.buoyancy, kind, dt as f32, reset as u32 as f32],
        first,
        count: e.count,
        seed_lo: ps.seed as u32,
        seed_hi: (ps.seed >> 32) as u32,
        emitter,
    }
}
