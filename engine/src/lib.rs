//! Whiteout's engine: the Vulkan context, memory, scenes and the techniques, each recorded as
//! passes of a render graph (`rendergraph`).
pub mod assets;
pub mod camera;
pub mod color;
pub mod capture;
pub mod context;
pub mod display;
pub mod draw;
pub mod error;
pub mod frame;
pub mod frame_clock;
pub mod frame_state;
pub mod geometry;
pub mod graph_run;
pub mod lighting;
pub mod memory;
pub mod mesh;
pub mod objects;
pub mod renderdoc;
pub mod scene;
pub mod seam;
pub mod shader_watch;
pub mod sh;
pub mod sky_light;
pub mod renderer;
pub mod rng;
pub mod stats;
pub mod techniques;
pub mod timestamp_check;
pub mod view;
pub mod wall_probe;
pub mod window;

pub use error::{EngineError, Result};
pub use rendergraph;
