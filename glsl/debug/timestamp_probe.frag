#version 450
#extension GL_GOOGLE_include_directive : require
// A fixed amount of arithmetic per fragment, added into the target: each covering instance
// costs the same, so twice the instances is twice the work (timestamp_check.rs). The loop's
// bound is a constant (no uniform steers control flow).
#include "timestamp_probe.glsl"
layout(location = 0) flat in uint instance;
layout(location = 0) out vec4 colour;

void main() {
    colour = vec4(probe_work(gl_FragCoord.x + 0.37 * gl_FragCoord.y + float(instance)) * 1e-6);
}
