#version 450
#extension GL_GOOGLE_include_directive : require
// The ice sheet, already in world space (engine::techniques::ice::sheet_mesh).
#define NO_FORWARD_PUSH
#include "forward.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 sheet_uv;

void main() {
    world_pos = in_position;
    world_normal = in_normal;
    sheet_uv = in_uv;
    gl_Position = frame.view_proj * vec4(in_position, 1.0);
}
