// Accumulated snow (engine::techniques::snow): how much of a surface it covers.
// f64 twin: engine::techniques::snow::cover_f64 (same order of operations).
#ifndef WHITEOUT_SNOW_GLSL
#define WHITEOUT_SNOW_GLSL
const float SNOW_SLIDE = 0.64;
const float SNOW_REST = 0.82;
const vec3 SNOW_ALBEDO = vec3(0.86, 0.88, 0.92);

// up: n·up of the shading normal; amount: frame.fog.y. In [0, 1]; 0 on vertical faces.
float snow_cover(float up, float amount) {
    if (!(up > 0.0) || !(amount > 0.0)) {
        return 0.0;
    }
    float t = clamp((up - SNOW_SLIDE) / (SNOW_REST - SNOW_SLIDE), 0.0, 1.0);
    float hold = t * t * (3.0 - 2.0 * t);
    return min(2.0 * min(amount, 1.0) * up, 1.0) * hold;
}
#endif
