#version 450
#extension GL_GOOGLE_include_directive : require
// wrinkle_weight, geometry-shader path (the seed's DX10 cloth): per deformed triangle, its
// area against the bind pose's, emitted as one point per corner onto that vertex's texel of
// the accumulation image, where additive blending sums (r, 1) in primitive order.
#include "wrinkle.glsl"

layout(triangles) in;
layout(points, max_vertices = 3) out;
layout(location = 0) in vec3 v_position[];
layout(location = 1) flat in uint v_index[];
layout(location = 0) out float ratio;

layout(std430, set = 0, binding = 0) readonly buffer Bind { float inv_area[]; } bind_pose;
layout(push_constant) uniform Push { uint width; uint height; } pc;

void main() {
    float r = wrinkle_ratio(v_position[0], v_position[1], v_position[2], bind_pose.inv_area[gl_PrimitiveIDIn]);
    if (r < 0.0) {
        return;
    }
    for (int k = 0; k < 3; ++k) {
        // A corner repeated in the triangle counts once (the compute path's adjacency lists
        // the triangle once per vertex).
        if ((k > 0 && v_index[k] == v_index[0]) || (k > 1 && v_index[k] == v_index[1])) {
            continue;
        }
        vec2 texel = vec2(wrinkle_texel(v_index[k])) + 0.5;
        gl_Position = vec4(texel / vec2(pc.width, pc.height) * 2.0 - 1.0, 0.0, 1.0);
        ratio = r;
        EmitVertex();
        EndPrimitive();
    }
}
