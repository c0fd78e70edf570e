#version 450
// Writes pattern(x, y) = (x, y, x*y/64, 1) into an rgba32f storage image, or NaN everywhere
// when nan != 0 (the aliasing canary).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D dst;
layout(push_constant) uniform Push { uint nan; } pc;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) return;
    float n = uintBitsToFloat(0x7fc00000u);
    vec4 v = pc.nan != 0u ? vec4(n) : vec4(p.x, p.y, float(p.x * p.y) / 64.0, 1.0);
    imageStore(dst, p, v);
}
