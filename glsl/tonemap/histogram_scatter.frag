#version 450
// histogram_scatter, fragment stage: each point adds 1 to its bin (additive blending).
layout(location = 0) out float count;

void main() {
    count = 1.0;
}
