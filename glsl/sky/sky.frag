#version 450
#extension GL_GOOGLE_include_directive : require
// The HDR sky (equirectangular, sun painted out) seen along each pixel's view ray.
// Direction → (u, v) follows conventions.md.
#include "color.glsl"

layout(location = 0) in vec2 ndc;
layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 0) uniform sampler2D sky;
layout(push_constant) uniform Push {
    mat4 inv_view_proj;
    vec4 scale;  // rgb: intensity
} pc;

const float PI = 3.14159265358979;

void main() {
    vec4 near = pc.inv_view_proj * vec4(ndc, 0.0, 1.0);
    vec4 far = pc.inv_view_proj * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(far.xyz / far.w - near.xyz / near.w);
    vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI), acos(clamp(d.y, -1.0, 1.0)) / PI);
    out_color = vec4(sanitize(texture(sky, uv).rgb) * pc.scale.rgb, 1.0);
}
