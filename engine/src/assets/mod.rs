//! Asset loading: glTF 2.0 scenes and OpenEXR images, as plain CPU data.
//!
//! * [`load_gltf`] reads a `.gltf` (with external or `data:` buffers) or a `.glb` into a
//!   [`GltfScene`]: meshes (static, skinned, morph targets, a second UV set for light maps),
//!   materials with decoded RGBA8 images, the node tree with world transforms, skins and
//!   animations. [`sample`] evaluates an animation at a time, and [`skin_positions_f64`] skins
//!   a primitive on the CPU in f64 (the GPU pass's twin is the tests' own node-tree evaluation,
//!   `engine/tests/support/gltf_tree.rs`, which shares no joint-matrix code with the pass).
//! * [`load_exr_rgb`] reads the first RGB(A) layer of an EXR (skies, light maps, height maps).
//!
//! Not read (yet): COLOR_n, TEXCOORD_2 and up, cameras and lights. Triangle strips and fans
//! become triangle lists. Refused with an `Unsupported` error rather than loaded wrongly or
//! dropped: points and lines primitives (modes 0–3: nothing draws them), required extensions
//! other than KHR_mesh_quantization (Draco, meshopt …), more than four joint influences per
//! vertex (JOINTS_1), and image formats other than PNG and JPEG.
//!
//! Nothing here touches a device. Every failure is an [`AssetError`] whose message is one line
//! that starts with the file's path and says what is wrong; no input, however broken, panics
//! (buffers, accessors and index values are bounds-checked here rather than trusted to a reader,
//! and the decoders are additionally run under `catch_unwind` as a last guard).
#![deny(unsafe_code)]

mod accessor;
mod error;
mod exr;
mod gltf_anim;
mod gltf_file;
mod gltf_material;
mod gltf_mesh;
mod gltf_scene;
mod skinning;

pub use self::exr::{check_exr, load_exr_rgb, RgbImage};
pub use error::{AssetError, ErrorKind};
pub(crate) use error::io_message;
pub use gltf_file::{check as check_gltf, check_bytes as check_gltf_bytes};
pub use gltf_anim::{sample, Animation, Channel, Interpolation, Pose, Property};
pub use gltf_material::{Filter, Image, Material, SamplerDesc, TexTransform, TextureRef, Wrap};
pub use gltf_mesh::{Mesh, MissingNormals, MorphTarget, NormalSource, Primitive};
pub use gltf_scene::{load_gltf, load_gltf_bytes, load_gltf_with, GltfScene, LoadOptions, Node, Skin, Trs};
pub use skinning::{joint_matrices_f64, skin_positions_f64};
