//! Procedural mountains (the seed's environments: expansive, seen from far, from a noise-based
//! height map): the height map (`height`), the chunked mesh with distance-based levels of
//! detail and stitched seams (`mesh`), and the slope-based snow/rock blend with the seed's
//! vertex-colour overrides (`blend`, whose f64 twin the terrain shader follows).
//!
//! Not drawn yet: the `terrain` / `terrain_background` passes, the `[terrain]` scene block and
//! the shaders are the next step (see the README's "Not yet").
pub mod blend;
pub mod height;
pub mod mesh;
