#version 450
#extension GL_GOOGLE_include_directive : require
// glTF meshes with their materials: object → world → clip, the normal and tangent in world
// space, both UV sets.
#include "forward.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv1;
layout(location = 3) in vec4 in_tangent;
layout(location = 4) in vec2 in_uv0;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 uv1;
layout(location = 3) out vec4 world_tangent;
layout(location = 4) out vec2 uv0;

void main() {
    vec4 p = vec4(in_position, 1.0);
    world_pos = vec3(dot(pc.model_row[0], p), dot(pc.model_row[1], p), dot(pc.model_row[2], p));
    // Rotation and uniform scale: the linear part transforms normals and tangents up to length.
    mat3 linear = transpose(mat3(pc.model_row[0].xyz, pc.model_row[1].xyz, pc.model_row[2].xyz));
    world_normal = linear * in_normal;
    world_tangent = vec4(linear * in_tangent.xyz, in_tangent.w);
    uv0 = in_uv0;
    uv1 = in_uv1;
    gl_Position = frame.view_proj * vec4(world_pos, 1.0);
}
