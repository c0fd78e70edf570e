#version 450
#extension GL_GOOGLE_include_directive : require
// sh_project, level 0: each cube-atlas texel times its solid angle × basis weights (a LUT
// built in f64 on the CPU and rounded once to f32; with ANALYTIC_WEIGHTS a table of solid
// angles only, the basis evaluated here), tree-summed 256 texels per workgroup
// (sh_tree.glsl). The item order inside a group does not change the tree's depth.
#include "sh_tree.glsl"
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform sampler2D atlas;
layout(std430, set = 0, binding = 1) readonly buffer Lut { float lut[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Partials { vec4 partials[]; };

layout(push_constant) uniform Push {
    uint face;   // texels per face edge; the atlas is 6·face × face
    uint coeffs; // order²
} pc;

#ifdef ANALYTIC_WEIGHTS
#include "cube.glsl"
// `lut` holds the solid angle of each face texel (row-major, face × face, the six faces
// share it); the basis is evaluated here at the texel centre's direction, in f32.
void term(uint t, uint texels, uint width, inout vec3 acc[SH_MAX_COEFFS]) {
    uint x = t % width, j = t / width;
    uint face = x / pc.face, i = x % pc.face;
    vec2 uv = vec2(float(2u * i + 1u), float(2u * j + 1u)) / float(pc.face) - 1.0;
    float y[SH_MAX_COEFFS];
    sh_eval_basis(cube_face_direction(face, uv), y);
    float omega = t < texels ? lut[j * pc.face + i] : 0.0;
    vec3 radiance = t < texels ? texelFetch(atlas, ivec2(x, j), 0).rgb : vec3(0.0);
    for (uint c = 0u; c < pc.coeffs; ++c) {
        acc[c] = radiance * (omega * y[c]);
    }
}
#else
void term(uint t, uint texels, uint width, inout vec3 acc[SH_MAX_COEFFS]) {
    vec3 radiance = t < texels ? texelFetch(atlas, ivec2(t % width, t / width), 0).rgb : vec3(0.0);
    for (uint c = 0u; c < pc.coeffs; ++c) {
        acc[c] = radiance * (t < texels ? lut[t * pc.coeffs + c] : 0.0);
    }
}
#endif

void main() {
    uint width = 6u * pc.face;
    uint texels = width * pc.face;
    // Items base + lid + {0, 64, 128, 192}: neighbouring invocations read neighbouring texels.
    uint base = gl_WorkGroupID.x * (SH_TREE_THREADS * SH_TREE_ITEMS) + gl_LocalInvocationID.x;
    vec3 a[SH_MAX_COEFFS], b[SH_MAX_COEFFS];
    term(base, texels, width, a);
    term(base + SH_TREE_THREADS, texels, width, b);
    for (uint c = 0u; c < pc.coeffs; ++c) a[c] += b[c];
    vec3 d[SH_MAX_COEFFS];
    term(base + 2u * SH_TREE_THREADS, texels, width, b);
    term(base + 3u * SH_TREE_THREADS, texels, width, d);
    for (uint c = 0u; c < pc.coeffs; ++c) a[c] += b[c] + d[c];
    sh_tree_reduce(a, pc.coeffs);
    if (gl_LocalInvocationID.x < pc.coeffs) {
        uint c = gl_LocalInvocationID.x;
        partials[gl_WorkGroupID.x * pc.coeffs + c] = vec4(sh_tree[c][0], 0.0);
    }
}
