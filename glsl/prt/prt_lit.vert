#version 450
#extension GL_GOOGLE_include_directive : require
// The hero's vertices, PRT-lit (the talk: "Per-vertex dot products of transfer × lighting").
// Each vertex dots its world-space transfer (prt_transfer.comp) with the frame's SH lighting
// (sh_project). With PRT_L1_PER_PIXEL set (pc.lightmap.y > 0.5) band l = 1 is left out of the
// dot product and passed to the pixel shader, which rotates it to the bump-mapped normal first
// (the seed's normal-mapped PRT); band 0 does not change under rotation.
#include "forward.glsl"
#include "sh.glsl"

#ifndef SH_ORDER
#define SH_ORDER 4
#endif
#define SH_COEFFS (SH_ORDER * SH_ORDER)

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv1;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 uv1;
layout(location = 3) out vec3 prt_rest;   // Σ T_i·L_i over the bands the vertex shader does
layout(location = 4) out vec3 prt_l1;     // the transfer's band 1 (for the pixel shader)
layout(location = 5) out vec4 visibility; // world visibility bands 0–1 (specular occlusion)
// The lighting's band 1, for the pixel shader's rotated dot product: passed on rather than read
// there, so the coefficients are read in one shader stage only (one barrier scope).
layout(location = 6) flat out vec3 sh_l1[3];

layout(std430, set = 0, binding = 4) readonly buffer Coeffs { vec4 c[]; } sh;
layout(std430, set = 0, binding = 5) readonly buffer World { float f[]; } xfer;

void main() {
    vec4 p = vec4(in_position, 1.0);
    world_pos = vec3(dot(pc.model_row[0], p), dot(pc.model_row[1], p), dot(pc.model_row[2], p));
    mat3 linear = transpose(mat3(pc.model_row[0].xyz, pc.model_row[1].xyz, pc.model_row[2].xyz));
    world_normal = linear * in_normal;
    uv1 = in_uv1;
    uint o = 20u * uint(gl_VertexIndex);
    bool per_pixel = pc.lightmap.y > 0.5;
    vec3 sum = vec3(0.0);
    for (uint i = 0u; i < uint(SH_COEFFS); ++i) {
        if (!(per_pixel && sh_band(i) == 1u)) {
            sum += xfer.f[o + i] * sh.c[i].rgb;
        }
    }
    prt_rest = sum;
    prt_l1 = SH_ORDER > 1 ? vec3(xfer.f[o + 1u], xfer.f[o + 2u], xfer.f[o + 3u]) : vec3(0.0);
    for (uint m = 0u; m < 3u; ++m) {
        sh_l1[m] = SH_ORDER > 1 ? sh.c[1u + m].rgb : vec3(0.0);
    }
    visibility = vec4(xfer.f[o + 16u], xfer.f[o + 17u], xfer.f[o + 18u], xfer.f[o + 19u]);
    gl_Position = frame.view_proj * vec4(world_pos, 1.0);
}
