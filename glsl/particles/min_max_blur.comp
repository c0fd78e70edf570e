#version 450
// min_max_blur: one direction of the separable blur of the min/max target (the talk: "a
// further blur of the depth buffer helps"). Depths (R, G) average over the covered texels of
// the window only (an empty texel's 1.0 is no depth), so a sprite's edge does not fade towards
// the far plane; optical depth (A) is a plain box average. Empty windows stay empty.
// CPU twin: engine::techniques::particles::min_max::blur_f64.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D dst;
layout(push_constant) uniform Push {
    ivec2 direction;
    int radius;
    int size;
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= pc.size || p.y >= pc.size) {
        return;
    }
    vec2 depths = vec2(0.0);
    float covered = 0.0;
    float optical = 0.0;
    for (int k = -pc.radius; k <= pc.radius; ++k) {
        ivec2 q = clamp(p + k * pc.direction, ivec2(0), ivec2(pc.size - 1));
        vec4 t = texelFetch(src, q, 0);
        if (t.r < 1.0) {
            depths += t.rg;
            covered += 1.0;
        }
        optical += t.a;
    }
    float n = float(2 * pc.radius + 1);
    vec2 rg = covered > 0.0 ? depths / covered : vec2(1.0);
    imageStore(dst, p, vec4(rg, 1.0, optical / n));
}
