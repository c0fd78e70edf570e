#version 450
// min_max_depth: the sprite's depth offset map is a sphere's, √(1 − r²)·radius in front of and
// behind its centre (the talk's depth offset maps for min Z and max Z, which smooth the camera-
// facing quads' discontinuities). R = front depth and G = 1 − back depth blend with MIN; A, the
// sprite's optical depth (density × chord), blends with ADD: one RGBA16F attachment, separate
// colour and alpha blend ops. CPU twin: engine::techniques::particles::min_max::min_max_f64.
layout(location = 0) in vec2 uv;
layout(location = 1) in float depth;
layout(location = 2) in float radius;
layout(location = 3) in float density;
layout(location = 0) out vec4 out_color;

void main() {
    float r2 = dot(uv, uv);
    if (r2 > 1.0) {
        discard;
    }
    float offset = sqrt(1.0 - r2) * radius;
    out_color = vec4(depth - offset, 1.0 - (depth + offset), 1.0, density * 2.0 * offset);
}
