#version 450
// Two dynamically indexed local arrays, indexed by data the compiler cannot know. ACO keeps a
// small one in registers (NEAR floats: many live VGPRs, so fewer waves fit on a SIMD) and puts
// a large one in scratch memory (FAR floats). compile_only.rs expects both: scratch, and
// fewer waves than small.comp, which does the same loads without the arrays.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer Data { uint values[]; };
layout(push_constant) uniform Push { uint n; } pc;

void main() {
    float far[FAR];
    float near[NEAR];
    uint id = gl_GlobalInvocationID.x;
    for (int i = 0; i < FAR; i++) {
        far[i] = float(values[(id + uint(i) * 7u) % pc.n]);
    }
    for (int i = 0; i < NEAR; i++) {
        near[i] = float(values[(id + uint(i) * 5u) % pc.n]);
    }
    float sum = 0.0;
    for (int i = 0; i < 64; i++) {
        uint k = values[(id * 13u + uint(i)) % pc.n];
        sum += far[k % uint(FAR)] * near[k % uint(NEAR)];
    }
    values[id] = floatBitsToUint(sum);
}
