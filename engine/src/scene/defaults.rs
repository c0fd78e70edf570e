//! What the scene parser takes where a scene leaves a knob out, in one place: the parser's
//! serde defaults read these, and `whiteout bench` marks each knob's default with them.
//! Knobs whose default is an enum's or a struct's `Default` (the histogram path, the ringing
//! window, the shadow lookup, texture filtering, …) are not repeated here.

/// `[prt] order`: SH bands.
pub const PRT_ORDER: usize = 3;
/// `[prt] face_size`: the cube capture's face, in texels (the seed's 64).
pub const PRT_FACE_SIZE: u32 = 64;
/// `[prt] l1_per_pixel`: off, band 1 dotted per vertex with the other bands.
pub const PRT_L1_PER_PIXEL: bool = false;
/// `[particles] min_max_size`: the min/max-depth target's side.
pub const MIN_MAX_SIZE: u32 = 512;
/// `[particles] blur_radius`: the min/max blur's radius in texels.
pub const MIN_MAX_BLUR_RADIUS: u32 = 2;
/// `[ice] rays`: reflection rays per pixel.
pub const ICE_RAYS: u32 = 12;
/// `[terrain] lod_distance` (m): chunks nearer than this draw at full detail.
pub const TERRAIN_LOD_DISTANCE: f32 = 60.0;
/// `[terrain] background_distance` (m): chunks farther than this use the background shader.
pub const TERRAIN_BACKGROUND_DISTANCE: f32 = 150.0;
