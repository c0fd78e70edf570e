// The forward pass's interface: per-draw push constants and the scene's light block.
#ifndef WHITEOUT_FORWARD_GLSL
#define WHITEOUT_FORWARD_GLSL

// 128 bytes, the guaranteed push-constant size (lavapipe's maximum): the model matrix is
// sent as its three affine rows.
layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 model_row[3];
    vec4 eye;  // xyz: camera position in world space
} pc;

const int MAX_LIGHTS = 4;

struct DirectionalLight {
    vec4 direction;  // xyz: unit vector towards the light
    vec4 radiance;   // rgb: colour × intensity
};

layout(set = 0, binding = 0) uniform SceneLights {
    DirectionalLight lights[MAX_LIGHTS];
    vec4 ambient;    // rgb: sky radiance for the hemisphere term; w: light count
} scene;

#endif
