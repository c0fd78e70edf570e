#version 450
// wrinkle_weight, geometry-shader path: the skinned garment's vertices, with their index.
layout(location = 0) in vec3 in_position;
layout(location = 0) out vec3 v_position;
layout(location = 1) flat out uint v_index;

void main() {
    v_position = in_position;
    v_index = uint(gl_VertexIndex);
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
