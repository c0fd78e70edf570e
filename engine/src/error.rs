//! One error type for the engine. Every variant's `Display` is a single line a user can act on.
#![deny(unsafe_code)]
use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("cannot load the Vulkan loader (libvulkan.so.1): {0}. Install it: apt-get install libvulkan1 mesa-vulkan-drivers")]
    NoLoader(String),
    #[error("no Vulkan 1.3 device with graphics+compute found{0}. For a CPU device install lavapipe: apt-get install mesa-vulkan-drivers")]
    NoDevice(String),
    #[error("no Vulkan device matches --device {wanted:?}; available: {available}")]
    DeviceNotFound { wanted: String, available: String },
    #[error("validation was requested but VK_LAYER_KHRONOS_validation is not installed. Install it: apt-get install vulkan-validationlayers")]
    NoValidationLayer,
    #[error("the Vulkan device was lost during {0} (a driver crash or a GPU hang); no output was written")]
    DeviceLost(String),
    /// Validation (`WHITEOUT_VALIDATION=1`) reported messages, those at teardown included: the
    /// command's work is not trusted, so it writes nothing.
    #[error("validation reported {errors} errors and {warnings} warnings; no output was written")]
    Validation { errors: u32, warnings: u32 },
    #[error("Vulkan call {call} failed: {result:?}")]
    Vk { call: &'static str, result: vk::Result },
    #[error("GPU memory: {0}")]
    Memory(String),
    #[error("{0}")]
    Shader(#[from] whiteout_spirv::ShaderError),
    #[error("render graph: {0}")]
    Graph(#[from] rendergraph::GraphError),
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    #[error("{0}")]
    Window(String),
    /// A scene file's error (`scene::SceneError`, converted there: the error module sits
    /// below every other, so it names none of them).
    #[error("{0}")]
    Scene(Box<dyn std::error::Error + Send + Sync>),
    /// A glTF or EXR asset's error (`assets::AssetError`, converted there).
    #[error("{0}")]
    Asset(Box<dyn std::error::Error + Send + Sync>),
    #[error("{0}")]
    Script(String),
    /// RADV's compile-only device (`context::compile_only`): no driver, unknown family, or a
    /// renderer that asked for it.
    #[error("{0}")]
    CompileOnly(String),
}

pub type Result<T, E = EngineError> = std::result::Result<T, E>;

/// Maps a render-graph executor error into an [`EngineError`].
pub(crate) fn exec_err(e: rendergraph::executor::ExecError) -> EngineError {
    match e {
        rendergraph::executor::ExecError::Vk { call, result } => vk_err(call)(result),
        other => EngineError::Memory(other.to_string()),
    }
}

/// Maps a `vk::Result` into an [`EngineError`], turning `ERROR_DEVICE_LOST` into the clear variant.
pub(crate) fn vk_err(call: &'static str) -> impl Fn(vk::Result) -> EngineError {
    move |result| match result {
        vk::Result::ERROR_DEVICE_LOST => EngineError::DeviceLost(call.to_string()),
        result => EngineError::Vk { call, result },
    }
}
