#version 450
// One triangle covering the target; the instance count is the work (timestamp_check.rs).
layout(location = 0) flat out uint instance;

void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    instance = uint(gl_InstanceIndex);
    gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
