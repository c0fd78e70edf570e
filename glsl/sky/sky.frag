#version 450
#extension GL_GOOGLE_include_directive : require
// The HDR sky (equirectangular, sun painted out) seen along each pixel's view ray.
// Direction → (u, v) follows conventions.md.
#include "color.glsl"

layout(location = 0) in vec3 ray;
layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 1) uniform sampler2D sky;
layout(push_constant) uniform SkyPush {
    vec4 scale;  // rgb: intensity
} sp;

const float PI = 3.14159265358979;

void main() {
    vec3 d = normalize(ray);
    vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI), acos(clamp(d.y, -1.0, 1.0)) / PI);
    out_color = vec4(hdr_store(texture(sky, uv).rgb * sp.scale.rgb), 1.0);
}
