#version 450
// One triangle covering the viewport, from gl_VertexIndex alone (no vertex buffer): corners
// (−1, −1), (3, −1), (−1, 3) in clip space. The fragment shader works from gl_FragCoord.
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
