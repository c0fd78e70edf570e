//! Pipeline creation. Every pipeline uses push descriptors (set 0) and push constants, and
//! dynamic viewport/scissor, so passes need no descriptor pools. The context owns what it
//! creates and destroys it when it is dropped.
use super::device::Context;
use super::owned::Owned;
use crate::error::{vk_err, Result};
use ash::vk;
use rendergraph::executor::Clipped;
pub use rendergraph::executor::Pipeline;

/// One descriptor of set 0.
#[derive(Clone, Copy, Debug)]
pub struct SlotDesc {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    pub stages: vk::ShaderStageFlags,
}

/// A vertex attribute: location, format, byte offset (one interleaved buffer, binding 0).
pub type Attribute = (u32, vk::Format, u32);

#[derive(Clone, Debug)]
pub struct GraphicsDesc<'a> {
    pub vert: &'a [u32],
    /// Empty for a depth-only pipeline (no fragment stage).
    pub frag: &'a [u32],
    /// A geometry shader between them; empty for none (the device must have the feature).
    pub geom: &'a [u32],
    pub color_formats: &'a [vk::Format],
    pub depth_format: Option<vk::Format>,
    pub samples: vk::SampleCountFlags,
    pub vertex_stride: u32,
    pub attributes: &'a [Attribute],
    pub slots: &'a [SlotDesc],
    pub push_constant_bytes: u32,
    pub depth_test: bool,
    pub depth_write: bool,
    pub cull: vk::CullModeFlags,
    pub blend: Option<vk::PipelineColorBlendAttachmentState>,
    /// Depth bias: (constant factor, slope factor), for shadow maps.
    pub depth_bias: Option<(f32, f32)>,
    pub topology: vk::PrimitiveTopology,
}

/// src + dst·`dst_colour` on colour, the target's alpha kept: premultiplied "over"
/// (`ONE_MINUS_SRC_ALPHA`, the particles) or a transmittance in the source's alpha
/// (`SRC_ALPHA`, the height fog's dst·T + L).
pub fn onto_blend(dst_colour: vk::BlendFactor) -> vk::PipelineColorBlendAttachmentState {
    vk::PipelineColorBlendAttachmentState::default()
        .blend_enable(true)
        .src_color_blend_factor(vk::BlendFactor::ONE)
        .dst_color_blend_factor(dst_colour)
        .color_blend_op(vk::BlendOp::ADD)
        .src_alpha_blend_factor(vk::BlendFactor::ZERO)
        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
        .alpha_blend_op(vk::BlendOp::ADD)
        .color_write_mask(vk::ColorComponentFlags::RGBA)
}

/// Additive blending (ONE + ONE on colour and alpha) writing the channels in `mask`: the
/// point-scatter accumulations (the histogram, the wrinkle weights).
pub fn additive_blend(mask: vk::ColorComponentFlags) -> vk::PipelineColorBlendAttachmentState {
    vk::PipelineColorBlendAttachmentState::default()
        .blend_enable(true)
        .src_color_blend_factor(vk::BlendFactor::ONE)
        .dst_color_blend_factor(vk::BlendFactor::ONE)
        .color_blend_op(vk::BlendOp::ADD)
        .src_alpha_blend_factor(vk::BlendFactor::ONE)
        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
        .alpha_blend_op(vk::BlendOp::ADD)
        .color_write_mask(mask)
}

impl<'a> GraphicsDesc<'a> {
    /// The common case, to be refined with struct-update syntax: one sample, no attachments,
    /// no vertex input, no descriptors or push constants, no depth, no culling, opaque
    /// triangles.
    pub fn new(vert: &'a [u32], frag: &'a [u32]) -> Self {
        GraphicsDesc {
            vert,
            frag,
            geom: &[],
            color_formats: &[],
            depth_format: None,
            samples: vk::SampleCountFlags::TYPE_1,
            vertex_stride: 0,
            attributes: &[],
            slots: &[],
            push_constant_bytes: 0,
            depth_test: false,
            depth_write: false,
            cull: vk::CullModeFlags::NONE,
            blend: None,
            depth_bias: None,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
        }
    }
}

impl Context {
    fn owned(&self) -> std::sync::MutexGuard<'_, Owned> {
        self.owned.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn layout(&self, name: &str, slots: &[SlotDesc], push_bytes: u32, stages: vk::ShaderStageFlags) -> Result<vk::PipelineLayout> {
        let bindings: Vec<_> = slots
            .iter()
            .map(|s| vk::DescriptorSetLayoutBinding::default().binding(s.binding).descriptor_type(s.ty).descriptor_count(1).stage_flags(s.stages))
            .collect();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&bindings);
        // SAFETY: valid create infos; the objects are recorded in `owned` and destroyed on drop.
        unsafe {
            let set = self.device.create_descriptor_set_layout(&set_info, None).map_err(vk_err("vkCreateDescriptorSetLayout"))?;
            let ranges = [vk::PushConstantRange { stage_flags: stages, offset: 0, size: push_bytes }];
            let sets = [set];
            let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&sets);
            if push_bytes > 0 {
                info = info.push_constant_ranges(&ranges);
            }
            let layout = match self.device.create_pipeline_layout(&info, None) {
                Ok(l) => l,
                Err(e) => {
                    self.device.destroy_descriptor_set_layout(set, None);
                    return Err(vk_err("vkCreatePipelineLayout")(e));
                }
            };
            self.owned().layouts.push((layout, set));
            self.set_name(layout, name);
            Ok(layout)
        }
    }

    fn module(&self, words: &[u32]) -> Result<vk::ShaderModule> {
        let info = vk::ShaderModuleCreateInfo::default().code(words);
        // SAFETY: `words` is SPIR-V from shaderc; the module is destroyed right after pipeline creation.
        unsafe { self.device.create_shader_module(&info, None) }.map_err(vk_err("vkCreateShaderModule"))
    }

    /// The name of every pipeline this context was asked to create, in order, released ones
    /// included: what a capture made, to compare with what `whiteout shaders` compiles.
    pub fn pipeline_names(&self) -> Vec<String> {
        self.owned().created.clone()
    }

    /// The debug name of a pipeline this context made and still holds (what a pass bound:
    /// `Executor::pass_pipelines`).
    pub fn pipeline_name(&self, p: vk::Pipeline) -> Option<String> {
        self.owned().pipelines.get(&p).cloned()
    }

    /// Destroys a pipeline made by this context, with its layouts. The GPU must be done with it.
    pub fn release_pipeline(&self, p: &Pipeline) {
        if !self.makes_pipelines() {
            return;
        }
        let mut owned = self.owned();
        if owned.pipelines.remove(&p.pipeline).is_some() {
            // SAFETY: the caller guarantees the GPU no longer uses it; it is forgotten here.
            unsafe { self.device.destroy_pipeline(p.pipeline, None) };
        }
        if let Some(i) = owned.layouts.iter().position(|(l, _)| *l == p.layout) {
            let (l, set) = owned.layouts.swap_remove(i);
            // SAFETY: as above; no other pipeline uses this layout (one layout per pipeline).
            unsafe {
                self.device.destroy_pipeline_layout(l, None);
                self.device.destroy_descriptor_set_layout(set, None);
            }
        }
    }

    /// Destroys a sampler made by this context. The GPU must be done with it.
    pub fn release_sampler(&self, s: vk::Sampler) {
        if self.is_null() {
            return;
        }
        let mut owned = self.owned();
        if let Some(i) = owned.samplers.iter().position(|x| *x == s) {
            owned.samplers.swap_remove(i);
            // SAFETY: the caller guarantees the GPU no longer uses it.
            unsafe { self.device.destroy_sampler(s, None) };
        }
    }

    /// Pipelines, layouts and samplers currently held by the context.
    pub fn owned_objects(&self) -> usize {
        self.owned().len()
    }

    /// A compute pipeline from SPIR-V, with push descriptors `slots` and `push_bytes` of constants.
    pub fn compute_pipeline(&self, name: &str, words: &[u32], slots: &[SlotDesc], push_bytes: u32) -> Result<Pipeline> {
        self.owned().created.push(name.to_string());
        if !self.makes_pipelines() {
            return Ok(Pipeline { pipeline: vk::Pipeline::null(), layout: vk::PipelineLayout::null(), bind_point: vk::PipelineBindPoint::COMPUTE, clipped: Clipped::Nothing });
        }
        let reloaded = self.shader_words(words)?;
        let words = &*reloaded;
        let layout = self.layout(name, slots, push_bytes, vk::ShaderStageFlags::COMPUTE)?;
        let module = self.module(words)?;
        let stage = vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(module).name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout).flags(super::executables::capture_flags(self))];
        // SAFETY: valid create info; the module is no longer needed once the pipeline exists.
        let result = unsafe { self.device.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        unsafe { self.device.destroy_shader_module(module, None) };
        let pipeline = result.map_err(|(_, e)| vk_err("vkCreateComputePipelines")(e))?[0];
        self.owned().pipelines.insert(pipeline, name.to_string());
        self.set_name(pipeline, name);
        super::executables::record(self, name, pipeline, vk::PipelineBindPoint::COMPUTE, &[(vk::ShaderStageFlags::COMPUTE, words)])?;
        Ok(Pipeline { pipeline, layout, bind_point: vk::PipelineBindPoint::COMPUTE, clipped: Clipped::Nothing })
    }

    /// A graphics pipeline for dynamic rendering.
    pub fn graphics_pipeline(&self, name: &str, d: &GraphicsDesc) -> Result<Pipeline> {
        self.owned().created.push(name.to_string());
        if !self.makes_pipelines() {
            return Ok(Pipeline { pipeline: vk::Pipeline::null(), layout: vk::PipelineLayout::null(), bind_point: vk::PipelineBindPoint::GRAPHICS, clipped: clipped(d) });
        }
        // Every stage's words first (hot reload may compile them), so a failure leaks no module.
        let (vw, fw, gw) = (self.shader_words(d.vert)?, self.shader_words(d.frag)?, self.shader_words(d.geom)?);
        let d = &GraphicsDesc { vert: &vw, frag: &fw, geom: &gw, ..d.clone() };
        let mut stages_all = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        if !d.geom.is_empty() {
            stages_all |= vk::ShaderStageFlags::GEOMETRY;
        }
        let layout = self.layout(name, d.slots, d.push_constant_bytes, stages_all)?;
        let vert = self.module(d.vert)?;
        let frag = if d.frag.is_empty() { vk::ShaderModule::null() } else { self.module(d.frag)? };
        let geom = if d.geom.is_empty() { vk::ShaderModule::null() } else { self.module(d.geom)? };
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vert).name(c"main")];
        if !d.geom.is_empty() {
            stages.push(vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::GEOMETRY).module(geom).name(c"main"));
        }
        if !d.frag.is_empty() {
            stages.push(vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(frag).name(c"main"));
        }
        let vb = [vk::VertexInputBindingDescription { binding: 0, stride: d.vertex_stride, input_rate: vk::VertexInputRate::VERTEX }];
        let attrs: Vec<_> = d
            .attributes
            .iter()
            .map(|&(location, format, offset)| vk::VertexInputAttributeDescription { location, binding: 0, format, offset })
            .collect();
        let mut vertex = vk::PipelineVertexInputStateCreateInfo::default();
        if d.vertex_stride > 0 {
            vertex = vertex.vertex_binding_descriptions(&vb).vertex_attribute_descriptions(&attrs);
        }
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(d.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let (raster, multisample, depth) = fixed_state(d);
        let opaque = vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA);
        let blends: Vec<_> = d.color_formats.iter().map(|_| d.blend.unwrap_or(opaque)).collect();
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blends);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(d.color_formats)
            .depth_attachment_format(d.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .flags(super::executables::capture_flags(self))
            .push_next(&mut rendering)];
        // SAFETY: every pointer in `info` outlives the call; modules are destroyed afterwards.
        let result = unsafe { self.device.create_graphics_pipelines(vk::PipelineCache::null(), &info, None) };
        unsafe {
            self.device.destroy_shader_module(vert, None);
            for m in [frag, geom] {
                if m != vk::ShaderModule::null() {
                    self.device.destroy_shader_module(m, None);
                }
            }
        }
        let pipeline = result.map_err(|(_, e)| vk_err("vkCreateGraphicsPipelines")(e))?[0];
        self.owned().pipelines.insert(pipeline, name.to_string());
        self.set_name(pipeline, name);
        let words = [(vk::ShaderStageFlags::VERTEX, d.vert), (vk::ShaderStageFlags::GEOMETRY, d.geom), (vk::ShaderStageFlags::FRAGMENT, d.frag)];
        let present: Vec<_> = words.into_iter().filter(|(_, w)| !w.is_empty()).collect();
        super::executables::record(self, name, pipeline, vk::PipelineBindPoint::GRAPHICS, &present)?;
        Ok(Pipeline { pipeline, layout, bind_point: vk::PipelineBindPoint::GRAPHICS, clipped: clipped(d) })
    }

    /// A clamp-to-edge sampler (`linear` filtering or nearest).
    pub fn sampler(&self, linear: bool) -> Result<vk::Sampler> {
        self.sampler_with(linear, vk::SamplerAddressMode::CLAMP_TO_EDGE, vk::SamplerAddressMode::CLAMP_TO_EDGE)
    }

    /// A sampler from a full create info (glTF samplers), owned by the context like the others.
    pub fn sampler_from(&self, info: &vk::SamplerCreateInfo) -> Result<vk::Sampler> {
        if self.is_null() {
            return Ok(vk::Sampler::null());
        }
        // SAFETY: valid create info; destroyed on drop.
        let s = unsafe { self.device.create_sampler(info, None) }.map_err(vk_err("vkCreateSampler"))?;
        self.owned().samplers.push(s);
        Ok(s)
    }

    /// A linear sampler that repeats in u and v (tiling detail maps).
    pub fn tiling_sampler(&self) -> Result<vk::Sampler> {
        self.sampler_with(true, vk::SamplerAddressMode::REPEAT, vk::SamplerAddressMode::REPEAT)
    }

    /// A depth-comparison sampler for shadow maps (LESS_OR_EQUAL, linear: 2×2 PCF per tap).
    pub fn shadow_sampler(&self) -> Result<vk::Sampler> {
        if self.is_null() {
            return Ok(vk::Sampler::null());
        }
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL);
        // SAFETY: valid create info; destroyed on drop.
        let s = unsafe { self.device.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))?;
        self.owned().samplers.push(s);
        Ok(s)
    }

    /// A linear sampler for equirectangular maps: u wraps around, v clamps at the poles.
    pub fn equirect_sampler(&self) -> Result<vk::Sampler> {
        self.sampler_with(true, vk::SamplerAddressMode::REPEAT, vk::SamplerAddressMode::CLAMP_TO_EDGE)
    }

    fn sampler_with(&self, linear: bool, address_u: vk::SamplerAddressMode, address_v: vk::SamplerAddressMode) -> Result<vk::Sampler> {
        if self.is_null() {
            return Ok(vk::Sampler::null());
        }
        let filter = if linear { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .address_mode_u(address_u)
            .address_mode_v(address_v)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: valid create info; destroyed on drop.
        let s = unsafe { self.device.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))?;
        self.owned().samplers.push(s);
        Ok(s)
    }
}

/// The rasterization, multisample and depth states a description asks for (they hold no
/// pointers).
fn fixed_state(d: &GraphicsDesc) -> (vk::PipelineRasterizationStateCreateInfo<'static>, vk::PipelineMultisampleStateCreateInfo<'static>, vk::PipelineDepthStencilStateCreateInfo<'static>) {
    let (bias_constant, bias_slope) = d.depth_bias.unwrap_or((0.0, 0.0));
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .depth_bias_enable(d.depth_bias.is_some())
        .depth_bias_constant_factor(bias_constant)
        .depth_bias_slope_factor(bias_slope)
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(d.cull)
        // Meshes wind counter-clockwise seen from outside (glTF). camera::perspective_vk
        // flips y into Vulkan's y-down clip space, and Vulkan's facing test is written for
        // y-down framebuffer coordinates, so the glTF winding stays counter-clockwise.
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(d.samples);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(d.depth_test)
        .depth_write_enable(d.depth_write)
        .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
    (raster, multisample, depth)
}

/// What a graphics pipeline hands the clipper: a geometry shader's declared output primitive
/// (its SPIR-V `OutputPoints` / `OutputLineStrip` / `OutputTriangleStrip` execution mode)
/// where it has one, else the input topology's.
fn clipped(d: &GraphicsDesc) -> Clipped {
    const OP_EXECUTION_MODE: u32 = 16;
    const OUTPUT_POINTS: u32 = 27;
    const OUTPUT_LINE_STRIP: u32 = 28;
    if !d.geom.is_empty() {
        // Instructions after the 5-word header: word count in the high half, opcode in the low.
        let mut at = 5;
        while let Some(&w) = d.geom.get(at) {
            let (count, op) = ((w >> 16) as usize, w & 0xffff);
            if op == OP_EXECUTION_MODE && matches!(d.geom.get(at + 2), Some(&OUTPUT_POINTS | &OUTPUT_LINE_STRIP)) {
                return Clipped::PointsOrLines;
            }
            at += count.max(1);
        }
        return Clipped::Triangles;
    }
    use vk::PrimitiveTopology as T;
    match d.topology {
        T::TRIANGLE_LIST | T::TRIANGLE_STRIP | T::TRIANGLE_FAN | T::TRIANGLE_LIST_WITH_ADJACENCY | T::TRIANGLE_STRIP_WITH_ADJACENCY | T::PATCH_LIST => Clipped::Triangles,
        _ => Clipped::PointsOrLines,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_reaches_the_clipper_follows_the_topology_or_the_geometry_shaders_output() {
        let (vert, frag) = (whiteout_spirv::get("sky/sky.vert").unwrap(), whiteout_spirv::get("sky/sky.frag").unwrap());
        let d = GraphicsDesc::new(vert, frag);
        assert_eq!(clipped(&d), Clipped::Triangles);
        for t in [vk::PrimitiveTopology::POINT_LIST, vk::PrimitiveTopology::LINE_LIST, vk::PrimitiveTopology::LINE_STRIP] {
            assert_eq!(clipped(&GraphicsDesc { topology: t, ..d.clone() }), Clipped::PointsOrLines, "{t:?}");
        }
        // The wrinkle geometry shader takes triangles and emits points (`layout(points) out`).
        let geom = whiteout_spirv::get("cloth/wrinkle.geom").unwrap();
        assert_eq!(clipped(&GraphicsDesc { geom, ..d.clone() }), Clipped::PointsOrLines);
    }
}
