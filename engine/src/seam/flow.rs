//! Declared data flow between techniques. Each technique says, per stage, which blackboard
//! slots it writes (makes), modifies (draws onto a version another made) and reads; the frame
//! orders the techniques of a stage so that every slot's writer comes before its readers, and
//! refuses, before any graph exists, a scene in which a required slot has no writer or a slot
//! has two. `frame::build` then holds each technique to what it declared (`Blackboard`'s
//! fingerprint of the slots, before and after its passes).
use super::Stage;
use std::fmt;

/// A slot of the frame's blackboard that one technique fills and others read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Slot {
    /// `morph`'s outputs: blended meshes that are not skinned, and morphed skins.
    Morphed,
    /// `skinning`'s outputs, one per skinned mesh.
    Skinned,
    /// The shadow light's depth map.
    ShadowMap,
    /// The sky texture.
    Sky,
    /// The frame's SH lighting coefficients.
    Sh,
    /// A hero `forward` draws through its own pipeline.
    Hero,
    /// Hair cards for the min/max self-shadowing target.
    Cards,
    /// The min/max self-shadowing target.
    MinMax,
    /// The resolved HDR scene colour.
    Hdr,
    /// Display-linear colour, before the encode.
    Display,
}

/// How a technique uses a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Use {
    /// Makes it; exactly one technique of a scene may.
    Write,
    /// Draws onto it: needs a writer before it; modifiers run in registration order.
    Modify,
    /// Needs it, made earlier.
    Read,
    /// Reads it when the scene has a writer (ordered after that writer), else does without.
    ReadIfAny,
}

/// One declared use: at `stage`, `slot` is used `how`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotUse {
    pub stage: Stage,
    pub slot: Slot,
    pub how: Use,
}

impl SlotUse {
    pub const fn new(stage: Stage, slot: Slot, how: Use) -> Self {
        SlotUse { stage, slot, how }
    }
}

/// A scene whose techniques' declarations do not make a frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FlowError {
    /// Two techniques write one slot.
    TwoWriters { slot: Slot, first: &'static str, second: &'static str },
    /// A technique needs a slot no technique of the scene writes before it.
    NoWriter { slot: Slot, reader: &'static str, stage: Stage, later: Option<&'static str> },
    /// Techniques of one stage need each other's slots in a circle.
    Cycle { stage: Stage, techniques: Vec<&'static str> },
}

impl fmt::Display for FlowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlowError::TwoWriters { slot, first, second } => write!(f, "the {slot:?} slot is written by both {first} and {second}; one technique makes a slot"),
            FlowError::NoWriter { slot, reader, stage, later: Some(w) } => write!(f, "{reader} needs the {slot:?} slot at {stage:?}, which {w} writes only at a later stage"),
            FlowError::NoWriter { slot, reader, stage, later: None } => write!(f, "{reader} needs the {slot:?} slot at {stage:?}, which no technique of this scene writes"),
            FlowError::Cycle { stage, techniques } => write!(f, "at {stage:?}, {} need each other's slots in a circle", techniques.join(", ")),
        }
    }
}

impl std::error::Error for FlowError {}

/// The order in which techniques add their passes at each stage (indices into the list given
/// to [`order`]), one list per stage of `super::STAGES`.
pub type Order = Vec<Vec<usize>>;

/// Orders `techniques` (name and declared uses, in registration order) stage by stage: a
/// technique comes after the writer of every slot it modifies or reads, and after the earlier
/// modifiers of a slot it modifies; otherwise registration order holds. Fails on two writers
/// of a slot, a required slot without a writer before it, or a circle.
pub fn order(techniques: &[(&'static str, Vec<SlotUse>)]) -> Result<Order, FlowError> {
    let mut writer: Vec<(Slot, usize, Stage)> = Vec::new();
    for (i, (name, uses)) in techniques.iter().enumerate() {
        for u in uses.iter().filter(|u| u.how == Use::Write) {
            if let Some(&(_, w, _)) = writer.iter().find(|(s, _, _)| *s == u.slot) {
                return Err(FlowError::TwoWriters { slot: u.slot, first: techniques[w].0, second: name });
            }
            writer.push((u.slot, i, u.stage));
        }
    }
    let mut out = Vec::new();
    for stage in super::STAGES {
        out.push(order_stage(techniques, &writer, stage)?);
    }
    Ok(out)
}

fn order_stage(techniques: &[(&'static str, Vec<SlotUse>)], writer: &[(Slot, usize, Stage)], stage: Stage) -> Result<Vec<usize>, FlowError> {
    let n = techniques.len();
    // after[j]: the techniques j must follow at this stage.
    let mut after: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (j, (name, uses)) in techniques.iter().enumerate() {
        for u in uses.iter().filter(|u| u.stage == stage && u.how != Use::Write) {
            match writer.iter().find(|(s, _, _)| *s == u.slot) {
                Some(&(_, _, ws)) if ws < stage => {}
                Some(&(_, w, ws)) if ws == stage && w != j => after[j].push(w),
                Some(&(_, w, _)) if w == j => {}
                Some(&(_, w, _)) if u.how != Use::ReadIfAny => return Err(FlowError::NoWriter { slot: u.slot, reader: name, stage, later: Some(techniques[w].0) }),
                None if u.how != Use::ReadIfAny => return Err(FlowError::NoWriter { slot: u.slot, reader: name, stage, later: None }),
                _ => {}
            }
            if u.how == Use::Modify {
                let earlier = techniques[..j].iter().enumerate().filter(|(_, (_, us))| us.iter().any(|v| v.stage == stage && v.slot == u.slot && v.how == Use::Modify));
                after[j].extend(earlier.map(|(k, _)| k));
            }
        }
    }
    // Kahn's algorithm, always taking the lowest ready index: registration order wherever the
    // declarations leave a choice.
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n).find(|&j| !placed[j] && after[j].iter().all(|&w| placed[w]));
        let Some(j) = next else {
            let techniques = (0..n).filter(|&j| !placed[j]).map(|j| techniques[j].0).collect();
            return Err(FlowError::Cycle { stage, techniques });
        };
        placed[j] = true;
        order.push(j);
    }
    Ok(order)
}

/// The first slot whose fingerprint changed from `before` to `after` (around one technique's
/// passes of `stage`) although `declared` neither writes nor modifies it at that stage.
pub fn undeclared_change<F: PartialEq>(declared: &[SlotUse], stage: Stage, before: &[(Slot, F)], after: &[(Slot, F)]) -> Option<Slot> {
    let may = |slot: Slot| declared.iter().any(|u| u.stage == stage && u.slot == slot && matches!(u.how, Use::Write | Use::Modify));
    before.iter().zip(after).find(|((slot, was), (_, now))| was != now && !may(*slot)).map(|((slot, _), _)| *slot)
}

#[cfg(test)]
#[path = "flow_tests.rs"]
mod tests;
