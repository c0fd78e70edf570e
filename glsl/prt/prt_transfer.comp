#version 450
#extension GL_GOOGLE_include_directive : require
// prt_transfer: each hero vertex's baked transfer vector and visibility bands, rotated from the
// bake's (bind-pose, object) frame into world space, and windowed. The rotation is rebuilt
// every frame from this frame's matrices, never composed across frames (techniques.md §C):
// the vertex's blended bone matrices (linear-blend skinning is not a rotation: orthonormalised
// first, sh_rotate.glsl) followed by the instance's rotation. Band 0 is rotation-invariant.
// CPU twin: engine::techniques::prt::transfer::world_transfer_f64.
#include "sh.glsl"
#include "sh_rotate.glsl"
layout(local_size_x = 64) in;

struct SkinVertex {
    vec4 position;
    vec4 normal;
    uvec4 joints;
    vec4 weights;
    vec4 uv;  // TEXCOORD_0 in xy
};

layout(std430, set = 0, binding = 0) readonly buffer Source { SkinVertex v[]; } src;
layout(std430, set = 0, binding = 1) readonly buffer Joints { mat4 m[]; } joints;
// Per vertex: order² transfer floats, then 4 visibility floats (bands 0–1), packed.
layout(std430, set = 0, binding = 2) readonly buffer Baked { float f[]; } baked;
// Per vertex, 20 floats: 16 world transfer (zero-padded) and 4 world visibility.
layout(std430, set = 0, binding = 3) writeonly buffer World { float f[]; } world;

layout(push_constant) uniform Push {
    vec4 instance_rows[3]; // the instance's rotation (orthonormal), as rows
    vec4 window;           // per-band ringing-window factors, bands 0..3
    uint count;
    uint order;
    uint skinned;          // 1: blend the vertex's bones; 0: the bake's frame is the object's
} pc;

// Band 1's block of the rotation r, as sh_rotation builds it.
void band1(mat3 r, out float b1[9]) {
    const int axis[3] = int[3](1, 2, 0);
    const float sgn[3] = float[3](-1.0, 1.0, -1.0);
    for (int k = 0; k < 9; ++k) {
        b1[k] = sgn[k / 3] * sgn[k % 3] * r[axis[k % 3]][axis[k / 3]];
    }
}

// Writes vertex i's 20 world floats: sh_rotate(r, order, t) windowed, and sh_rotate(r, 2, v).
// The same entries and the same sums, term for term, as sh_rotate.glsl's build-then-apply
// (on llvmpipe the floats agree bit for bit in some cases, not all: docs/radeon.md), but
// streamed so that few values are live at once (docs/radeon.md,
// "Occupancy floor": 120 VGPRs before): each band's block is built from the band below and
// applied at once, band 3 a row at a time without storing its 49 entries, and every
// coefficient is written as soon as it is final.
void rotate_and_write(mat3 r, uint base, uint k, uint o) {
    int order = int(pc.order);
    float b1[9];
    band1(r, b1);
    world.f[o] = baked.f[base] * pc.window[0];
    world.f[o + 16u] = baked.f[base + k];
    for (int m = 0; m < 3; ++m) {
        float s = 0.0;
        float sv = 0.0;
        for (int n = 0; n < 3; ++n) {
            s = s + b1[m * 3 + n] * (1u + uint(n) < k ? baked.f[base + 1u + uint(n)] : 0.0);
            sv = sv + b1[m * 3 + n] * baked.f[base + k + 1u + uint(n)];
        }
        world.f[o + 1u + uint(m)] = 1u + uint(m) < k ? (order > 1 ? s : baked.f[base + 1u + uint(m)]) * pc.window[1] : 0.0;
        world.f[o + 17u + uint(m)] = sv;
    }
    if (order <= 2) {
        for (uint c = 4u; c < 16u; ++c) {
            world.f[o + c] = 0.0;
        }
        return;
    }
    float prev[25];
    for (int q = 0; q < 25; ++q) {
        prev[q] = q < 9 ? b1[q] : 0.0;
    }
    float b2[25];
    for (int q = 0; q < 25; ++q) {
        b2[q] = sh_rot_element(2, q / 5 - 2, q % 5 - 2, b1, prev);
    }
    for (int m = 0; m < 5; ++m) {
        float s = 0.0;
        for (int n = 0; n < 5; ++n) {
            s = s + b2[m * 5 + n] * baked.f[base + 4u + uint(n)];
        }
        world.f[o + 4u + uint(m)] = s * pc.window[2];
    }
    if (order <= 3) {
        for (uint c = 9u; c < 16u; ++c) {
            world.f[o + c] = 0.0;
        }
        return;
    }
    for (int m = 0; m < 7; ++m) {
        float s = 0.0;
        for (int n = 0; n < 7; ++n) {
            s = s + sh_rot_element(3, m - 3, n - 3, b1, b2) * baked.f[base + 9u + uint(n)];
        }
        world.f[o + 9u + uint(m)] = s * pc.window[3];
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    mat3 skin = mat3(1.0);
    if (pc.skinned == 1u) {
        SkinVertex s = src.v[i];
        mat4 m = s.weights.x * joints.m[s.joints.x] + s.weights.y * joints.m[s.joints.y]
               + s.weights.z * joints.m[s.joints.z] + s.weights.w * joints.m[s.joints.w];
        skin = orthonormalize_blend(mat3(m));
    }
    mat3 inst = transpose(mat3(pc.instance_rows[0].xyz, pc.instance_rows[1].xyz, pc.instance_rows[2].xyz));
    uint k = pc.order * pc.order;
    rotate_and_write(inst * skin, i * (k + 4u), k, 20u * i);
}
