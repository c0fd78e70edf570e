// Cube faces as engine::sh::cube: Vulkan's order +X, −X, +Y, −Y, +Z, −Z and its face
// selection table, (u, v) = (2s − 1, 2t − 1) on a face.
#ifndef CUBE_GLSL
#define CUBE_GLSL

vec3 cube_face_direction(uint face, vec2 uv) {
    float u = uv.x, v = uv.y;
    vec3 d;
    if (face == 0u) d = vec3(1.0, -v, -u);
    else if (face == 1u) d = vec3(-1.0, -v, u);
    else if (face == 2u) d = vec3(u, 1.0, v);
    else if (face == 3u) d = vec3(u, -1.0, -v);
    else if (face == 4u) d = vec3(u, -v, 1.0);
    else d = vec3(-u, -v, -1.0);
    return normalize(d);
}

// The face a direction falls on and its (s, t) in [0, 1]² (ties go to x, then y).
uint cube_direction_to_face(vec3 d, out vec2 st) {
    vec3 a = abs(d);
    uint face;
    float sc, tc, ma;
    if (a.x >= a.y && a.x >= a.z) {
        face = d.x > 0.0 ? 0u : 1u; sc = d.x > 0.0 ? -d.z : d.z; tc = -d.y; ma = a.x;
    } else if (a.y >= a.z) {
        face = d.y > 0.0 ? 2u : 3u; sc = d.x; tc = d.y > 0.0 ? d.z : -d.z; ma = a.y;
    } else {
        face = d.z > 0.0 ? 4u : 5u; sc = d.z > 0.0 ? d.x : -d.x; tc = -d.y; ma = a.z;
    }
    st = 0.5 * (vec2(sc, tc) / max(ma, 1e-30) + 1.0);
    return face;
}

#endif
