//! `forward`'s glTF metallic-roughness materials. The textures
//! (`geometry::textured`, mips generated on the GPU at upload) are imported into the frame graph
//! under their debug names, read in the fragment stage; each textured part is drawn through
//! the textured pipeline (`forward/textured.*`) with its material block and five textures.
//! The shadow map and the cube capture draw the parts' plain vertices (the capture with the
//! material's mean albedo: it draws no textures).
#![deny(unsafe_code)]
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::draw::TexturedDraw;
use crate::error::Result;
use crate::frame_state::FrameGraph;
use crate::geometry::textured::{TEXTURED_ATTRIBUTES, TEXTURED_STRIDE};
use crate::geometry::SceneGeometry;
use crate::seam::Bound;
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, ImageHandle, ImageImport, ResourceId, Stage};

/// The textured pipeline: the forward lit state with the textured vertex layout and the
/// material's bindings (6: block; 7–11: textures).
pub fn pipeline(ctx: &Context, hdr_format: vk::Format, shadowed: bool) -> Result<Pipeline> {
    let vf = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let sampled = |binding| SlotDesc { binding, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT };
    let mut slots = vec![SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vf }, sampled(2), SlotDesc { binding: 6, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::FRAGMENT }];
    slots.extend((7..12).map(sampled));
    let mut defines = Vec::new();
    if shadowed {
        defines.push(("SHADOW", "1"));
        slots.push(sampled(1));
    }
    let frag = ctx.compile_shader("forward/textured.frag", &defines)?;
    let formats = [hdr_format];
    let lit = crate::draw::lit_desc(whiteout_spirv::get("forward/textured.vert")?, &frag, &formats, &slots);
    let desc = GraphicsDesc { vertex_stride: TEXTURED_STRIDE, attributes: &TEXTURED_ATTRIBUTES, ..lit };
    ctx.graphics_pipeline("forward.textured", &desc)
}

/// The frame's view of the scene's materials: each texture's graph id and sampler, each
/// material's block and texture indices.
#[derive(Clone, Default)]
pub struct Imported {
    textures: Vec<(ResourceId, vk::Sampler)>,
    materials: Vec<(vk::Buffer, [usize; 5])>,
}

/// Imports every texture (read-only, sampled in the fragment stage) and binds it through
/// `binds`; returns the handles (for the pass to declare) and the frame's view.
pub fn import(g: &mut FrameGraph, binds: &mut Vec<(ResourceId, Bound)>, geometry: &SceneGeometry) -> (Vec<ImageHandle>, Imported) {
    let t = &geometry.textured;
    let read = Access::SampledRead(Stage::Fragment);
    let import = ImageImport { initial: Some(read), final_access: read, read_only: true };
    let handles: Vec<ImageHandle> = t
        .textures
        .iter()
        .map(|tex| {
            let h = g.import_image(&tex.name, tex.image.desc.clone(), import);
            binds.push((h.id(), Bound::Image { image: tex.image.image, view: tex.image.view }));
            h
        })
        .collect();
    let imported = Imported {
        textures: handles.iter().zip(&t.textures).map(|(h, tex)| (h.id(), tex.sampler)).collect(),
        materials: t.materials.iter().map(|m| (m.block.buffer, m.textures)).collect(),
    };
    (handles, imported)
}

impl Imported {
    /// A textured draw's bindings after the frame's `base` (uniforms, light map) and before
    /// the shadow map, and how many there are.
    pub fn bindings(&self, d: &TexturedDraw, base: [Binding; 2], shadow: Option<Binding>) -> ([Binding; 9], usize) {
        let (block, textures) = self.materials[d.material];
        let tex = |k: usize| {
            let (image, sampler) = self.textures[textures[k]];
            Binding::Sampled { binding: 7 + k as u32, image, sampler }
        };
        let b = [base[0], base[1], Binding::ExternalUniform { binding: 6, buffer: block }, tex(0), tex(1), tex(2), tex(3), tex(4), shadow.unwrap_or(base[0])];
        (b, if shadow.is_some() { 9 } else { 8 })
    }
}
