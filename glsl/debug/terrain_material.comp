#version 450
#extension GL_GOOGLE_include_directive : require
// Evaluates terrain_material (the terrain shader's blend) at sample points, for the test that
// holds it to its f64 twin (engine/tests/terrain.rs).
#include "terrain_blend.glsl"
layout(local_size_x = 64) in;

struct Sample {
    vec4 a;  // up, height, r, g
    vec4 b;  // b, -, -, -
};
layout(std430, set = 0, binding = 0) readonly buffer In { Sample samples[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { vec2 material[]; };
layout(push_constant) uniform Push {
    vec4 params;
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Sample s = samples[i];
    material[i] = terrain_material(s.a.x, s.a.y, vec3(s.a.z, s.a.w, s.b.x), pc.params);
}
