#version 450
#extension GL_GOOGLE_include_directive : require
// hair_cards: each card rebuilt every frame from its root vertex of the skinned character (the
// skinning pass's output), so the hair is skinned with the head: a quad from the root along a
// strand direction that leans from the skinned normal towards gravity, its width turned about
// the normal by the card's seeded angle, narrowing to the tip.
#include "hair.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Skinned { float f[]; } skinned;
layout(std430, set = 0, binding = 1) readonly buffer Roots { uvec4 r[]; } roots; // vertex, angle bits, length bits, 0
layout(std430, set = 0, binding = 2) writeonly buffer Cards { HairVertex v[]; } cards;
layout(push_constant) uniform Push {
    vec4 model_row[3];
    float width;
    float droop;   // how far strands lean towards gravity, 0 … 1
    uint count;
} pc;

vec3 to_world(vec3 p) {
    vec4 q = vec4(p, 1.0);
    return vec3(dot(pc.model_row[0], q), dot(pc.model_row[1], q), dot(pc.model_row[2], q));
}

void main() {
    uint c = gl_GlobalInvocationID.x;
    if (c >= pc.count) {
        return;
    }
    uvec4 root = roots.r[c];
    uint o = 8u * root.x;
    vec3 p = to_world(vec3(skinned.f[o], skinned.f[o + 1u], skinned.f[o + 2u]));
    mat3 linear = transpose(mat3(pc.model_row[0].xyz, pc.model_row[1].xyz, pc.model_row[2].xyz));
    vec3 n = linear * vec3(skinned.f[o + 3u], skinned.f[o + 4u], skinned.f[o + 5u]);
    n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 1.0, 0.0);
    vec3 d = normalize(mix(n, vec3(0.0, -1.0, 0.0), pc.droop) + 1e-4 * n);
    vec3 side = abs(dot(d, n)) < 0.999 ? normalize(cross(d, n)) : normalize(cross(d, vec3(1.0, 0.0, 0.0)));
    float angle = uintBitsToFloat(root.y);
    vec3 w = cos(angle) * side + sin(angle) * cross(d, side);
    float len = uintBitsToFloat(root.z);
    vec3 tip = p + d * len;
    vec3 a = p - 0.5 * pc.width * w, b = p + 0.5 * pc.width * w;
    vec3 e = tip - 0.15 * pc.width * w, f = tip + 0.15 * pc.width * w;
    uint k = 6u * c;
    cards.v[k + 0u] = HairVertex(vec4(a, 0.0), vec4(d, -1.0));
    cards.v[k + 1u] = HairVertex(vec4(b, 0.0), vec4(d, 1.0));
    cards.v[k + 2u] = HairVertex(vec4(f, 1.0), vec4(d, 1.0));
    cards.v[k + 3u] = HairVertex(vec4(a, 0.0), vec4(d, -1.0));
    cards.v[k + 4u] = HairVertex(vec4(f, 1.0), vec4(d, 1.0));
    cards.v[k + 5u] = HairVertex(vec4(e, 1.0), vec4(d, -1.0));
}
