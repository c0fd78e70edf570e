// The forward pass's interface: per-draw push constants and the per-frame uniform block
// (written by the host before each frame; engine::scenes::forward::FrameUniforms).
#ifndef WHITEOUT_FORWARD_GLSL
#define WHITEOUT_FORWARD_GLSL

// Per draw: the model matrix as its three affine rows.
layout(push_constant) uniform Push {
    vec4 model_row[3];
} pc;

const int MAX_LIGHTS = 8;
const float LIGHT_DIRECTIONAL = 0.0;
const float LIGHT_POINT = 1.0;
const float LIGHT_SPOT = 2.0;

struct Light {
    vec4 position;   // xyz: unit vector towards the light (directional) or position; w: kind
    vec4 radiance;   // rgb: colour × intensity (directional: irradiance; point/spot: intensity)
    vec4 axis;       // spot: xyz unit vector from the light along its cone; w: cos(outer)
    vec4 cone;       // spot: x: cos(inner)
};

layout(set = 0, binding = 0) uniform Frame {
    mat4 view_proj;
    vec4 eye;        // xyz: camera position in world space
    vec4 ambient;    // rgb: sky radiance for the hemisphere term; w: light count
    vec4 fog_color;  // rgb: in-scattered radiance; w: density (per metre)
    vec4 fog;        // x: start distance
    Light lights[MAX_LIGHTS];
} frame;

#endif
