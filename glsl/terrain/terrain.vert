#version 450
#extension GL_GOOGLE_include_directive : require
// The terrain's chunks, already in world space (engine::techniques::terrain::mesh).
#include "forward.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;
layout(location = 4) in vec4 in_color;

layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 uv;
layout(location = 3) out vec4 paint;
layout(location = 4) out vec3 world_tangent;

void main() {
    world_pos = in_position;
    world_normal = in_normal;
    uv = in_uv;
    paint = in_color;
    world_tangent = in_tangent.xyz;
    gl_Position = frame.view_proj * vec4(in_position, 1.0);
}
