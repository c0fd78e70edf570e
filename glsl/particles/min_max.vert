#version 450
#extension GL_GOOGLE_include_directive : require
// min_max_depth: each particle as a sprite facing the shadow light, carrying its linear light
// depth, its radius in those units and its density-opacity.
#include "particles.glsl"

layout(std430, set = 0, binding = 1) readonly buffer State { Particle p[]; } state;
layout(location = 0) out vec2 uv;
layout(location = 1) out float depth;
layout(location = 2) out float radius;   // sprite radius in linear light-depth units
layout(location = 3) out float density;  // opacity × density (1/m) × the light's range (m)

void main() {
    uint i = uint(gl_InstanceIndex);
    EmitterGpu em = emitters.e[emitter_of(i)];
    vec3 centre = state.p[i].pos_age.xyz;
    uv = SPRITE_CORNERS[gl_VertexIndex];
    float size = em.shape.x;
    vec3 world = centre + size * (uv.x * pf.light_right.xyz + uv.y * pf.light_up.xyz);
    float range = pf.light_forward.w - pf.light_eye.w;
    depth = light_depth(centre);
    radius = size / range;
    density = em.albedo_opacity.a * em.shape.y * range;
    gl_Position = pf.light_view_proj * vec4(world, 1.0);
}
