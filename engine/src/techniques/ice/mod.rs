//! Ice (the seed): Ruby's reflection in the ice is ray-traced against her bounding box — N rays
//! (default 12) in a cone around the reflection vector, her colour lerped in by the fraction
//! that hit (`reflection`, over the robust slab test in `slab`); refraction offsets the lookup
//! of a copy of the scene colour by the refracted direction; a multi-layer material shades the
//! rock under the ice at the refracted (u′, v′).
//!
//! Not drawn yet: the `scene_copy` and `ice` passes, the ice geometry, the `[ice]` block and the
//! scene are the next step (README "Not yet"). What is here runs on the GPU in the test
//! shaders `glsl/debug/ice_slab.comp` and `ice_cone.comp`, through `glsl/include/ice.glsl`.
pub mod reflection;
pub mod refraction;
pub mod slab;
