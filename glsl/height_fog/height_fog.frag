#version 450
#extension GL_GOOGLE_include_directive : require
// Exponential height fog (engine::techniques::height_fog) over the resolved scene colour: per
// pixel, for each sample of the MSAA scene depth, the ray from the eye to the surface there
// (sky samples, at depth 1, to the far plane), fogged by height_fog.glsl. Blended as
// dst·T + L_in (rgb: L_in, a: T).
#include "height_fog.glsl"
#include "color.glsl"

layout(std140, set = 0, binding = 0) uniform HeightFog {
    mat4 inv_view_proj;  // clip → world (Vulkan clip: depth 0..1; depth 1.0 is the far plane)
    vec4 eye;            // xyz: camera position
    vec4 medium;         // x: density a, y: height falloff b, z: base height h0, w: start distance s0
    vec4 albedo;         // rgb: fog albedo; w: anisotropy g
    vec4 sun_dir;        // xyz: unit vector towards the sun; w: 1 with a sun, 0 without
    vec4 sun_irradiance; // rgb: E_sun; w: march steps N as a float (0: closed form)
    vec4 ambient;        // rgb: L_amb
} fog;
layout(set = 0, binding = 1) uniform sampler2DMS scene_depth;  // the 4× MSAA scene depth (D32)
layout(location = 0) out vec4 colour;  // rgb: L_in, a: T (blended dst·a + rgb)

// The fogged ray to one depth sample at this pixel's centre, as (L_in, T).
vec4 fog_sample(HeightFogParams f, vec2 ndc, float z) {
    vec4 world = fog.inv_view_proj * vec4(ndc, z, 1.0);
    vec3 eye = fog.eye.xyz;
    // A finite far plane gives w > 0 at every depth in [0, 1]; w ≤ 0 would be a point at or
    // beyond infinity: no surface, so fog the ray along world.xyz to where T has long been 0.
    bool finite = world.w > 0.0;
    vec3 v = finite ? world.xyz / world.w - eye : world.xyz;
    float len2 = dot(v, v);
    // A zero-length ray (the eye on the surface) has no fog, but its direction must stay finite.
    vec3 dir = len2 > 0.0 ? v * inversesqrt(len2) : vec3(0.0, 1.0, 0.0);
    float dist = finite ? sqrt(len2) : 1.0e30;
    return height_fog_pixel(f, eye, dir, dist);
}

void main() {
    HeightFogParams f = HeightFogParams(fog.medium, fog.albedo, fog.sun_dir, fog.sun_irradiance, fog.ambient);
    ivec2 texel = ivec2(gl_FragCoord.xy);
    // gl_FragCoord is the pixel centre: its NDC over the depth's size (Vulkan's y points down
    // in both framebuffer and NDC, with the engine's positive-height viewport).
    vec2 ndc = gl_FragCoord.xy / vec2(textureSize(scene_depth)) * 2.0 - 1.0;
    int samples = textureSamples(scene_depth);
    vec3 in_scatter = vec3(0.0);
    float transmittance = 0.0;
    for (int s = 0; s < samples; ++s) {
        vec4 px = fog_sample(f, ndc, texelFetch(scene_depth, texel, s).r);
        // Clamped per sample, before averaging, like every value headed for the fp16 target.
        in_scatter += hdr_store(px.rgb);
        transmittance += clamp(px.a, 0.0, 1.0);
    }
    // The means: the scene colour was resolved as the mean of its samples, so mean(L_in) is
    // exactly the resolve of per-sample L_in; dst·mean(T) is the resolve of per-sample dst·T
    // where the samples' colours agree (inside a surface) and an approximation on its edges.
    float inv = 1.0 / float(max(samples, 1));
    colour = vec4(in_scatter * inv, transmittance * inv);
}
