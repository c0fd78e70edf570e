//! Hot reload of a scene file: `whiteout run` polls it, swaps in each good edit, and keeps the
//! last good scene (reporting the error) when an edit is bad.
use super::{Scene, SceneError};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// What a poll found.
#[derive(Debug)]
pub enum Reload {
    /// The file changed and parses: use this scene.
    Changed(Box<Scene>),
    /// The file changed but is bad; keep the last good scene.
    Rejected(SceneError),
}

pub struct SceneWatcher {
    path: PathBuf,
    seen: Option<SystemTime>,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl SceneWatcher {
    /// Watches `path`, taking its current state as already loaded.
    pub fn new(path: &Path) -> Self {
        SceneWatcher { path: path.to_path_buf(), seen: modified(path) }
    }

    /// Checks the file once; `None` when it has not changed since the last poll.
    pub fn poll(&mut self) -> Option<Reload> {
        let now = modified(&self.path);
        if now == self.seen {
            return None;
        }
        self.seen = now;
        Some(match Scene::load(&self.path) {
            Ok(s) => Reload::Changed(Box::new(s)),
            Err(e) => Reload::Rejected(e),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    const SCENE: &str = "[scene]\nname = \"w\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n";

    fn write(path: &Path, text: &str, age: u64) {
        std::fs::write(path, text).unwrap();
        // Set the time explicitly: file systems with coarse timestamps must not hide an edit.
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000 + age);
        std::fs::File::options().write(true).open(path).unwrap().set_modified(t).unwrap();
    }

    #[test]
    fn good_edit_reloads_and_bad_edit_is_rejected_with_its_position() {
        let dir = std::env::temp_dir().join(format!("whiteout-watch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("w.toml");
        write(&path, SCENE, 0);
        let mut w = SceneWatcher::new(&path);
        assert!(w.poll().is_none(), "unchanged file");
        write(&path, &SCENE.replace("\"w\"", "\"w2\""), 1);
        match w.poll() {
            Some(Reload::Changed(s)) => assert_eq!(s.name, "w2"),
            other => panic!("expected a reload, got {other:?}"),
        }
        write(&path, &(SCENE.to_string() + "bogus = 1\n"), 2);
        match w.poll() {
            Some(Reload::Rejected(e)) => assert!(e.to_string().contains("w.toml:7:1: unknown field `bogus`"), "{e}"),
            other => panic!("expected a rejection, got {other:?}"),
        }
        assert!(w.poll().is_none(), "a rejected edit is reported once");
        std::fs::remove_dir_all(&dir).ok();
    }
}
