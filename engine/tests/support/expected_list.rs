//! A committed list of expected lines (`barrier_mutation.rs`'s exemptions, through `#[path]`),
//! compared as a multiset under the goldens rule: only `WHITEOUT_UPDATE_GOLDENS=1` with the
//! scene among `WHITEOUT_GOLDEN_SCENES` (`ci/update-goldens.sh SCENE`) writes the file; otherwise
//! a missing file, a line the run produced that the file does not list, or a listed line the run
//! did not produce, fails. The file holds `#` comment lines, then the lines sorted, one per line
//! (a line that occurs twice is listed twice).
#![allow(dead_code)]
use std::collections::BTreeMap;
use std::path::Path;

/// How `actual` differs from a list: lines it has more often than the list (unlisted) and
/// lines the list has more often than it (stale), each as often as it is off, sorted.
#[derive(Debug, Default, PartialEq)]
pub struct Difference {
    pub unlisted: Vec<String>,
    pub stale: Vec<String>,
}

impl Difference {
    pub fn is_empty(&self) -> bool {
        self.unlisted.is_empty() && self.stale.is_empty()
    }
}

/// The multiset difference of `actual` and `listed`.
pub fn difference(actual: &[String], listed: &[String]) -> Difference {
    let mut count: BTreeMap<&str, i64> = BTreeMap::new();
    actual.iter().for_each(|l| *count.entry(l).or_default() += 1);
    listed.iter().for_each(|l| *count.entry(l).or_default() -= 1);
    let mut d = Difference::default();
    for (line, n) in count {
        let side = if n > 0 { &mut d.unlisted } else { &mut d.stale };
        side.extend(std::iter::repeat(line.to_string()).take(n.unsigned_abs() as usize));
    }
    d
}

/// The lines of a list file: neither empty nor a `#` comment, trimmed.
pub fn parse(text: &str) -> Vec<String> {
    text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(str::to_string).collect()
}

/// The file's text: `header` (each line a `# ` comment), then `lines` sorted.
pub fn render(header: &str, lines: &[String]) -> String {
    let mut sorted = lines.to_vec();
    sorted.sort();
    let mut text: String = header.lines().map(|l| format!("# {l}\n").replace("# \n", "#\n")).collect();
    sorted.iter().for_each(|l| text += &format!("{l}\n"));
    text
}

/// Checks `actual` against the list at `path` (see the module). Err: what a failure prints,
/// naming every unlisted and every stale line.
pub fn check(path: &Path, scene: &str, header: &str, actual: &[String]) -> Result<(), String> {
    let text = std::fs::read_to_string(path).ok();
    let listed = text.as_deref().map(parse).unwrap_or_default();
    let d = difference(actual, &listed);
    if text.is_some() && d.is_empty() {
        return Ok(());
    }
    if update_requested(scene) {
        std::fs::create_dir_all(path.parent().unwrap()).map_err(|e| format!("{}: {e}", path.display()))?;
        std::fs::write(path, render(header, actual)).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!("WHITEOUT_UPDATE_GOLDENS=1: wrote {}", path.display());
        return Ok(());
    }
    let mut m = match text {
        None => format!("{} is missing", path.display()),
        Some(_) => format!("{} differs from this run", path.display()),
    };
    m += &format!("\nunlisted (produced, not in the list): {}", d.unlisted.len());
    d.unlisted.iter().for_each(|l| m += &format!("\n  + {l}"));
    m += &format!("\nstale (listed, not produced): {}", d.stale.len());
    d.stale.iter().for_each(|l| m += &format!("\n  - {l}"));
    m += &format!("\n(ci/update-goldens.sh {scene} rewrites it; say why in the commit)");
    Err(m)
}

/// `WHITEOUT_UPDATE_GOLDENS=1` and `scene` among `WHITEOUT_GOLDEN_SCENES` (unset: all), as
/// `whiteout_ci::update_requested` reads them.
pub fn update_requested(scene: &str) -> bool {
    let scenes = std::env::var("WHITEOUT_GOLDEN_SCENES").unwrap_or_default();
    std::env::var("WHITEOUT_UPDATE_GOLDENS").as_deref() == Ok("1") && (scenes.trim().is_empty() || scenes.split_whitespace().any(|s| s == scene))
}
