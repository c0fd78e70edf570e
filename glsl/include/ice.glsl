// Ice (engine::techniques::ice): the robust slab test and the reflection cone's hit fraction.
// f64 twins: ice::slab::slab_f64, ice::reflection::{cone_ray_f64, hit_fraction_f64}.
#ifndef WHITEOUT_ICE_GLSL
#define WHITEOUT_ICE_GLSL

// The ray o + t·d (t >= 0) against the box [lo, hi]: true and the interval (near, far) when it
// hits. A zero direction component makes that slab (−∞, +∞) when the origin is inside it (a
// face included) and a miss otherwise: no 0·∞ NaN ever forms.
bool ice_slab(vec3 o, vec3 d, vec3 lo, vec3 hi, out vec2 range) {
    float near = 0.0;
    float far = 3.0e38;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (o[a] < lo[a] || o[a] > hi[a]) {
                range = vec2(1.0, 0.0);
                return false;
            }
            continue;
        }
        float t1 = (lo[a] - o[a]) / d[a];
        float t2 = (hi[a] - o[a]) / d[a];
        near = max(near, min(t1, t2));
        far = min(far, max(t1, t2));
    }
    range = vec2(near, far);
    return near <= far;
}

// The hero's oriented box: centre, unit axes as columns, half extents.
bool ice_obb_hit(vec3 o, vec3 d, vec3 centre, mat3 axes, vec3 half_extent) {
    vec2 range;
    mat3 to_box = transpose(axes);
    return ice_slab(to_box * (o - centre), to_box * d, -half_extent, half_extent, range);
}

const float ICE_ETA = 1.31;

// The tangent-space offset at which the eye ray, refracted into the ice, meets the layer
// `thickness` below its surface (to_eye: unit, tangent space, z along the normal). Bounded
// by thickness / sqrt(ICE_ETA² − 1) ≈ 1.18·thickness even at grazing incidence.
vec2 ice_parallax_offset(vec3 to_eye, float thickness) {
    vec2 lateral = to_eye.xy;
    float sin_i = min(length(lateral), 1.0);
    if (!(sin_i > 0.0)) {
        return vec2(0.0);
    }
    float sin_t = sin_i / ICE_ETA;
    float tan_t = sin_t * inversesqrt(1.0 - sin_t * sin_t);
    return -lateral / length(lateral) * (thickness * tan_t);
}

const float ICE_GOLDEN = 2.399963229728653;

vec3 ice_cone_ray(vec3 axis, float cos_half, uint k, uint n) {
    float cos_t = 1.0 - (float(k) + 0.5) / float(n) * (1.0 - cos_half);
    float sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    float phi = ICE_GOLDEN * float(k);
    float s = axis.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + axis.z);
    float b = axis.x * axis.y * a;
    vec3 t = vec3(1.0 + s * axis.x * axis.x * a, s * b, -s * axis.x);
    vec3 bt = vec3(b, s + axis.y * axis.y * a, -axis.y);
    return normalize(t * (sin_t * cos(phi)) + bt * (sin_t * sin(phi)) + axis * cos_t);
}

// The fraction of n cone rays from o around axis that hit the hero's box.
float ice_hit_fraction(vec3 o, vec3 axis, float cos_half, uint n, vec3 centre, mat3 axes, vec3 half_extent) {
    uint hits = 0u;
    for (uint k = 0u; k < n; ++k) {
        hits += ice_obb_hit(o, ice_cone_ray(axis, cos_half, k, n), centre, axes, half_extent) ? 1u : 0u;
    }
    return float(hits) / float(max(n, 1u));
}
#endif
