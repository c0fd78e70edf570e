//! Compile errors. Every message names the pass and resource, because the graph is built by
//! engine code far from where the mistake shows up; ids alone would send the reader hunting.
#![deny(unsafe_code)]

use crate::access::Access;
use crate::resource::ResourceId;

/// Why a graph did not compile. The compiler never panics on user input.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    #[error("dependency cycle between passes: {}", passes.join(" -> "))]
    Cycle { passes: Vec<String> },

    #[error("pass '{pass}' reads '{resource}' before any pass writes it (transient contents are undefined)")]
    ReadBeforeWrite { pass: String, resource: String },

    #[error("pass '{pass}' and pass '{other_pass}' both write version {version} of '{resource}'")]
    DoubleWrite { pass: String, other_pass: String, resource: String, version: u32 },

    #[error("pass '{pass}' writes '{resource}', which was imported read-only")]
    WriteToReadOnlyImport { pass: String, resource: String },

    #[error("pass '{pass}' cannot use '{resource}' as {access:?}: {reason}")]
    UnsupportedAccess { pass: String, resource: String, access: Access, reason: String },

    #[error("pass '{pass}' resolves '{resource}', which is not one of its color attachments")]
    ResolveNotAttachment { pass: String, resource: String },

    #[error("pass '{pass}' cannot resolve '{source_image}' into '{target}': {reason}")]
    ResolveSampleMismatch { pass: String, source_image: String, target: String, reason: String },

    #[error("pass '{pass}': attachment '{resource}' is {found_width}x{found_height}, other attachments are {width}x{height}")]
    AttachmentExtentMismatch {
        pass: String,
        resource: String,
        width: u32,
        height: u32,
        found_width: u32,
        found_height: u32,
    },

    #[error("pass '{pass}': attachment '{resource}' has {found} samples, other attachments have {expected}")]
    AttachmentSampleMismatch { pass: String, resource: String, expected: u32, found: u32 },

    #[error("'{resource}' is exported but was not imported (only imported resources can be outputs)")]
    ExportNotImported { resource: String },

    #[error("the graph has no outputs: export at least one imported resource")]
    NoOutputs,

    #[error("pass '{pass}' uses version {read_version} of '{resource}', but the current version is {current_version}")]
    StaleRead { pass: String, resource: String, read_version: u32, current_version: u32 },

    #[error("pass '{pass}' uses unknown resource #{}", resource.0)]
    UnknownResource { pass: String, resource: ResourceId },
}
