#version 450
// The smoke scene's mesh: object → world → clip, with the normal in world space.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(push_constant) uniform Push {
    mat4 view_proj;
    mat4 model;
} pc;

layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;

void main() {
    vec4 wp = pc.model * vec4(in_position, 1.0);
    world_pos = wp.xyz;
    // The model matrix is a pure rotation, so it transforms normals as well.
    world_normal = mat3(pc.model) * in_normal;
    gl_Position = pc.view_proj * wp;
}
