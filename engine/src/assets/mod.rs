//! Asset loading: glTF 2.0 meshes and EXR images. (In progress.)
