//! The scene-independent JSON summary of a plan (`whiteout graph --json`, stats.json).
//!
//! Written by hand so the crate needs no serde; keys and their order are fixed by
//! conventions.md, and the output is byte-for-byte deterministic.
#![deny(unsafe_code)]

use crate::plan::TransientBytes;
use std::fmt::Write;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanSummary {
    /// Live passes in execution order.
    pub passes: Vec<String>,
    /// Culled passes in declaration order.
    pub culled_passes: Vec<String>,
    /// Non-empty barrier batches, the final one included (= `vkCmdPipelineBarrier2` calls).
    pub barriers: usize,
    pub transient_bytes: TransientBytes,
}

impl PlanSummary {
    /// `{"scene","passes","culled_passes","barriers","transient_bytes":{"unaliased","aliased","peak_live"}}`
    pub fn to_json(&self, scene: &str) -> String {
        let mut s = String::with_capacity(128 + 24 * (self.passes.len() + self.culled_passes.len()));
        s.push_str("{\"scene\":");
        push_json_string(&mut s, scene);
        s.push_str(",\"passes\":");
        push_json_array(&mut s, &self.passes);
        s.push_str(",\"culled_passes\":");
        push_json_array(&mut s, &self.culled_passes);
        let t = &self.transient_bytes;
        let _ = write!(
            s,
            ",\"barriers\":{},\"transient_bytes\":{{\"unaliased\":{},\"aliased\":{},\"peak_live\":{}}}}}",
            self.barriers, t.unaliased, t.aliased, t.peak_live
        );
        s
    }
}

fn push_json_array(s: &mut String, items: &[String]) {
    s.push('[');
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        push_json_string(s, item);
    }
    s.push(']');
}

/// A JSON string literal (RFC 8259 §7: quote, backslash and control characters escaped).
fn push_json_string(s: &mut String, text: &str) {
    s.push('"');
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            '\t' => s.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_json_has_the_convention_keys_in_order() {
        let s = PlanSummary {
            passes: vec!["shadow".into(), "tone\"map".into()],
            culled_passes: vec![],
            barriers: 3,
            transient_bytes: TransientBytes { unaliased: 10, aliased: 6, peak_live: 5 },
        };
        assert_eq!(
            s.to_json("ice"),
            r#"{"scene":"ice","passes":["shadow","tone\"map"],"culled_passes":[],"barriers":3,"transient_bytes":{"unaliased":10,"aliased":6,"peak_live":5}}"#
        );
    }
}
