// Hair card vertices as hair_cards writes them (engine::techniques::particles::hair).
#ifndef HAIR_GLSL
#define HAIR_GLSL
struct HairVertex {
    vec4 position; // xyz: world; w: v along the strand (0 root, 1 tip)
    vec4 tangent;  // xyz: unit strand direction (world); w: u across the card (−1 … 1)
};
#endif
