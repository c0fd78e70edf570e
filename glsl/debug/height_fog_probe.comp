#version 450
#extension GL_GOOGLE_include_directive : require
// height_fog.glsl's functions on a list of rays, for the test that holds them to the f64 twin
// within its f32_bound (engine/tests/height_fog_math.rs).
#include "height_fog.glsl"
layout(local_size_x = 64) in;
struct Case {
    vec4 medium;          // as in the HeightFog block
    vec4 albedo;          // w: g
    vec4 sun_dir;         // w: 1 with a sun
    vec4 sun_irradiance;  // w: march steps N
    vec4 ambient;         // w: a cosθ for height_fog_phase on its own
    vec4 eye;             // xyz
    vec4 dir;             // xyz: unit direction; w: distance
};
layout(std430, set = 0, binding = 0) readonly buffer In { Case cases[]; };
// Two per case: (L_in, T) of height_fog_pixel; (τ closed form, τ march (0 when N = 0),
// height_fog_phase(g, ambient.w), 0).
layout(std430, set = 0, binding = 1) writeonly buffer Out { vec4 result[]; };
layout(push_constant) uniform Push {
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Case c = cases[i];
    HeightFogParams f = HeightFogParams(c.medium, c.albedo, c.sun_dir, c.sun_irradiance, c.ambient);
    result[2u * i] = height_fog_pixel(f, c.eye.xyz, c.dir.xyz, c.dir.w);
    uint n = uint(max(c.sun_irradiance.w, 0.0));
    float closed = height_fog_optical_depth(c.medium, c.eye.xyz, c.dir.xyz, c.dir.w);
    float march = n > 0u ? height_fog_march(c.medium, c.eye.xyz, c.dir.xyz, c.dir.w, n) : 0.0;
    result[2u * i + 1u] = vec4(closed, march, height_fog_phase(c.albedo.w, c.ambient.w), 0.0);
}
