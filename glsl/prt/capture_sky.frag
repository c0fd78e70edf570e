#version 450
#extension GL_GOOGLE_include_directive : require
// cube_capture's sky: the equirectangular sky (its sun painted down: sh_reduce adds the sun back
// analytically) seen along each atlas texel's direction. Direction → (u, v) as conventions.md.
#include "color.glsl"
#include "cube.glsl"

layout(location = 0) out vec4 out_color;
layout(set = 0, binding = 0) uniform sampler2D sky;
layout(push_constant) uniform Push {
    vec4 scale;  // rgb: sky intensity
    uint face;
    uint size;   // texels per face edge
} pc;

const float PI = 3.14159265358979;

void main() {
    vec2 st = vec2(gl_FragCoord.x - float(pc.face * pc.size), gl_FragCoord.y) / float(pc.size);
    vec3 d = cube_face_direction(pc.face, 2.0 * st - 1.0);
    vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI), acos(clamp(d.y, -1.0, 1.0)) / PI);
    out_color = vec4(hdr_store(texture(sky, uv).rgb * pc.scale.rgb), 1.0);
}
