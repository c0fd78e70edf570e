//! `forward`'s glTF metallic-roughness materials. The textures
//! (`geometry::textured`, mips generated on the GPU at upload) are imported into the frame graph
//! under their debug names (`seam::MaterialTextures`, shared with the cube capture); each
//! textured part is drawn through the textured pipeline (`forward/textured.*`) with its
//! material block and five textures. The shadow map draws the parts' plain vertices.
#![deny(unsafe_code)]
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::geometry::textured::{TEXTURED_ATTRIBUTES, TEXTURED_STRIDE};
use ash::vk;

/// The textured pipeline: the forward lit state with the textured vertex layout and the
/// material's bindings (6: block; 7–11: textures). `deformed`: the skinned parts' variant, on
/// the plain vertex layout (`forward/lit.vert`, `textured.frag` with DEFORMED).
pub fn pipeline(ctx: &Context, hdr_format: vk::Format, shadowed: bool, deformed: bool) -> Result<Pipeline> {
    let vf = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let sampled = |binding| SlotDesc { binding, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT };
    let mut slots = vec![SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vf }, sampled(2)];
    slots.extend(crate::seam::material_textures::slots(vk::ShaderStageFlags::FRAGMENT));
    let mut defines = Vec::new();
    if shadowed {
        defines.push(("SHADOW", "1"));
        slots.push(sampled(1));
    }
    if deformed {
        defines.push(("DEFORMED", "1"));
    }
    let frag = ctx.compile_shader("forward/textured.frag", &defines)?;
    let formats = [hdr_format];
    if deformed {
        let desc = crate::draw::lit_desc(whiteout_spirv::get("forward/lit.vert")?, &frag, &formats, &slots);
        return ctx.graphics_pipeline("forward.textured_deformed", &desc);
    }
    let lit = crate::draw::lit_desc(whiteout_spirv::get("forward/textured.vert")?, &frag, &formats, &slots);
    let desc = GraphicsDesc { vertex_stride: TEXTURED_STRIDE, attributes: &TEXTURED_ATTRIBUTES, ..lit };
    ctx.graphics_pipeline("forward.textured", &desc)
}
