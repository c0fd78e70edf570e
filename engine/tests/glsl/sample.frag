#version 450
// Copies the sampled input texel for texel, times two.
layout(set = 0, binding = 0) uniform sampler2D src;
layout(location = 0) out vec4 color;
void main() {
    color = 2.0 * texelFetch(src, ivec2(gl_FragCoord.xy), 0);
}
