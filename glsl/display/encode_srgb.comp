#version 450
#extension GL_GOOGLE_include_directive : require
// Display encode: linear HDR → clamped, sRGB-encoded 8-bit. NaN is written as 0.
// CPU twin: engine::display::encode_srgb_f64.
#include "color.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D hdr;
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D ldr;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(ldr);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec3 c = sanitize(texelFetch(hdr, p, 0).rgb);
    imageStore(ldr, p, vec4(srgb_encode(c), 1.0));
}
