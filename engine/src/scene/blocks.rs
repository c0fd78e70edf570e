//! Scene blocks that techniques own. A technique declares its block (`[key]` or `[[key]]`) in its
//! own module as a [`BlockDecl`] — schema, defaults, validation and resolve — and registers it
//! with the same line as its passes (`techniques::REGISTRY`). The loader reads the core of the
//! file (`scene/file.rs`), then asks each registered block for its key; a top-level key that is
//! neither core nor registered is one error at its position. Nothing here names a technique.
//!
//! Each block parses the whole text and picks out its own key ([`BlockCx::pick`]), so the
//! spans it reports are the file's and errors keep `PATH:LINE:COL`.
use super::error::SceneError;
use super::Scene;
use serde::de::{DeserializeOwned, DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use std::any::Any;
use std::fmt;
use std::ops::Range;
use std::path::Path;

/// A block another block needs in the same scene, and why (cross-block rules as data).
#[derive(Clone, Copy, Debug)]
pub struct Need {
    pub key: &'static str,
    pub why: &'static str,
}

/// A technique's scene block: its key, what it needs, and how it is read.
#[derive(Clone, Copy)]
pub struct BlockDecl {
    /// The top-level key (`[key]`, or `[[key]]` for an array of tables).
    pub key: &'static str,
    /// Keys that must be present whenever this one is.
    pub needs: &'static [Need],
    /// Reads and checks the block from the scene text; `Ok(None)` when the scene leaves it
    /// out and it has no defaults. Called once per scene, whether or not the key is present,
    /// after the core and every block registered before it.
    pub resolve: fn(&BlockCx<'_>) -> Result<Option<BlockValue>, SceneError>,
}

impl fmt::Debug for BlockDecl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BlockDecl").field("key", &self.key).field("needs", &self.needs).finish()
    }
}

/// What a block's `resolve` sees: the file (for positions), the scene resolved so far.
pub struct BlockCx<'a> {
    pub path: &'a str,
    pub text: &'a str,
    /// The scene file's folder, for relative asset paths.
    pub dir: &'a Path,
    /// The core of the scene and the blocks resolved before this one.
    pub scene: &'a Scene,
}

/// An error at a span of the scene file, as the blocks' checks report them.
pub type ErrAt = Box<dyn Fn(Range<usize>, String) -> SceneError>;

impl BlockCx<'_> {
    /// [`Self::err`] as a boxed closure, for checks written against `ErrAt`.
    pub fn err_at(&self) -> ErrAt {
        let (path, text) = (self.path.to_string(), self.text.to_string());
        Box::new(move |span, message| SceneError::at(&path, &text, Some(span), message))
    }

    /// An error at `span` of the file.
    pub fn err(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError::at(self.path, self.text, Some(span), message)
    }

    /// The value of top-level `key`, deserialized as `T` (use `toml::Spanned<Def>` for a
    /// table, `Vec<Def>` for an array of tables); `None` when the file has no such key.
    pub fn pick<T: DeserializeOwned>(&self, key: &str) -> Result<Option<T>, SceneError> {
        let de = toml::Deserializer::new(self.text);
        Pick::<T> { key, _t: std::marker::PhantomData }.deserialize(de).map_err(|e| {
            let message = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
            SceneError::at(self.path, self.text, e.span(), format!("[{key}]: {message}"))
        })
    }
}

/// Deserializes one top-level key of a document, skipping the others.
struct Pick<'k, T> {
    key: &'k str,
    _t: std::marker::PhantomData<T>,
}

impl<'de, T: DeserializeOwned> DeserializeSeed<'de> for Pick<'_, T> {
    type Value = Option<T>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de, T: DeserializeOwned> Visitor<'de> for Pick<'_, T> {
    type Value = Option<T>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a scene file")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Option<T>, A::Error> {
        let mut out = None;
        while let Some(k) = map.next_key::<String>()? {
            if k == self.key {
                out = Some(map.next_value::<T>()?);
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(out)
    }
}

/// The top-level keys of a document, each with the span of its value.
pub(super) fn top_level_keys(text: &str) -> Result<Vec<(String, Range<usize>)>, toml::de::Error> {
    struct Keys;
    impl<'de> Visitor<'de> for Keys {
        type Value = Vec<(String, Range<usize>)>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "a scene file")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut out = Vec::new();
            while let Some(k) = map.next_key::<String>()? {
                let v = map.next_value::<toml::Spanned<IgnoredAny>>()?;
                out.push((k, v.span()));
            }
            Ok(out)
        }
    }
    serde::Deserializer::deserialize_map(toml::Deserializer::new(text), Keys)
}

/// A resolved block, type-erased so that `Scene` names no technique's type.
trait AnyBlock: Any + fmt::Debug + Send + Sync {
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn same(&self, other: &dyn AnyBlock) -> bool;
    fn clone_box(&self) -> Box<dyn AnyBlock>;
}

impl<T: Any + Clone + fmt::Debug + PartialEq + Send + Sync> AnyBlock for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn same(&self, other: &dyn AnyBlock) -> bool {
        other.as_any().downcast_ref::<T>() == Some(self)
    }
    fn clone_box(&self) -> Box<dyn AnyBlock> {
        Box::new(self.clone())
    }
}

/// One resolved block value (any `Clone + Debug + PartialEq` type of the technique's).
pub struct BlockValue(Box<dyn AnyBlock>);

impl Clone for BlockValue {
    fn clone(&self) -> Self {
        BlockValue(self.0.clone_box())
    }
}

impl BlockValue {
    pub fn new<T: Any + Clone + fmt::Debug + PartialEq + Send + Sync>(value: T) -> Self {
        BlockValue(Box::new(value))
    }
}

impl fmt::Debug for BlockValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// The scene's resolved blocks, by key, in registration order.
#[derive(Clone, Debug, Default)]
pub struct Blocks(Vec<(&'static str, BlockValue)>);

impl PartialEq for Blocks {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len() && self.0.iter().zip(&other.0).all(|((ka, a), (kb, b))| ka == kb && a.0.same(b.0.as_ref()))
    }
}

impl Blocks {
    /// The block of type `T`, when the scene has it.
    pub fn get<T: Any>(&self) -> Option<&T> {
        self.0.iter().find_map(|(_, v)| v.0.as_any().downcast_ref::<T>())
    }

    /// The block of type `T`, to change (tools and tests that vary a scene's knob).
    pub fn get_mut<T: Any>(&mut self) -> Option<&mut T> {
        self.0.iter_mut().find_map(|(_, v)| v.0.as_any_mut().downcast_mut::<T>())
    }

    /// Takes the block registered as `key` out of the scene (the scene then lacks it).
    pub fn remove(&mut self, key: &str) {
        self.0.retain(|(k, _)| *k != key);
    }

    /// Whether the scene has the block registered as `key`.
    pub fn has(&self, key: &str) -> bool {
        self.0.iter().any(|(k, _)| *k == key)
    }

    /// Stores `value` as `key` (tests and tools that build scenes in code).
    pub fn insert<T: Any + Clone + fmt::Debug + PartialEq + Send + Sync>(&mut self, key: &'static str, value: T) {
        self.0.retain(|(k, _)| *k != key);
        self.0.push((key, BlockValue::new(value)));
    }

    pub(super) fn push(&mut self, key: &'static str, value: BlockValue) {
        self.0.push((key, value));
    }
}

/// Checks that each top-level key of the file is a core key or a registered block's, and that
/// each present block's needs are present.
pub(super) fn check_keys(path: &str, text: &str, decls: &[&BlockDecl], core_keys: &[&str]) -> Result<(), SceneError> {
    let keys = top_level_keys(text).map_err(|e| SceneError::at(path, text, e.span(), e.message().to_string()))?;
    for (k, span) in &keys {
        if !core_keys.contains(&k.as_str()) && !decls.iter().any(|d| d.key == k) {
            let mut known: Vec<&str> = core_keys.iter().copied().chain(decls.iter().map(|d| d.key)).collect();
            known.sort_unstable();
            return Err(SceneError::at(path, text, Some(span.clone()), format!("unknown field `{k}`, expected one of: {}", known.join(", "))));
        }
    }
    let present = |key: &str| keys.iter().any(|(k, _)| k == key);
    for d in decls {
        if let Some((_, span)) = keys.iter().find(|(k, _)| k == d.key) {
            if let Some(n) = d.needs.iter().find(|n| !present(n.key)) {
                return Err(SceneError::at(path, text, Some(span.clone()), format!("[{}] needs a [{}] block: {}", d.key, n.key, n.why)));
            }
        }
    }
    Ok(())
}

/// Resolves every registered block of `scene`, whose core is resolved, in `decls` order.
pub(super) fn resolve_all(scene: &mut Scene, decls: &[&BlockDecl], text: &str, dir: &Path) -> Result<(), SceneError> {
    let path = scene.path.clone();
    for d in decls {
        let value = {
            let cx = BlockCx { path: &path, text, dir, scene };
            (d.resolve)(&cx)?
        };
        if let Some(v) = value {
            scene.blocks.push(d.key, v);
        }
    }
    Ok(())
}

/// The field names of a serde struct, read from its `Deserialize` impl (so the core's list of
/// keys cannot drift from its schema).
pub(super) fn field_names<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    struct Names(Option<&'static [&'static str]>);
    #[derive(Debug)]
    struct Stop;
    impl fmt::Display for Stop {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "stop")
        }
    }
    impl std::error::Error for Stop {}
    impl serde::de::Error for Stop {
        fn custom<M: fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    impl<'de> serde::Deserializer<'de> for &mut Names {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(self, _: &'static str, fields: &'static [&'static str], _: V) -> Result<V::Value, Stop> {
            self.0 = Some(fields);
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
        }
    }
    let mut names = Names(None);
    let _ = T::deserialize(&mut names);
    names.0.unwrap_or(&[])
}

#[cfg(test)]
#[path = "blocks_tests.rs"]
mod tests;
