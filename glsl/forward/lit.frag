#version 450
// A key light, a sky ambient term and Blinn-Phong specular, in linear HDR radiance.
layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 0) out vec4 out_color;

const vec3 LIGHT_DIR = normalize(vec3(0.4, 0.8, 0.45));
const vec3 LIGHT_COLOR = vec3(1.3, 1.25, 1.15);
const vec3 SKY = vec3(0.10, 0.12, 0.16);
const vec3 ALBEDO = vec3(0.72, 0.18, 0.16);
const vec3 EYE = vec3(0.0, 0.8, 3.2);

void main() {
    vec3 n = normalize(world_normal);
    vec3 v = normalize(EYE - world_pos);
    vec3 h = normalize(LIGHT_DIR + v);
    float ndl = max(dot(n, LIGHT_DIR), 0.0);
    float spec = pow(max(dot(n, h), 0.0), 64.0) * ndl;
    float hemi = 0.5 + 0.5 * n.y;
    vec3 radiance = ALBEDO * (LIGHT_COLOR * ndl + SKY * hemi) + LIGHT_COLOR * 0.8 * spec;
    out_color = vec4(radiance, 1.0);
}
