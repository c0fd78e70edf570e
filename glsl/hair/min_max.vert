#version 450
#extension GL_GOOGLE_include_directive : require
// min_max_depth for hair cards: the same pass and blend as the particle sprites (the seed: it
// works for non-closed meshes such as the hair geometry). A card is thin: front and back are
// its own depth, and it adds its optical depth (density × card thickness).
#include "particles.glsl"
#include "hair.glsl"
layout(std430, set = 0, binding = 1) readonly buffer Cards { HairVertex v[]; } cards;
layout(push_constant) uniform Push { float optical_depth; } pc;
layout(location = 0) out float depth;
layout(location = 1) out float optical;
void main() {
    vec3 p = cards.v[gl_VertexIndex].position.xyz;
    depth = light_depth(p);
    optical = pc.optical_depth;
    gl_Position = pf.light_view_proj * vec4(p, 1.0);
}
