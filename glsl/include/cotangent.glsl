// Normal mapping without tangents (a cotangent frame, after Schüler 2013): the frame at a
// pixel from the screen derivatives of its world position p and texture coordinates uv, used
// where skinning moves no tangents (the garment, the PRT hero). Call in uniform control flow.
#ifndef WHITEOUT_COTANGENT_GLSL
#define WHITEOUT_COTANGENT_GLSL

// The tangent-space normal tn (unit, +z out) in world space around the unit normal n, or n
// where the frame is degenerate (no UV change across the pixel).
vec3 cotangent_normal(vec3 n, vec3 p, vec2 uv, vec3 tn) {
    vec3 dp1 = dFdx(p), dp2 = dFdy(p);
    vec2 duv1 = dFdx(uv), duv2 = dFdy(uv);
    vec3 dp2perp = cross(dp2, n), dp1perp = cross(n, dp1);
    vec3 t = dp2perp * duv1.x + dp1perp * duv2.x;
    vec3 b = dp2perp * duv1.y + dp1perp * duv2.y;
    float m = max(dot(t, t), dot(b, b));
    if (!(m > 1e-30) || isinf(m)) {
        return n;
    }
    float s = inversesqrt(m);
    vec3 w = t * s * tn.x + b * s * tn.y + n * tn.z;
    return dot(w, w) > 0.0 ? normalize(w) : n;
}

#endif
