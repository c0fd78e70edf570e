#version 450
#extension GL_GOOGLE_include_directive : require
#include "color.glsl"
layout(location = 0) out vec4 out_color;
layout(push_constant) uniform Push {
    vec4 centre;
    vec4 radiance;
    uint face;
} pc;
void main() {
    out_color = vec4(hdr_store(pc.radiance.rgb), 1.0);
}
