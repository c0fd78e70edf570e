// The forward pass's interface: per-draw push constants and the per-frame uniform block
// (written by the host before each frame; engine::scenes::forward::FrameUniforms).
#ifndef WHITEOUT_FORWARD_GLSL
#define WHITEOUT_FORWARD_GLSL

// Per draw: the model matrix as its three affine rows, whether it has a light map (x), and
// its material (rgb: albedo, a: roughness). A shader with its own push block defines
// NO_FORWARD_PUSH first.
#ifndef NO_FORWARD_PUSH
layout(push_constant) uniform Push {
    vec4 model_row[3];
    vec4 lightmap;
    vec4 material;
    vec4 emission;
} pc;
#endif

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
    vec4 fog;        // x: start distance; y: accumulated snow amount (techniques::snow), 0..1
    mat4 shadow_view_proj;  // world → the shadow light's depth-map clip space
    vec4 shadow;     // x: 1 / map size; y: PCF radius in texels; z: index of the shadowed light, or -1;
                     // w: a texel's world width at clip w = 1, times the normal-offset scale
    Light lights[MAX_LIGHTS];
} frame;

// World position → shadow-map (u, v, depth); outside the map's frustum w is 0.
vec4 shadow_coord(vec3 world) {
    vec4 c = frame.shadow_view_proj * vec4(world, 1.0);
    vec3 ndc = c.xyz / c.w;
    bool inside = c.w > 0.0 && all(lessThanEqual(abs(ndc.xy), vec2(1.0))) && ndc.z >= 0.0 && ndc.z <= 1.0;
    return vec4(ndc.xy * 0.5 + 0.5, ndc.z, inside ? 1.0 : 0.0);
}

#endif
