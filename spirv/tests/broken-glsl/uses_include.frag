#version 450
#extension GL_GOOGLE_include_directive : require
#include "answer.glsl"
layout(location = 0) out vec4 color;
void main() {
#ifdef RED
    color = vec4(ANSWER, 0.0, 0.0, 1.0);
#else
    color = vec4(RED_IS_UNDEFINED);
#endif
}
