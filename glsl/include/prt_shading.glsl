// Pieces of PRT shading shared by prt/prt_lit.frag and its CPU twin
// (engine::techniques::prt::transfer): the band-1 rotation to a bumped normal, the procedural
// bump that stands in for a normal map, and the cube-atlas lookup.
#ifndef PRT_SHADING_GLSL
#define PRT_SHADING_GLSL
#include "cube.glsl"

// The rotation taking unit a to unit b about a × b (Rodrigues); identity when they agree and a
// half turn about any perpendicular when opposite.
mat3 rotation_between(vec3 a, vec3 b) {
    vec3 v = cross(a, b);
    float c = dot(a, b);
    if (c > 1.0 - 1e-7) {
        return mat3(1.0);
    }
    if (c < -1.0 + 1e-7) {
        vec3 p = abs(a.x) < 0.9 ? normalize(cross(a, vec3(1, 0, 0))) : normalize(cross(a, vec3(0, 1, 0)));
        return 2.0 * outerProduct(p, p) - mat3(1.0);
    }
    mat3 k = mat3(0.0, v.z, -v.y, -v.z, 0.0, v.x, v.y, -v.x, 0.0);
    return mat3(1.0) + k + k * k / (1.0 + c);
}

// Band-1 coefficients (c1,−1, c1,0, c1,1) as the linear function K·a·ω with
// a = (−c1,1, −c1,−1, c1,0) (DirectXSH's Y1 = K·(−y, z, −x)), rotated by r, and back.
vec3 rotate_band1(mat3 r, vec3 c) {
    vec3 a = r * vec3(-c.z, -c.x, c.y);
    return vec3(-a.y, a.z, -a.x);
}

// A procedural bump: the normal tilted by the gradient of a sum of sines over world space,
// `strength` its slope. It stands in for a tangent-space normal map (the engine does not draw
// glTF textures yet) and is exactly the vertex normal at strength 0.
vec3 bumped_normal(vec3 n, vec3 p, float strength) {
    if (!(strength > 0.0)) {
        return n;
    }
    const float f = 37.0;
    vec3 g = vec3(cos(f * p.x) * sin(f * 0.7 * p.z), cos(f * 0.9 * p.y), -sin(f * p.x) * 0.7 * cos(f * 0.7 * p.z));
    vec3 t = g - dot(g, n) * n;
    return normalize(n - strength * t);
}

// The capture atlas (6N × N) along direction d, bilinear within the face (clamped half a
// texel from its edges so faces do not bleed into each other).
vec3 sample_atlas(sampler2D atlas, vec3 d, float face_size) {
    vec2 st;
    uint face = cube_direction_to_face(d, st);
    vec2 texel = clamp(st * face_size, vec2(0.5), vec2(face_size - 0.5));
    vec2 uv = vec2(float(face) * face_size + texel.x, texel.y) / vec2(6.0 * face_size, face_size);
    return textureLod(atlas, uv, 0.0).rgb;
}

#endif
