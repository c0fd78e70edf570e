#version 450
// Sparse morph-target blending (glTF 2.0 §3.7.2.2): position, normal and tangent of each
// vertex plus the weighted sum of the active targets' deltas; normals and tangents are
// renormalised. One workgroup per block of 64 vertices; the host lists, per block, the chunks
// (one target's deltas in the block) whose |weight| is above the skip threshold, so a target
// with weight 0 costs nothing. A lane finds its delta in a chunk from the chunk's lane mask.
// Writes the forward pass's vertex layout (position, normal, light-map uv) for every vertex,
// then the tangents after them in the same buffer (the draws bind its first part).
// CPU twin: engine::techniques::morph::twin::blend_f64.
layout(local_size_x = 64) in;

struct Chunk {
    uint target_index;
    uint block;
    uvec2 mask;
    uint offset;
    uint pad0, pad1, pad2;
};
struct Delta {
    vec4 p;
    vec4 n;
    vec4 t;
};

layout(std430, set = 0, binding = 0) readonly buffer Base { float f[]; } base;
layout(std430, set = 0, binding = 1) readonly buffer BaseTangents { vec4 t[]; } base_tangents;
layout(std430, set = 0, binding = 2) readonly buffer Chunks { Chunk c[]; } chunks;
layout(std430, set = 0, binding = 3) readonly buffer Deltas { Delta d[]; } deltas;
layout(std430, set = 0, binding = 4) readonly buffer Active { uint w[]; } active_list;
layout(std430, set = 0, binding = 5) writeonly buffer Out { float f[]; } dst;
// [0]: chunks visited this frame (the work done), summed over blocks.
layout(std430, set = 0, binding = 6) buffer Visits { uint chunks; } visits;
layout(push_constant) uniform Push { uint vertex_count; } pc;

vec3 unit_or(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 0.0 && !isinf(l2) ? v * inversesqrt(l2) : fallback;
}

void main() {
    uint block = gl_WorkGroupID.x;
    uint lane = gl_LocalInvocationID.x;
    uint start = active_list.w[2u * block];
    uint count = active_list.w[2u * block + 1u];
    if (lane == 0u && count > 0u) {
        atomicAdd(visits.chunks, count);
    }
    uint v = block * 64u + lane;
    if (v >= pc.vertex_count) {
        return;
    }
    vec3 dp = vec3(0.0), dn = vec3(0.0), dt = vec3(0.0);
    uint word = lane >> 5u;
    uint bit = lane & 31u;
    for (uint e = 0u; e < count; ++e) {
        uint c = active_list.w[start + 2u * e];
        float weight = uintBitsToFloat(active_list.w[start + 2u * e + 1u]);
        uvec2 mask = chunks.c[c].mask;
        uint m = word == 0u ? mask.x : mask.y;
        if (((m >> bit) & 1u) == 0u) {
            continue;
        }
        uint below = bitCount(m & ((1u << bit) - 1u)) + (word == 1u ? bitCount(mask.x) : 0u);
        Delta d = deltas.d[chunks.c[c].offset + below];
        dp += weight * d.p.xyz;
        dn += weight * d.n.xyz;
        dt += weight * d.t.xyz;
    }
    uint o = 8u * v;
    vec3 p = vec3(base.f[o], base.f[o + 1u], base.f[o + 2u]) + dp;
    vec3 n0 = vec3(base.f[o + 3u], base.f[o + 4u], base.f[o + 5u]);
    vec3 n = unit_or(n0 + dn, n0);
    vec4 t0 = base_tangents.t[v];
    vec3 t = unit_or(t0.xyz + dt, t0.xyz);
    dst.f[o] = p.x; dst.f[o + 1u] = p.y; dst.f[o + 2u] = p.z;
    dst.f[o + 3u] = n.x; dst.f[o + 4u] = n.y; dst.f[o + 5u] = n.z;
    dst.f[o + 6u] = base.f[o + 6u]; dst.f[o + 7u] = base.f[o + 7u];
    uint ot = 8u * pc.vertex_count + 4u * v;
    dst.f[ot] = t.x; dst.f[ot + 1u] = t.y; dst.f[ot + 2u] = t.z; dst.f[ot + 3u] = t0.w;
}
