#version 450
#extension GL_GOOGLE_include_directive : require
// The shadow light's frustum as 12 lines: each corner of its clip-space cube taken back to
// world space through the inverse of its view-projection, then into the camera's clip space.
#include "forward.glsl"

// The cube's 12 edges as pairs of corner indices (bit 0: x, bit 1: y, bit 2: z).
const int EDGES[24] = int[24](0, 1, 2, 3, 4, 5, 6, 7, 0, 2, 1, 3, 4, 6, 5, 7, 0, 4, 1, 5, 2, 6, 3, 7);

void main() {
    int c = EDGES[gl_VertexIndex];
    vec4 ndc = vec4((c & 1) != 0 ? 1.0 : -1.0, (c & 2) != 0 ? 1.0 : -1.0, (c & 4) != 0 ? 1.0 : 0.0, 1.0);
    vec4 world = inverse(frame.shadow_view_proj) * ndc;
    gl_Position = frame.view_proj * vec4(world.xyz / world.w, 1.0);
}
