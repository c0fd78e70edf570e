#version 450
#extension GL_GOOGLE_include_directive : require
// The shadow light's depth map: object → world → the light's clip space. Depth only.
#include "forward.glsl"

layout(location = 0) in vec3 in_position;

void main() {
    vec4 p = vec4(in_position, 1.0);
    vec3 world = vec3(dot(pc.model_row[0], p), dot(pc.model_row[1], p), dot(pc.model_row[2], p));
    gl_Position = frame.shadow_view_proj * vec4(world, 1.0);
}
