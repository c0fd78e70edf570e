// The main mountain shader's material: the slope-based snow/rock blend with the seed's vertex
// colour overrides (R bumpy snow, G bumpy rock, B smooth snow).
// f64 twin: engine::techniques::terrain::blend::material_f64 (same order of operations).
#ifndef WHITEOUT_TERRAIN_BLEND_GLSL
#define WHITEOUT_TERRAIN_BLEND_GLSL

// GLSL's smoothstep is undefined for e0 >= e1; this one is a step there.
float terrain_smoothstep(float e0, float e1, float x) {
    if (e1 <= e0) {
        return x < e0 ? 0.0 : 1.0;
    }
    float t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// p: x slope_snow, y slope_rock (n·up), z snow_line, w snow_fade (normalised height).
// Returns (snow, bumpy), both in [0, 1].
vec2 terrain_material(float up, float height, vec3 rgb, vec4 p) {
    vec3 c = clamp(rgb, 0.0, 1.0);
    float snow = terrain_smoothstep(p.y, p.x, up) * terrain_smoothstep(p.z - p.w, p.z + p.w, height);
    float bumpy = 1.0;
    snow += (1.0 - snow) * c.b;
    bumpy *= 1.0 - c.b;
    snow += (1.0 - snow) * c.r;
    bumpy += (1.0 - bumpy) * c.r;
    snow *= 1.0 - c.g;
    bumpy += (1.0 - bumpy) * c.g;
    return vec2(snow, bumpy);
}

#endif
