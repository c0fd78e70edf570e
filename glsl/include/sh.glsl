// Real spherical harmonics to l = 3, as engine::sh::basis (DirectXSH's sh_eval_basis_3, with the
// Condon–Shortley phase; index i = l(l+1)+m; polar axis z). shared/conventions.md.
#ifndef SH_GLSL
#define SH_GLSL

#define SH_MAX_COEFFS 16

void sh_eval_basis(vec3 d, out float y[SH_MAX_COEFFS]) {
    float x = d.x, yy = d.y, z = d.z;
    y[0] = 0.282094791773878143;
    y[1] = -0.488602511902919922 * yy;
    y[2] = 0.488602511902919922 * z;
    y[3] = -0.488602511902919922 * x;
    y[4] = 1.09254843059207907 * x * yy;
    y[5] = -1.09254843059207907 * yy * z;
    y[6] = 0.315391565252520006 * (3.0 * z * z - 1.0);
    y[7] = -1.09254843059207907 * x * z;
    y[8] = 0.546274215296039535 * (x * x - yy * yy);
    y[9] = -0.59004358992664351 * yy * (3.0 * x * x - yy * yy);
    y[10] = 2.89061144264055406 * x * yy * z;
    y[11] = -0.457045799464465736 * yy * (5.0 * z * z - 1.0);
    y[12] = 0.373176332590115391 * z * (5.0 * z * z - 3.0);
    y[13] = -0.457045799464465736 * x * (5.0 * z * z - 1.0);
    y[14] = 1.44530572132027703 * z * (x * x - yy * yy);
    y[15] = -0.59004358992664351 * x * (x * x - 3.0 * yy * yy);
}

// The band of coefficient i.
uint sh_band(uint i) {
    return i < 1u ? 0u : (i < 4u ? 1u : (i < 9u ? 2u : 3u));
}

// ∫_{cosα}^{1} P_l(t) dt for l ≤ 3 in e = 1 − cosα (engine::sh::light::legendre_cap_integral):
// a small disk's cosα would cancel in fp32, e does not.
float sh_cap_integral(uint l, float e) {
    float x = 1.0 - e;
    float s = e * (2.0 - e);
    if (l == 0u) return e;
    if (l == 1u) return 0.5 * s;
    if (l == 2u) return 0.5 * x * s;
    return (5.0 * x * x - 1.0) * s / 8.0;
}

// Coefficient i of a disk of uniform radiance 1 about `dir` with e = 1 − cos(half-angle)
// (engine::sh::light::cone_light): 2π·∫P_l·Y_i(dir).
float sh_cone_light(uint i, vec3 dir, float e) {
    float y[SH_MAX_COEFFS];
    sh_eval_basis(dir, y);
    return 6.28318530717958648 * sh_cap_integral(sh_band(i), e) * y[i];
}

#endif
