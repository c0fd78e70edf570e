//! The scene's 4× MSAA colour and depth, owned by the frame at `Stage::SceneColour`. Whoever
//! draws into them asks here for the attachment and its load op: the first writer clears (the
//! colour to the scene's background, the depth to 1), every later one loads. No technique
//! keeps a "drawn already" flag, and none has to know who drew before it.
use crate::draw::{DEPTH_FORMAT, SAMPLES};
use crate::frame_state::FrameGraph;
use rendergraph::{ImageDesc, ImageHandle, LoadOp};

/// The scene's colour and depth for one pass, with how the pass begins on each.
pub struct Attachments<'a> {
    pub colour: &'a mut ImageHandle,
    pub colour_load: LoadOp,
    pub depth: &'a mut ImageHandle,
    pub depth_load: LoadOp,
}

pub struct SceneTargets {
    colour: Option<ImageHandle>,
    colour_drawn: bool,
    /// Set once the colour was resolved (into `hdr`): a later draw into it would be lost.
    resolved_by: Option<&'static str>,
    depth: Option<ImageHandle>,
    background: [f32; 3],
    width: u32,
    height: u32,
}

impl SceneTargets {
    /// The targets of a `width` × `height` frame cleared to `background`; the colour is made
    /// when the frame reaches `Stage::SceneColour` ([`Self::make_colour`]), the depth by its
    /// first user.
    pub fn new(background: [f32; 3], width: u32, height: u32) -> Self {
        SceneTargets { colour: None, colour_drawn: false, resolved_by: None, depth: None, background, width, height }
    }

    /// Makes the MSAA colour target in `format` (the frame, at `Stage::SceneColour`).
    pub(crate) fn make_colour(&mut self, g: &mut FrameGraph, format: ash::vk::Format) {
        let desc = ImageDesc::new_2d(format, self.width, self.height).samples(SAMPLES);
        self.colour = Some(g.create_image("hdr_msaa", desc));
    }

    /// The MSAA scene colour to draw into, and how to begin: cleared to the background by the
    /// first pass that asks, loaded by every later one. `who` names the technique, for the
    /// error of a draw after the resolve. Only at `Stage::SceneColour`.
    pub fn colour(&mut self, who: &'static str) -> (&mut ImageHandle, LoadOp) {
        let load = self.colour_load(who);
        (self.colour.as_mut().expect("checked by colour_load"), load)
    }

    /// The colour and the depth, each with its load op (see [`Self::colour`]); the depth is
    /// made by the first pass that asks (and cleared to 1), loaded by every later one.
    pub fn colour_and_depth(&mut self, g: &mut FrameGraph, who: &'static str) -> Attachments<'_> {
        let colour_load = self.colour_load(who);
        let depth_load = if self.depth.is_some() { LoadOp::Load } else { LoadOp::ClearDepth(1.0) };
        let desc = ImageDesc::new_2d(DEPTH_FORMAT, self.width, self.height).samples(SAMPLES);
        let depth = self.depth.get_or_insert_with(|| g.create_image("depth", desc));
        Attachments { colour: self.colour.as_mut().expect("checked by colour_load"), colour_load, depth, depth_load }
    }

    /// How the next draw into the colour begins, counting it drawn.
    fn colour_load(&mut self, who: &'static str) -> LoadOp {
        if let Some(r) = self.resolved_by {
            panic!("{who} draws into the scene colour after {r} resolved it: its drawing would be lost");
        }
        assert!(self.colour.is_some(), "{who} asks for the scene colour outside Stage::SceneColour");
        let [r, g, b] = self.background;
        let load = if self.colour_drawn { LoadOp::Load } else { LoadOp::Clear([r, g, b, 1.0]) };
        self.colour_drawn = true;
        load
    }

    /// Marks the colour resolved by `who` (after its pass was declared): a later draw into it
    /// is an error.
    pub fn mark_resolved(&mut self, who: &'static str) {
        self.resolved_by = Some(who);
    }

    /// The depth as the passes after `Stage::SceneColour` read it (none if nothing drew).
    pub(crate) fn take_depth(&mut self) -> Option<ImageHandle> {
        self.colour = None;
        self.depth.take()
    }
}
