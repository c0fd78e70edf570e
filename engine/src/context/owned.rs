//! What the context created for techniques (pipelines, layouts, samplers), and the names and
//! shader files of every pipeline asked for: held by the context, filled by `pipeline`.
use ash::vk;

/// What the context created for techniques: destroyed with the context, or earlier through
/// `release_pipeline` / `release_sampler` (a scene swapped out by hot reload).
#[derive(Default)]
pub(crate) struct Owned {
    /// Each pipeline held, with its debug name (what `Context::pipeline_name` answers).
    pub pipelines: std::collections::HashMap<vk::Pipeline, String>,
    /// Each pipeline layout with the push-descriptor set layout made for it.
    pub layouts: Vec<(vk::PipelineLayout, vk::DescriptorSetLayout)>,
    pub samplers: Vec<vk::Sampler>,
    /// The name of every pipeline asked for, in order, released or not (null device included).
    pub created: Vec<String>,
    /// The shader file of every module made (`shader_reload`: which edits matter).
    pub shader_files: std::collections::BTreeSet<String>,
}

impl Owned {
    pub(crate) unsafe fn destroy(&mut self, device: &ash::Device) {
        for (p, _) in self.pipelines.drain() {
            device.destroy_pipeline(p, None);
        }
        for (l, set) in self.layouts.drain(..) {
            device.destroy_pipeline_layout(l, None);
            device.destroy_descriptor_set_layout(set, None);
        }
        for s in self.samplers.drain(..) {
            device.destroy_sampler(s, None);
        }
    }

    /// How many objects are held (for tests that check nothing accumulates).
    pub(crate) fn len(&self) -> usize {
        self.pipelines.len() + self.layouts.len() + self.samplers.len()
    }
}
