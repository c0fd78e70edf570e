#version 450
// The same memory traffic as local_array.comp without the array: a handful of registers.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer Data { uint values[]; };
layout(push_constant) uniform Push { uint n; } pc;

void main() {
    uint id = gl_GlobalInvocationID.x;
    float sum = 0.0;
    for (int i = 0; i < 64; i++) {
        sum += float(values[(id * 13u + uint(i)) % pc.n]);
    }
    values[id] = floatBitsToUint(sum);
}
