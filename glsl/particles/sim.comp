#version 450
#extension GL_GOOGLE_include_directive : require
// particles_sim: one emitter's particles, one invocation each. On a cut (reset) every
// particle is spawned with a staggered age and moved along its spawn velocity for that age;
// otherwise it is integrated over dt (drag towards the wind — for snow, wind plus its fall
// velocity — and buoyancy for smoke), collides with the ground (snow settles, smoke bounces),
// and is respawned with the next generation's random numbers when its lifetime is over.
// Deterministic: every random number comes from (seed, emitter, particle, generation).
// CPU twin: engine::techniques::particles::sim::{spawn_f64, step_f64}.
#include "particle_sim.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer State { Particle p[]; } state;

layout(push_constant) uniform Push {
    vec4 position;  // xyz: spawn centre; w: lifetime
    vec4 extent;    // xyz: spawn half-size; w: spread (m/s)
    vec4 velocity;  // xyz: spawn / fall velocity; w: drag (1/s)
    vec4 wind;      // xyz: wind (m/s); w: ground height
    vec4 params;    // x: buoyancy; y: kind (0 snow, 1 smoke); z: dt; w: 1 on a cut
    uint first;
    uint count;
    uint seed_lo;
    uint seed_hi;
    uint emitter;
} pc;

uint seed_of(uint i, uint generation) {
    return pcg_hash(pc.seed_lo ^ pcg_hash(pc.seed_hi ^ pcg_hash(pc.emitter * 2654435769u ^ pcg_hash(i ^ pcg_hash(generation)))));
}

void spawn(uint i, uint generation, out vec3 pos, out vec3 vel) {
    uint h = seed_of(i, generation);
    vec3 r;
    h = pcg_hash(h); r.x = hash_unit(h);
    h = pcg_hash(h); r.y = hash_unit(h);
    h = pcg_hash(h); r.z = hash_unit(h);
    pos = pc.position.xyz + (2.0 * r - 1.0) * pc.extent.xyz;
    vec3 s;
    h = pcg_hash(h); s.x = hash_unit(h);
    h = pcg_hash(h); s.y = hash_unit(h);
    h = pcg_hash(h); s.z = hash_unit(h);
    vel = pc.velocity.xyz + (2.0 * s - 1.0) * pc.extent.w;
}

// The staggered age of a particle spawned on a cut: uniform over its lifetime.
float first_age(uint i) {
    return hash_unit(pcg_hash(seed_of(i, 0u) ^ 0x5bd1e995u)) * pc.position.w;
}

void collide(inout vec3 pos, inout vec3 vel) {
    float ground = pc.wind.w;
    if (pos.y < ground) {
        pos.y = ground;
        if (pc.params.y < 0.5) {
            vel = vec3(0.0);
        } else {
            vel = vec3(0.8 * vel.x, 0.3 * abs(vel.y), 0.8 * vel.z);
        }
    }
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= pc.count) {
        return;
    }
    uint i = pc.first + k;
    vec3 pos, vel;
    if (pc.params.w > 0.5) {
        spawn(k, 0u, pos, vel);
        float age = first_age(k);
        pos += vel * age;
        collide(pos, vel);
        state.p[i] = Particle(vec4(pos, age), vec4(vel, 0.0));
        return;
    }
    Particle q = state.p[i];
    pos = q.pos_age.xyz;
    vel = q.vel_gen.xyz;
    float age = q.pos_age.w;
    float generation = q.vel_gen.w;
    float dt = pc.params.z;
    bool snow = pc.params.y < 0.5;
    bool settled = snow && pos.y <= pc.wind.w;
    if (!settled) {
        vec3 target = pc.wind.xyz + (snow ? pc.velocity.xyz : vec3(0.0));
        vec3 accel = pc.velocity.w * (target - vel) + vec3(0.0, snow ? 0.0 : pc.params.x, 0.0);
        vel += accel * dt;
        pos += vel * dt;
        collide(pos, vel);
    }
    age += dt;
    if (age >= pc.position.w) {
        generation += 1.0;
        spawn(k, uint(generation), pos, vel);
        age = 0.0;
    }
    state.p[i] = Particle(vec4(pos, age), vec4(vel, generation));
}
