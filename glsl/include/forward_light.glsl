// The forward pass's lighting, shared by forward/lit.frag and prt/prt_lit.frag: the light map
// binding, the shadow map's PCF, the BRDF and the lights' incoming irradiance. Include after
// `world_pos` is declared.
#ifndef WHITEOUT_FORWARD_LIGHT_GLSL
#define WHITEOUT_FORWARD_LIGHT_GLSL
// The mesh's baked irradiance on its second UV set (a black texel when it has none).
layout(set = 0, binding = 2) uniform sampler2D lightmap;

#ifdef SHADOW
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map;

// The facet's unit normal from the screen-space derivatives of the world position: the depth
// map holds facets, so the offset that keeps a receiver off its own depth follows the facet,
// not the interpolated normal. Call in uniform control flow (derivatives); 0 where degenerate.
vec3 facet_normal(vec3 world) {
    vec3 n = cross(dFdx(world), dFdy(world));
    float len2 = dot(n, n);
    return len2 > 0.0 ? n * inversesqrt(len2) : vec3(0.0);
}

// Percentage-closer filtering over (2r+1)² taps of a linear comparison sampler: the fraction
// of the neighbourhood the shadow light sees. Outside the map the light is unshadowed.
//
// Normal-offset shadows: a flat receiver compared against its own depth map must stay lit.
// A tap reads the map up to (r+1)·√2 texels (PCF radius plus the comparison's bilinear
// footprint) from the receiver, across the receiver's plane; there the plane is nearer the
// light by up to that distance times cot θ (θ: the light's elevation over the facet). Moving
// the lookup point off the facet by δ along its normal n (towards the light l) moves it δ / sin θ
// nearer the light along the ray, so δ = (r+1)·√2·T·cos θ suffices, T being one texel's world
// width at the receiver; a quarter texel more covers rounding at normal incidence. The offset
// does not move a receiver out of another object's shadow by more than δ, which is what keeps
// peter-panning to a texel's order. `frame.shadow.w` is T at clip w = 1 times the scene's scale.
float visibility(vec3 world, vec3 n, vec3 l) {
    float cos_nl = dot(n, l);
    n = cos_nl < 0.0 ? -n : n;
    float cos_theta = sqrt(max(1.0 - cos_nl * cos_nl, 0.0));
    vec4 clip = frame.shadow_view_proj * vec4(world, 1.0);
#ifdef PCF_RADIUS
    int r = PCF_RADIUS;  // a cheaper permutation's fixed kernel
#else
    int r = int(frame.shadow.y);
#endif
    float texel = frame.shadow.w * max(clip.w, 0.0);
    vec4 sc = shadow_coord(world + n * texel * ((float(r) + 1.0) * 1.41421356 * cos_theta + 0.25));
    if (sc.w == 0.0) {
        return 1.0;
    }
    float sum = 0.0;
    for (int y = -r; y <= r; ++y) {
        for (int x = -r; x <= r; ++x) {
            sum += texture(shadow_map, vec3(sc.xy + vec2(x, y) * frame.shadow.x, sc.z));
        }
    }
    return sum / float((2 * r + 1) * (2 * r + 1));
}
#endif

const float PI = 3.14159265358979;
// Dielectric reflectance at normal incidence.
const vec3 F0 = vec3(0.04);

// GGX specular (Smith-Schlick visibility, Schlick's Fresnel) and Lambert diffuse for a
// metallic-roughness material, times cos θ_l, for unit n, l, v: what an irradiance E at normal
// incidence turns into. Metals take their base colour as F0 and lose their diffuse term
// (glTF 2.0 Appendix B).
vec3 brdf_metal_cos(vec3 n, vec3 l, vec3 v, vec3 base, float metallic, float roughness) {
    float ndl = max(dot(n, l), 0.0);
    float ndv = max(dot(n, v), 1e-4);
    if (ndl <= 0.0) {
        return vec3(0.0);
    }
    // l = -v has no half vector; n stands in (the term is then 0 anyway through ndl).
    vec3 lv = l + v;
    vec3 h = dot(lv, lv) > 1e-12 ? normalize(lv) : n;
    float a = max(roughness * roughness, 1e-3);
    float a2 = a * a;
    float ndh = max(dot(n, h), 0.0);
    float denom = ndh * ndh * (a2 - 1.0) + 1.0;
    float d = a2 / (PI * denom * denom);
    float k = 0.5 * a;
    float g = (ndl / (ndl * (1.0 - k) + k)) * (ndv / (ndv * (1.0 - k) + k));
    vec3 f0 = mix(F0, base, metallic);
    vec3 f = f0 + (1.0 - f0) * pow(1.0 - max(dot(v, h), 0.0), 5.0);
    vec3 specular = d * g * f / (4.0 * ndl * ndv);
    return (base * (1.0 - metallic) / PI * (1.0 - f) + specular) * ndl;
}

// The dielectric case (F0 = 0.04): Lambert diffuse plus GGX specular.
vec3 brdf_cos(vec3 n, vec3 l, vec3 v, vec3 albedo, float roughness) {
    return brdf_metal_cos(n, l, v, albedo, 0.0, roughness);
}

// Irradiance at normal incidence from light i, and the unit vector towards it.
vec3 incoming(int i, out vec3 l) {
    Light light = frame.lights[i];
    if (light.position.w == LIGHT_DIRECTIONAL) {
        l = light.position.xyz;
        return light.radiance.rgb;
    }
    vec3 to_light = light.position.xyz - world_pos;
    float d2 = max(dot(to_light, to_light), 1e-8);
    l = to_light * inversesqrt(d2);
    vec3 e = light.radiance.rgb / d2;  // inverse-square falloff
    if (light.position.w == LIGHT_SPOT) {
        e *= smoothstep(light.axis.w, light.cone.x, dot(-l, light.axis.xyz));
    }
    return e;
}

#endif
