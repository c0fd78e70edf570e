#version 450
#extension GL_GOOGLE_include_directive : require
// sh_project, levels ≥ 1: tree-sums groups of 256 partial sums per coefficient, as level 0
// does (sh_tree.glsl). The last level (one workgroup left) also adds the sun analytically as a
// zonal cone (DirectXSH XMSHEvalConeLight): a 2° disk point-sampled in a 64² capture misses or
// doubles texels, so the capture paints it down and this pass adds it back exactly.
#include "sh_tree.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer In { vec4 partials_in[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { vec4 partials_out[]; };

layout(push_constant) uniform Push {
    vec4 sun_dir;      // xyz: unit direction toward the sun; w: 1 − cos of its half-angle
    vec4 sun_radiance; // rgb: the disk's radiance; w: 1 to add it (last level only)
    uint count;        // partial sums in, per coefficient
    uint coeffs;
} pc;

void item(uint k, inout vec3 acc[SH_MAX_COEFFS]) {
    for (uint c = 0u; c < pc.coeffs; ++c) {
        acc[c] = k < pc.count ? partials_in[k * pc.coeffs + c].rgb : vec3(0.0);
    }
}

void main() {
    uint base = gl_WorkGroupID.x * (SH_TREE_THREADS * SH_TREE_ITEMS) + gl_LocalInvocationID.x;
    vec3 a[SH_MAX_COEFFS], b[SH_MAX_COEFFS], d[SH_MAX_COEFFS];
    item(base, a);
    item(base + SH_TREE_THREADS, b);
    for (uint c = 0u; c < pc.coeffs; ++c) a[c] += b[c];
    item(base + 2u * SH_TREE_THREADS, b);
    item(base + 3u * SH_TREE_THREADS, d);
    for (uint c = 0u; c < pc.coeffs; ++c) a[c] += b[c] + d[c];
    sh_tree_reduce(a, pc.coeffs);
    if (gl_LocalInvocationID.x < pc.coeffs) {
        uint c = gl_LocalInvocationID.x;
        vec3 sum = sh_tree[c][0];
        if (pc.sun_radiance.w > 0.0) {
            sum += pc.sun_radiance.rgb * sh_cone_light(c, pc.sun_dir.xyz, pc.sun_dir.w);
        }
        partials_out[gl_WorkGroupID.x * pc.coeffs + c] = vec4(sum, 0.0);
    }
}
