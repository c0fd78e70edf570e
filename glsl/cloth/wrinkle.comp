#version 450
#extension GL_GOOGLE_include_directive : require
// wrinkle_weight, compute path (devices without geometry shaders): per vertex, over its
// bind-pose adjacency (its triangles, ascending: the geometry shader's primitive order), the
// same ratios summed in the same order into the same texel.
#include "wrinkle.glsl"
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Bind { float inv_area[]; } bind_pose;
layout(std430, set = 0, binding = 1) readonly buffer Skinned { float f[]; } skinned;
layout(std430, set = 0, binding = 2) readonly buffer Indices { uint i[]; } indices;
layout(std430, set = 0, binding = 3) readonly buffer Offsets { uint o[]; } offsets;
layout(std430, set = 0, binding = 4) readonly buffer Triangles { uint t[]; } triangles;
layout(set = 0, binding = 5, rgba32f) uniform writeonly image2D accum;
layout(push_constant) uniform Push { uint count; } pc;

vec3 position(uint v) {
    return vec3(skinned.f[8u * v], skinned.f[8u * v + 1u], skinned.f[8u * v + 2u]);
}

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= pc.count) {
        return;
    }
    float sum = 0.0;
    float n = 0.0;
    for (uint k = offsets.o[v]; k < offsets.o[v + 1u]; ++k) {
        uint t = triangles.t[k];
        float r = wrinkle_ratio(position(indices.i[3u * t]), position(indices.i[3u * t + 1u]), position(indices.i[3u * t + 2u]), bind_pose.inv_area[t]);
        if (r >= 0.0) {
            sum += r;
            n += 1.0;
        }
    }
    imageStore(accum, wrinkle_texel(v), vec4(sum, n, 0.0, 0.0));
}
