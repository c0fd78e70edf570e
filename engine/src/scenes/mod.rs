//! What scenes draw with. Scene *content* comes from scene files (`crate::scene`); this module
//! holds the passes that draw it.
pub mod forward;
pub mod sky;
pub mod shadow;
pub mod skinning;
pub mod frustum_view;
