#version 450
#extension GL_GOOGLE_include_directive : require
// cube_capture's environment geometry: object → world → the face's clip space. The face is
// pc.lightmap.y (the forward push block, reused so a draw pushes the same data). TEXTURED: a
// glTF part with its material (geometry::textured's vertex layout), which also passes TEXCOORD_0;
// with DEFORMED, a skinned part's plain vertices, whose uv slot carries TEXCOORD_0.
#include "forward.glsl"
#include "capture.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv1;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 uv1;
#ifdef TEXTURED
#ifndef DEFORMED
layout(location = 4) in vec2 in_uv0;
#endif
layout(location = 3) out vec2 uv0;
#endif

void main() {
    vec4 p = vec4(in_position, 1.0);
    world_pos = vec3(dot(pc.model_row[0], p), dot(pc.model_row[1], p), dot(pc.model_row[2], p));
    mat3 linear = transpose(mat3(pc.model_row[0].xyz, pc.model_row[1].xyz, pc.model_row[2].xyz));
    world_normal = linear * in_normal;
    uv1 = in_uv1;
#ifdef TEXTURED
#ifdef DEFORMED
    uv0 = in_uv1;
#else
    uv0 = in_uv0;
#endif
#endif
    gl_Position = capture.face_view_proj[uint(pc.lightmap.y)] * vec4(world_pos, 1.0);
}
