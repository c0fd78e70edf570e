// glTF metallic-roughness materials (engine::geometry::textured): the material block, its
// five textures (base colour and emissive sRGB, decoded by the hardware; the others linear),
// and KHR_texture_transform per slot.
#ifndef WHITEOUT_MATERIAL_GLSL
#define WHITEOUT_MATERIAL_GLSL

layout(set = 0, binding = 6) uniform Material {
    vec4 base_color;
    vec4 factors;     // metallic, roughness, normal scale, occlusion strength
    vec4 emissive;    // rgb: factor; w: alpha cutoff (0: opaque)
    vec4 uv_set[2];   // per slot: 0 → TEXCOORD_0, 1 → TEXCOORD_1 (base, mr, normal, occlusion; emissive)
    vec4 transform[10];  // per slot: (a b tx), (c d ty)
} material;

layout(set = 0, binding = 7) uniform sampler2D base_color_map;
layout(set = 0, binding = 8) uniform sampler2D metallic_roughness_map;
layout(set = 0, binding = 9) uniform sampler2D normal_map;
layout(set = 0, binding = 10) uniform sampler2D occlusion_map;
layout(set = 0, binding = 11) uniform sampler2D emissive_map;

// Slot k's coordinates: its UV set through its transform.
vec2 material_uv(int k, vec2 uv0, vec2 uv1) {
    vec2 uv = material.uv_set[k / 4][k % 4] > 0.5 ? uv1 : uv0;
    vec4 r0 = material.transform[2 * k];
    vec4 r1 = material.transform[2 * k + 1];
    return vec2(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

#endif
