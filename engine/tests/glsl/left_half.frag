#version 450
// Writes 0.5 into the left half and leaves the right half as cleared.
layout(location = 0) out vec4 color;
layout(push_constant) uniform Push { float width; } pc;
void main() {
    if (gl_FragCoord.x >= 0.5 * pc.width) discard;
    color = vec4(0.5);
}
