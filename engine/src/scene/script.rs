//! Lua shot scripts (Lua 5.4, vendored). A shot may name a script whose `update(t)` returns a
//! table of shot parameters for time `t` into the shot:
//!
//! ```lua
//! function update(t)
//!   return { exposure = -1.0 + t, fog_density = 0.05, light_intensity = 1.5,
//!            camera_position = { 0, 1, 3 + t }, camera_target = { 0, 0, 0 }, snow = 0.1 * t }
//! end
//! ```
//!
//! The script runs in a sandbox: only the base (minus `dofile`, `loadfile`, `load`,
//! `collectgarbage`), `table`, `string`, `math` and `utf8` libraries; no `io`, `os`, `package`
//! or `debug`. An error is reported as `PATH:LINE: message` and the last good values stay.
use mlua::{HookTriggers, Lua, LuaOptions, StdLib, Table, Value, VmState};
use std::path::Path;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

/// A script gets this many thousand VM instructions per call (load or `update`) and this
/// much memory: a runaway loop becomes an error instead of freezing the frame.
const INSTRUCTION_BUDGET_K: u32 = 10_000;
const MEMORY_LIMIT: usize = 64 << 20;

/// What a script may set; `None` leaves the scene file's value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShotOverrides {
    /// Exposure bias in stops.
    pub exposure: Option<f32>,
    /// Replaces the shot's fog density.
    pub fog_density: Option<f32>,
    /// Multiplies every light's intensity.
    pub light_intensity: Option<f32>,
    pub camera_position: Option<[f32; 3]>,
    pub camera_target: Option<[f32; 3]>,
    /// Replaces the snow amount (`[snow]`) for this time, in [0, 1].
    pub snow: Option<f32>,
}

pub struct ShotScript {
    lua: Lua,
    path: String,
    last: ShotOverrides,
    /// Thousands of instructions used by the current call.
    spent: Arc<AtomicU32>,
}

fn sandbox(spent: Arc<AtomicU32>) -> mlua::Result<Lua> {
    let lua = Lua::new_with(StdLib::TABLE | StdLib::STRING | StdLib::MATH | StdLib::UTF8, LuaOptions::default())?;
    let g = lua.globals();
    for name in ["dofile", "loadfile", "load", "collectgarbage"] {
        g.set(name, Value::Nil)?;
    }
    lua.set_memory_limit(MEMORY_LIMIT)?;
    lua.set_hook(HookTriggers::new().every_nth_instruction(1000), move |_, _| {
        if spent.fetch_add(1, Ordering::Relaxed) >= INSTRUCTION_BUDGET_K {
            return Err(mlua::Error::RuntimeError(format!("the script ran past its budget of {INSTRUCTION_BUDGET_K}k instructions")));
        }
        Ok(VmState::Continue)
    })?;
    Ok(lua)
}

/// Lua's messages already read `PATH:LINE: ...` for chunks named after their file; keep the
/// first line (the traceback follows).
fn message(e: &mlua::Error) -> String {
    let text = match e {
        mlua::Error::CallbackError { cause, .. } => cause.to_string(),
        other => other.to_string(),
    };
    text.lines().next().unwrap_or("").trim().to_string()
}

fn vec3(t: &Table, key: &str) -> mlua::Result<Option<[f32; 3]>> {
    match t.get::<Option<Table>>(key)? {
        None => Ok(None),
        Some(v) => Ok(Some([v.get::<f32>(1)?, v.get::<f32>(2)?, v.get::<f32>(3)?])),
    }
}

impl ShotScript {
    /// Loads and runs the script's top level; `update` must be defined.
    pub fn load(path: &Path) -> Result<Self, String> {
        let shown = path.display().to_string();
        let source = std::fs::read_to_string(path).map_err(|e| format!("{shown}: cannot read shot script: {e}"))?;
        let spent = Arc::new(AtomicU32::new(0));
        let lua = sandbox(spent.clone()).map_err(|e| format!("{shown}: {}", message(&e)))?;
        lua.load(&source).set_name(format!("@{shown}")).exec().map_err(|e| message(&e))?;
        match lua.globals().get::<Value>("update") {
            Ok(Value::Function(_)) => Ok(ShotScript { lua, path: shown, last: ShotOverrides::default(), spent }),
            _ => Err(format!("{shown}: the script must define `function update(t)`")),
        }
    }

    /// Runs `update(t)`; on error returns the last good values and the error.
    pub fn update(&mut self, t: f64) -> (ShotOverrides, Option<String>) {
        match self.call(t) {
            Ok(o) => {
                self.last = o;
                (o, None)
            }
            Err(e) => (self.last, Some(e)),
        }
    }

    fn call(&self, t: f64) -> Result<ShotOverrides, String> {
        self.spent.store(0, Ordering::Relaxed);
        let update: mlua::Function = self.lua.globals().get("update").map_err(|e| message(&e))?;
        let table: Table = update.call(t).map_err(|e| message(&e))?;
        let read = || -> mlua::Result<ShotOverrides> {
            Ok(ShotOverrides {
                exposure: table.get("exposure")?,
                fog_density: table.get("fog_density")?,
                light_intensity: table.get("light_intensity")?,
                camera_position: vec3(&table, "camera_position")?,
                camera_target: vec3(&table, "camera_target")?,
                snow: table.get("snow")?,
            })
        };
        read().map_err(|e| format!("{}: update() returned a bad table: {}", self.path, message(&e)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn script(name: &str, text: &str) -> Result<ShotScript, String> {
        let dir = std::env::temp_dir().join(format!("whiteout-lua-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        ShotScript::load(&p)
    }

    #[test]
    fn update_sets_shot_parameters() {
        let mut s = script("ok.lua", "function update(t)\n  return { exposure = t * 2, camera_position = { 1, 2, 3 } }\nend\n").unwrap();
        let (o, e) = s.update(0.25);
        assert_eq!(e, None);
        assert_eq!(o.exposure, Some(0.5));
        assert_eq!(o.camera_position, Some([1.0, 2.0, 3.0]));
        assert_eq!(o.fog_density, None);
    }

    #[test]
    fn sandbox_refuses_io_and_os() {
        for body in ["io.open('/etc/passwd')", "os.execute('true')", "dofile('/etc/passwd')", "require('os')"] {
            let mut s = script("bad.lua", &format!("function update(t)\n  {body}\n  return {{}}\nend\n")).unwrap();
            let (_, e) = s.update(0.0);
            let e = e.unwrap_or_else(|| panic!("{body} ran"));
            assert!(e.contains("bad.lua:2:"), "{body}: {e}");
        }
    }

    #[test]
    fn runtime_error_keeps_the_last_good_values_and_names_file_and_line() {
        let mut s = script("flaky.lua", "function update(t)\n  if t > 1 then error('boom') end\n  return { exposure = t }\nend\n").unwrap();
        assert_eq!(s.update(0.5).0.exposure, Some(0.5));
        let (o, e) = s.update(2.0);
        assert_eq!(o.exposure, Some(0.5), "last good values stay");
        let e = e.unwrap();
        assert!(e.contains("flaky.lua:2: boom"), "{e}");
    }

    #[test]
    fn runaway_loop_is_stopped_and_the_script_keeps_working() {
        let mut s = script("loop.lua", "function update(t)\n  if t > 1 then while true do end end\n  return { exposure = t }\nend\n").unwrap();
        let (o, e) = s.update(2.0);
        assert_eq!(o.exposure, None);
        assert!(e.unwrap().contains("budget"), "the loop must be stopped");
        assert_eq!(s.update(0.5).0.exposure, Some(0.5), "the budget resets for the next call");
    }

    #[test]
    fn syntax_error_and_missing_update_are_load_errors() {
        let e = script("syntax.lua", "function update(t)\n  return {\nend\n").err().unwrap();
        assert!(e.contains("syntax.lua:3:"), "{e}");
        let e = script("empty.lua", "x = 1\n").err().unwrap();
        assert!(e.ends_with("the script must define `function update(t)`"), "{e}");
    }
}
