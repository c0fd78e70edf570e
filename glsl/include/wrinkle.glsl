// The wrinkle weight's per-triangle ratio, shared by the geometry-shader and compute paths
// (engine::techniques::cloth::wrinkle): the deformed area times the precomputed 1 / A_bind.
// `precise` keeps the compiler from fusing or reordering differently in the two stages, so
// both paths compute the same float.
#ifndef WHITEOUT_WRINKLE_GLSL
#define WHITEOUT_WRINKLE_GLSL

// Texels per row of the accumulation image (wrinkle::WIDTH).
const uint WRINKLE_WIDTH = 256u;

// The ratio r = A / A_bind, or a negative value when the triangle is skipped (degenerate in
// bind pose: inv_bind = 0; or a non-finite deformed ratio).
float wrinkle_ratio(vec3 a, vec3 b, vec3 c, float inv_bind) {
    if (!(inv_bind > 0.0)) {
        return -1.0;
    }
    precise vec3 e1 = b - a;
    precise vec3 e2 = c - a;
    precise vec3 x = vec3(e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x);
    precise float len2 = x.x * x.x + x.y * x.y + x.z * x.z;
    precise float r = 0.5 * sqrt(len2) * inv_bind;
    return (isnan(r) || isinf(r)) ? -1.0 : r;
}

ivec2 wrinkle_texel(uint v) {
    return ivec2(int(v % WRINKLE_WIDTH), int(v / WRINKLE_WIDTH));
}

#endif
