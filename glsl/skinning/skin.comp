#version 450
// Linear-blend skinning (glTF 2.0 §3.7.3): each vertex moved by the weighted sum of its four
// joint matrices (joint world × inverse bind). Writes the forward pass's vertex layout
// (position, normal, uv: 8 floats; skinned meshes have no light map, so the uv slot carries
// TEXCOORD_0).
// CPU twin: the tests' node-tree evaluation (engine/tests/support/gltf_tree.rs).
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
layout(std430, set = 0, binding = 2) writeonly buffer Skinned { float f[]; } dst;
layout(push_constant) uniform Push { uint count; } pc;
#ifdef MORPHED
// The morph pass's output for this mesh (forward layout): the bind pose with its morph
// targets blended, which replaces the source's position and normal.
layout(std430, set = 0, binding = 3) readonly buffer Morphed { float f[]; } morphed;
#endif

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    SkinVertex s = src.v[i];
#ifdef MORPHED
    uint mo = 8u * i;
    s.position.xyz = vec3(morphed.f[mo], morphed.f[mo + 1u], morphed.f[mo + 2u]);
    s.normal.xyz = vec3(morphed.f[mo + 3u], morphed.f[mo + 4u], morphed.f[mo + 5u]);
#endif
    mat4 m = s.weights.x * joints.m[s.joints.x] + s.weights.y * joints.m[s.joints.y]
           + s.weights.z * joints.m[s.joints.z] + s.weights.w * joints.m[s.joints.w];
    vec3 p = (m * vec4(s.position.xyz, 1.0)).xyz;
    // The inverse transpose of the blended matrix; a degenerate blend keeps the rest normal.
    mat3 l = mat3(m);
    vec3 n = abs(determinant(l)) > 1e-12 ? transpose(inverse(l)) * s.normal.xyz : s.normal.xyz;
    n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 1.0, 0.0);
    uint o = 8u * i;
    dst.f[o] = p.x; dst.f[o + 1u] = p.y; dst.f[o + 2u] = p.z;
    dst.f[o + 3u] = n.x; dst.f[o + 4u] = n.y; dst.f[o + 5u] = n.z;
    // The uv slot carries TEXCOORD_0 (skinned meshes have no light map): the PRT hero's normal map.
    dst.f[o + 6u] = s.uv.x; dst.f[o + 7u] = s.uv.y;
}
