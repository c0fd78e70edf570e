#version 450
#extension GL_GOOGLE_include_directive : require
// Test-only: runs sh_rotate.glsl and sh_aperture.glsl on records from a storage buffer, for
// engine/tests/sh_rotate.rs to compare with the f64 twins (engine::sh::rotate, ::aperture).
// Per record: orthonormalise a blended 3×3, rotate 16 coefficients by it (one channel and
// RGB, `order` bands), and evaluate the visibility cone, its specular occlusion and one cap–cap
// intersection.
#include "sh_rotate.glsl"
#include "sh_aperture.glsl"

layout(local_size_x = 64) in;

struct Record {
    vec4 blend[3];    // columns of the blended matrix (xyz)
    vec4 rgb[16];     // coefficients (xyz); the single-channel path rotates .x
    vec4 vis;         // visibility SH bands 0–1
    vec4 normal;      // xyz
    vec4 reflection;  // xyz: reflection direction, w: cos of the lobe's half-angle
    vec4 caps_ab;     // (sin, cos) of α/2, then of β/2
    vec4 caps_g;      // (sin, cos) of γ/2
    uvec4 misc;       // x: order
};

struct Result {
    vec4 rotation[3]; // orthonormalize_blend(blend), columns
    vec4 rgb[16];     // sh_rotation_apply_rgb
    float c[16];      // sh_rotation_apply on .x
    vec4 cone;        // bent normal, cos α
    vec4 occlusion;   // x: specular occlusion, y: cap intersection (caps_ab, caps_g)
};

layout(std430, set = 0, binding = 0) readonly buffer Records { Record r[]; } records;
layout(std430, set = 0, binding = 1) writeonly buffer Results { Result r[]; } results;
layout(push_constant) uniform Push { uint count; } pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Record rec = records.r[i];
    int order = int(rec.misc.x);
    mat3 q = orthonormalize_blend(mat3(rec.blend[0].xyz, rec.blend[1].xyz, rec.blend[2].xyz));
    ShRotation rot = sh_rotation(q, order);
    float c[16];
    vec3 rgb[16];
    for (int k = 0; k < 16; ++k) {
        c[k] = rec.rgb[k].x;
        rgb[k] = rec.rgb[k].xyz;
    }
    sh_rotation_apply(rot, order, c);
    sh_rotation_apply_rgb(rot, order, rgb);
    VisibilityCone cone = visibility_cone(rec.vis, rec.normal.xyz);
    float so = specular_occlusion(cone, rec.reflection.xyz, rec.reflection.w);
    float overlap = sh_cap_intersection(rec.caps_ab.xy, rec.caps_ab.zw, rec.caps_g.xy);

    for (int k = 0; k < 3; ++k) {
        results.r[i].rotation[k] = vec4(q[k], 0.0);
    }
    for (int k = 0; k < 16; ++k) {
        results.r[i].rgb[k] = vec4(rgb[k], 0.0);
        results.r[i].c[k] = c[k];
    }
    results.r[i].cone = vec4(cone.bent_normal, cone.cos_alpha);
    results.r[i].occlusion = vec4(so, overlap, 0.0, 0.0);
}
