//! RenderDoc's in-app API: `whiteout capture --renderdoc` brackets the measured (last) frame
//! with StartFrameCapture/EndFrameCapture. The API is only there when RenderDoc injected
//! itself (`renderdoccmd capture -c PREFIX whiteout capture ... --renderdoc`); the crate
//! never loads the library on its own.
#![deny(unsafe_code)]
use crate::error::{EngineError, Result};

pub struct FrameCapture(renderdoc::RenderDoc<renderdoc::V110>);

impl FrameCapture {
    /// Connects to an injected RenderDoc, or says how to run under it.
    pub fn connect() -> Result<Self> {
        renderdoc::RenderDoc::new().map(FrameCapture).map_err(|e| {
            EngineError::Window(format!(
                "--renderdoc needs RenderDoc loaded into the process ({e}); run: renderdoccmd capture -c PREFIX whiteout capture ... --renderdoc"
            ))
        })
    }

    /// Starts capturing on whatever device and window RenderDoc sees (there is one).
    pub fn start(&mut self) {
        self.0.start_frame_capture(std::ptr::null(), std::ptr::null());
    }

    pub fn end(&mut self) {
        self.0.end_frame_capture(std::ptr::null(), std::ptr::null());
    }

    /// Paths of the captures written so far.
    pub fn captures(&self) -> Vec<std::path::PathBuf> {
        (0..self.0.get_num_captures()).filter_map(|i| self.0.get_capture(i).map(|(p, _)| p)).collect()
    }
}
