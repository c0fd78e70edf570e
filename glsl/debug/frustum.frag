#version 450
// A bright line colour, in linear HDR radiance.
layout(location = 0) out vec4 out_color;
void main() {
    out_color = vec4(4.0, 3.0, 0.2, 1.0);
}
