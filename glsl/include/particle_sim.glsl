// Particle state and the hash that seeds it (engine::techniques::particles::sim is the twin).
#ifndef PARTICLE_SIM_GLSL
#define PARTICLE_SIM_GLSL

struct Particle {
    vec4 pos_age; // xyz: position (m); w: age (s)
    vec4 vel_gen; // xyz: velocity (m/s); w: generation (respawn count, exact to 2^24)
};

// PCG-style integer hash (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering", pcg).
uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A float in [0, 1) from the top 24 bits: exact in fp32 and in the twin.
float hash_unit(uint h) {
    return float(h >> 8u) * (1.0 / 16777216.0);
}

#endif
