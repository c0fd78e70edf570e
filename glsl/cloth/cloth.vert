#version 450
#extension GL_GOOGLE_include_directive : require
// The garment: skinned vertices through the instance's model matrix, its UVs, and the
// per-vertex wrinkle weight from the accumulation image (interpolated: the seed's "per
// vertex, for smooth blending").
#include "forward.glsl"
#include "wrinkle.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 uv;
layout(location = 3) out float wrinkle;

// (Σ r, count) per vertex (wrinkle_weight).
layout(set = 0, binding = 3) uniform sampler2D accum;
layout(std430, set = 0, binding = 4) readonly buffer Uvs { vec2 uv[]; } uvs;

void main() {
    vec4 p = vec4(in_position, 1.0);
    world_pos = vec3(dot(pc.model_row[0], p), dot(pc.model_row[1], p), dot(pc.model_row[2], p));
    mat3 linear = transpose(mat3(pc.model_row[0].xyz, pc.model_row[1].xyz, pc.model_row[2].xyz));
    world_normal = linear * in_normal;
    uint v = uint(gl_VertexIndex);
    uv = uvs.uv[v];
    vec2 a = texelFetch(accum, wrinkle_texel(v), 0).xy;
    // pc.lightmap.y: the gain; a vertex without a usable triangle has no wrinkle.
    wrinkle = a.y > 0.0 ? clamp(pc.lightmap.y * (1.0 - a.x / a.y), 0.0, 1.0) : 0.0;
    gl_Position = frame.view_proj * vec4(world_pos, 1.0);
}
