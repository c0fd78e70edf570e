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
    mat3 r = inst * skin;
    int order = int(pc.order);
    uint k = pc.order * pc.order;
    uint base = i * (k + 4u);
    float t[16];
    for (uint c = 0u; c < 16u; ++c) {
        t[c] = c < k ? baked.f[base + c] : 0.0;
    }
    sh_rotate(r, order, t);
    float v[16];
    for (uint c = 0u; c < 16u; ++c) {
        v[c] = c < 4u ? baked.f[base + k + c] : 0.0;
    }
    sh_rotate(r, 2, v);
    uint o = 20u * i;
    for (uint c = 0u; c < 16u; ++c) {
        world.f[o + c] = c < k ? t[c] * pc.window[sh_band(c)] : 0.0;
    }
    for (uint c = 0u; c < 4u; ++c) {
        world.f[o + 16u + c] = v[c];
    }
}
