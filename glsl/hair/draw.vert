#version 450
#extension GL_GOOGLE_include_directive : require
#include "particles.glsl"
#include "hair.glsl"
layout(std430, set = 0, binding = 1) readonly buffer Cards { HairVertex v[]; } cards;
layout(location = 0) out vec3 world;
layout(location = 1) out vec3 tangent;
layout(location = 2) out vec2 uv;
void main() {
    HairVertex h = cards.v[gl_VertexIndex];
    world = h.position.xyz;
    tangent = h.tangent.xyz;
    uv = vec2(h.tangent.w, h.position.w);
    gl_Position = pf.view_proj * vec4(world, 1.0);
}
