// cube_capture's per-frame block: world → clip of each face, seen from the capture point.
#ifndef CAPTURE_GLSL
#define CAPTURE_GLSL
layout(set = 0, binding = 3) uniform Capture {
    mat4 face_view_proj[6];
    vec4 eye;  // xyz: the capture point (the hero's centre)
} capture;
#endif
