#version 450
#extension GL_GOOGLE_include_directive : require
// A light card: an emissive square facing the capture point, drawn only into cube_capture (the
// talk: small light sources flicker or drop out of a 64² cube, so they are given area there).
#include "capture.glsl"

layout(push_constant) uniform Push {
    vec4 centre;    // xyz: world position; w: half the edge length
    vec4 radiance;  // rgb
    uint face;
} pc;

void main() {
    const vec2 corners[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1), vec2(-1, 1));
    vec3 to_eye = capture.eye.xyz - pc.centre.xyz;
    vec3 dir = dot(to_eye, to_eye) > 1e-12 ? normalize(to_eye) : vec3(0.0, 0.0, 1.0);
    vec3 up = abs(dir.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 right = normalize(cross(up, dir));
    vec3 up2 = cross(dir, right);
    vec2 c = corners[gl_VertexIndex];
    vec3 world = pc.centre.xyz + pc.centre.w * (c.x * right + c.y * up2);
    gl_Position = capture.face_view_proj[pc.face] * vec4(world, 1.0);
}
