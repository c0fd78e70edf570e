#version 450
#extension GL_GOOGLE_include_directive : require
// One triangle covering the viewport, carrying each corner's world-space view ray. The camera
// is the frame's (the Frame block), so a shot script's camera moves the sky with the geometry.
#include "forward.glsl"

layout(location = 0) out vec3 ray;

void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    vec2 ndc = uv * 2.0 - 1.0;
    mat4 inv = inverse(frame.view_proj);
    vec4 near = inv * vec4(ndc, 0.0, 1.0);
    vec4 far = inv * vec4(ndc, 1.0, 1.0);
    // Linear in screen space for a pinhole camera, so interpolating it is exact.
    ray = far.xyz / far.w - near.xyz / near.w;
    gl_Position = vec4(ndc, 1.0, 1.0);
}
