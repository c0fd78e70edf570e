// SH rotation of bands 1–3 (Ivanic–Ruedenberg recursion) and the orthonormalisation of a
// linear-blend-skinning matrix, in fp32: the twin of engine/src/sh/rotate/mod.rs, step for step
// (same algorithms, same constants, same term order), checked by engine/tests/sh_rotate.rs.
//
// Conventions (shared/conventions.md): real SH with the Condon–Shortley phase as DirectXSH,
// index i = l(l+1)+m, order = number of bands (≤ 4 here, 16 coefficients). Matrices are GLSL's
// column-major mat3, m[c][r], the same layout as the Rust twin's [[f64; 3]; 3].
//
// Semantics: if g(ω) = f(Rᵀω) (f carried along by R), the coefficients of g are those of f
// rotated by sh_rotation(R). For skinned PRT, rotate a vertex's bind-pose transfer vector by
// orthonormalize_blend(its blended skinning 3×3) (reference/techniques.md §C "SH rotation":
// rebuild from the orthonormalised 3×3 each frame, never compose SH matrices across frames).
#ifndef SH_ROTATE_GLSL
#define SH_ROTATE_GLSL

// rotate.rs: POLAR_ITERATIONS, DEGENERATE_DET, PARALLEL_FRACTION, ZERO_NORM2 (their docs say
// why these values).
#define SH_POLAR_ITERATIONS 6
#define SH_DEGENERATE_DET 1e-4
#define SH_PARALLEL_FRACTION 1e-8
#define SH_ZERO_NORM2 1e-30

float sh_frobenius2(mat3 m) {
    return dot(m[0], m[0]) + dot(m[1], m[1]) + dot(m[2], m[2]);
}

// det M = m₀ · (m₁ × m₂), as the twin computes it (not determinant(), whose order of
// operations is the compiler's).
float sh_det3(mat3 m) {
    return dot(m[0], cross(m[1], m[2]));
}

// One scaled Newton step of the polar iteration, Q ← ½(γQ + γ⁻¹Q⁻ᵀ), with Q⁻ᵀ = cof(Q)/det Q
// (cofactor columns q₁×q₂, q₂×q₀, q₀×q₁) and Higham's γ = (‖Q⁻¹‖_F/‖Q‖_F)^½.
mat3 sh_polar_step(mat3 q) {
    mat3 cof = mat3(cross(q[1], q[2]), cross(q[2], q[0]), cross(q[0], q[1]));
    float d = dot(q[0], cof[0]);
    mat3 inv_t = mat3(cof[0] / d, cof[1] / d, cof[2] / d);
    float gamma = sqrt(sqrt(sh_frobenius2(inv_t) / sh_frobenius2(q)));
    return mat3(0.5 * (gamma * q[0] + inv_t[0] / gamma),
                0.5 * (gamma * q[1] + inv_t[1] / gamma),
                0.5 * (gamma * q[2] + inv_t[2] / gamma));
}

// The index of the largest component; a NaN never wins.
int sh_argmax3(vec3 v) {
    int best = 0;
    for (int k = 1; k < 3; ++k) {
        if (v[k] > v[best] || !(v[best] == v[best])) {
            best = k;
        }
    }
    return best;
}

// A unit vector perpendicular to unit a: a × the axis of a's smallest |component|.
vec3 sh_any_perpendicular(vec3 a) {
    vec3 m = abs(a);
    vec3 e = (m.x <= m.y && m.x <= m.z) ? vec3(1.0, 0.0, 0.0) : (m.y <= m.z ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0));
    vec3 p = cross(a, e);
    return p * (1.0 / sqrt(dot(p, p)));
}

// Gram–Schmidt from the longest column, then the other column with the longer residual,
// completed by a cross product placed so that det = +1. A parallel second column becomes a
// fixed perpendicular; a zero (or NaN) matrix gives the identity.
mat3 sh_gram_schmidt(mat3 m) {
    vec3 len2 = vec3(dot(m[0], m[0]), dot(m[1], m[1]), dot(m[2], m[2]));
    int i = sh_argmax3(len2);
    if (!(len2[i] > SH_ZERO_NORM2)) {
        return mat3(1.0);
    }
    vec3 a = m[i] * (1.0 / sqrt(len2[i]));
    int j0 = (i + 1) % 3;
    int j1 = (i + 2) % 3;
    vec3 r0 = m[j0] - a * dot(a, m[j0]);
    vec3 r1 = m[j1] - a * dot(a, m[j1]);
    bool second = dot(r1, r1) > dot(r0, r0);
    int j = second ? j1 : j0;
    int k = second ? j0 : j1;
    vec3 rj = second ? r1 : r0;
    float rj2 = dot(rj, rj);
    vec3 b = rj2 > SH_PARALLEL_FRACTION * len2[i] ? rj * (1.0 / sqrt(rj2)) : sh_any_perpendicular(a);
    // (i, j, k) cyclic ⇔ j = i + 1 (mod 3): then column k = a × b, otherwise b × a.
    vec3 c = j == (i + 1) % 3 ? cross(a, b) : cross(b, a);
    mat3 q = mat3(1.0);
    q[i] = a;
    q[j] = b;
    q[k] = c;
    return q;
}

// The rotation nearest a blended skinning matrix: the polar factor by SH_POLAR_ITERATIONS
// scaled Newton steps (no early exit, so no data-dependent loop in a vertex shader), or
// Gram–Schmidt when det M ≤ SH_DEGENERATE_DET·(‖M‖_F/√3)³ (singular, reflected or NaN).
// Always a proper rotation.
mat3 orthonormalize_blend(mat3 m) {
    float norm2 = sh_frobenius2(m);
    float scale = sqrt(norm2 / 3.0);
    float threshold = SH_DEGENERATE_DET * scale * scale * scale;
    if (!(norm2 > SH_ZERO_NORM2) || !(sh_det3(m) > threshold)) {
        return sh_gram_schmidt(m);
    }
    mat3 q = m;
    for (int k = 0; k < SH_POLAR_ITERATIONS; ++k) {
        q = sh_polar_step(q);
    }
    return q;
}

// Band l's block of the SH rotation, row-major (2l+1)², rows the output m, columns the input
// m' (both −l..l). Band 0 is 1.
struct ShRotation {
    float b1[9];
    float b2[25];
    float b3[49];
};

float sh_rot_band1_at(float b1[9], int m, int n) {
    return b1[(m + 1) * 3 + n + 1];
}

// Entry (m, n) of band l−1, held in the first (2l−1)² entries of `prev`.
float sh_rot_prev_at(float prev[25], int l, int m, int n) {
    return prev[(m + l - 1) * (2 * l - 1) + n + l - 1];
}

// u, v, w of the recursion for (l, m, n) (Ivanic & Ruedenberg 1996, Table 2, with the 1998
// correction).
vec3 sh_rot_uvw(int l, int m, int n) {
    float d = m == 0 ? 1.0 : 0.0;
    float denom = abs(n) == l ? float(2 * l * (2 * l - 1)) : float((l + n) * (l - n));
    int am = abs(m);
    float u = sqrt(float((l + m) * (l - m)) / denom);
    float v = 0.5 * sqrt((1.0 + d) * float((l + am - 1) * (l + am)) / denom) * (1.0 - 2.0 * d);
    float w = -0.5 * sqrt(float((l - am - 1) * (l - am)) / denom) * (1.0 - d);
    return vec3(u, v, w);
}

// P(i, l, a, b): band 1's row i against band l−1's row a at column b; the edge columns
// b = ±l mix band l−1's edge columns ±(l−1).
float sh_rot_p(int i, int l, int a, int b, float b1[9], float prev[25]) {
    if (b == l) {
        return sh_rot_band1_at(b1, i, 1) * sh_rot_prev_at(prev, l, a, l - 1) - sh_rot_band1_at(b1, i, -1) * sh_rot_prev_at(prev, l, a, 1 - l);
    }
    if (b == -l) {
        return sh_rot_band1_at(b1, i, 1) * sh_rot_prev_at(prev, l, a, 1 - l) + sh_rot_band1_at(b1, i, -1) * sh_rot_prev_at(prev, l, a, l - 1);
    }
    return sh_rot_band1_at(b1, i, 0) * sh_rot_prev_at(prev, l, a, b);
}

// R^l_{m,n} = u·U + v·V + w·W. The u term is skipped when |m| = l and the w term when m = 0
// or |m| ≥ l − 1 (their coefficients are 0 there and their P would index outside band l−1).
float sh_rot_element(int l, int m, int n, float b1[9], float prev[25]) {
    vec3 c = sh_rot_uvw(l, m, n);
    float r = 0.0;
    if (abs(m) < l) {
        r = r + c.x * sh_rot_p(0, l, m, n, b1, prev);
    }
    float big_v;
    if (m == 0) {
        big_v = sh_rot_p(1, l, 1, n, b1, prev) + sh_rot_p(-1, l, -1, n, b1, prev);
    } else if (m > 0) {
        float d = m == 1 ? 1.0 : 0.0;
        big_v = sh_rot_p(1, l, m - 1, n, b1, prev) * sqrt(1.0 + d) - sh_rot_p(-1, l, 1 - m, n, b1, prev) * (1.0 - d);
    } else {
        // google/spherical-harmonics' erratum for m < 0 (see rotate.rs).
        float d = m == -1 ? 1.0 : 0.0;
        big_v = sh_rot_p(1, l, m + 1, n, b1, prev) * (1.0 - d) + sh_rot_p(-1, l, -m - 1, n, b1, prev) * sqrt(1.0 + d);
    }
    r = r + c.y * big_v;
    if (m != 0 && abs(m) < l - 1) {
        float big_w = m > 0 ? sh_rot_p(1, l, m + 1, n, b1, prev) + sh_rot_p(-1, l, -m - 1, n, b1, prev)
                            : sh_rot_p(1, l, m - 1, n, b1, prev) - sh_rot_p(-1, l, 1 - m, n, b1, prev);
        r = r + c.z * big_w;
    }
    return r;
}

// The SH rotation of bands 1..order−1 (order ≤ 4) for the rotation r (orthonormal: pass a
// skinning blend through orthonormalize_blend first). Blocks of bands ≥ order are zero.
ShRotation sh_rotation(mat3 r, int order) {
    ShRotation rot;
    // Band 1: DirectXSH's K·(−y, z, −x) makes entry (m, m') = s_m s_m' R[axis(m)][axis(m')]
    // with axis = (y, z, x), s = (−, +, −); R[row][col] is r[col][row].
    const int axis[3] = int[3](1, 2, 0);
    const float sgn[3] = float[3](-1.0, 1.0, -1.0);
    for (int k = 0; k < 9; ++k) {
        int i = k / 3;
        int j = k % 3;
        rot.b1[k] = sgn[i] * sgn[j] * r[axis[j]][axis[i]];
    }
    float prev[25];
    for (int k = 0; k < 25; ++k) {
        prev[k] = k < 9 ? rot.b1[k] : 0.0;
        rot.b2[k] = 0.0;
    }
    for (int k = 0; k < 49; ++k) {
        rot.b3[k] = 0.0;
    }
    if (order > 2) {
        for (int k = 0; k < 25; ++k) {
            rot.b2[k] = sh_rot_element(2, k / 5 - 2, k % 5 - 2, rot.b1, prev);
        }
    }
    if (order > 3) {
        for (int k = 0; k < 49; ++k) {
            rot.b3[k] = sh_rot_element(3, k / 7 - 3, k % 7 - 3, rot.b1, rot.b2);
        }
    }
    return rot;
}

// Rotates the first order² of `c` (one channel) in place; the rest are left as they are.
void sh_rotation_apply(ShRotation rot, int order, inout float c[16]) {
    float o[16] = c;
    if (order > 1) {
        for (int m = 0; m < 3; ++m) {
            float s = 0.0;
            for (int n = 0; n < 3; ++n) {
                s = s + rot.b1[m * 3 + n] * c[1 + n];
            }
            o[1 + m] = s;
        }
    }
    if (order > 2) {
        for (int m = 0; m < 5; ++m) {
            float s = 0.0;
            for (int n = 0; n < 5; ++n) {
                s = s + rot.b2[m * 5 + n] * c[4 + n];
            }
            o[4 + m] = s;
        }
    }
    if (order > 3) {
        for (int m = 0; m < 7; ++m) {
            float s = 0.0;
            for (int n = 0; n < 7; ++n) {
                s = s + rot.b3[m * 7 + n] * c[9 + n];
            }
            o[9 + m] = s;
        }
    }
    c = o;
}

// The same for RGB coefficients.
void sh_rotation_apply_rgb(ShRotation rot, int order, inout vec3 c[16]) {
    vec3 o[16] = c;
    if (order > 1) {
        for (int m = 0; m < 3; ++m) {
            vec3 s = vec3(0.0);
            for (int n = 0; n < 3; ++n) {
                s = s + rot.b1[m * 3 + n] * c[1 + n];
            }
            o[1 + m] = s;
        }
    }
    if (order > 2) {
        for (int m = 0; m < 5; ++m) {
            vec3 s = vec3(0.0);
            for (int n = 0; n < 5; ++n) {
                s = s + rot.b2[m * 5 + n] * c[4 + n];
            }
            o[4 + m] = s;
        }
    }
    if (order > 3) {
        for (int m = 0; m < 7; ++m) {
            vec3 s = vec3(0.0);
            for (int n = 0; n < 7; ++n) {
                s = s + rot.b3[m * 7 + n] * c[9 + n];
            }
            o[9 + m] = s;
        }
    }
    c = o;
}

// Build and apply in one call: `rotation` must be orthonormal.
void sh_rotate(mat3 rotation, int order, inout float c[16]) {
    sh_rotation_apply(sh_rotation(rotation, order), order, c);
}

void sh_rotate_rgb(mat3 rotation, int order, inout vec3 c[16]) {
    sh_rotation_apply_rgb(sh_rotation(rotation, order), order, c);
}

#endif
