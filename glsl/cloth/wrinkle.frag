#version 450
// wrinkle_weight, geometry-shader path: (r, 1) added onto the vertex's texel.
layout(location = 0) in float ratio;
layout(location = 0) out vec4 accum;

void main() {
    accum = vec4(ratio, 1.0, 0.0, 0.0);
}
