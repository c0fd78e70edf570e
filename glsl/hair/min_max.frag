#version 450
layout(location = 0) in float depth;
layout(location = 1) in float optical;
layout(location = 0) out vec4 out_color;
void main() {
    out_color = vec4(depth, 1.0 - depth, 1.0, optical);
}
