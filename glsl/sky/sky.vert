#version 450
// One triangle covering the viewport; the fragment shader turns its NDC into a view ray.
layout(location = 0) out vec2 ndc;
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    ndc = uv * 2.0 - 1.0;
    gl_Position = vec4(ndc, 1.0, 1.0);
}
