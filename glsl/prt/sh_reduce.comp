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

vec3 item(uint k, uint c) {
    return k < pc.count ? partials_in[k * pc.coeffs + c].rgb : vec3(0.0);
}

void main() {
    uint lid = gl_LocalInvocationID.x;
    uint base = gl_WorkGroupID.x * (SH_TREE_THREADS * SH_TREE_ITEMS) + lid;
    for (uint c0 = 0u; c0 < pc.coeffs; c0 += SH_TREE_BATCH) {
        uint n = min(SH_TREE_BATCH, pc.coeffs - c0);
        // (a + b) + (c + d) per coefficient, straight into this invocation's sh_tree slots.
        for (uint k = 0u; k < n; ++k) {
            uint c = c0 + k;
            vec3 a = item(base, c) + item(base + SH_TREE_THREADS, c);
            sh_tree[k][lid] = a + (item(base + 2u * SH_TREE_THREADS, c) + item(base + 3u * SH_TREE_THREADS, c));
        }
        sh_tree_sum(n);
        if (lid < n) {
            uint c = c0 + lid;
            vec3 sum = sh_tree[lid][0];
            if (pc.sun_radiance.w > 0.0) {
                sum += pc.sun_radiance.rgb * sh_cone_light(c, pc.sun_dir.xyz, pc.sun_dir.w);
            }
            partials_out[gl_WorkGroupID.x * pc.coeffs + c] = vec4(sum, 0.0);
        }
        sh_tree_done();
    }
}
