//! The glTF materials' textures (`geometry::textured`) as one frame's graph imports, shared by
//! every pass that samples them (`forward` and `cube_capture`): each texture is imported once,
//! read-only in the fragment stage, under its debug name.
#![deny(unsafe_code)]
use super::Bound;
use crate::context::SlotDesc;
use crate::frame_state::FrameGraph;
use crate::geometry::SceneGeometry;
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, ImageHandle, ImageImport, ResourceId, Stage};

/// The binding of a material's block; its five textures follow (`glsl/include/material.glsl`).
pub const BLOCK_BINDING: u32 = 6;

/// The pipeline slots [`MaterialTextures::bindings`] fills: the block (a uniform buffer) and
/// the five textures, visible to `stages`.
pub fn slots(stages: vk::ShaderStageFlags) -> [SlotDesc; 6] {
    let slot = |k: u32, ty| SlotDesc { binding: BLOCK_BINDING + k, ty, stages };
    let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
    [slot(0, vk::DescriptorType::UNIFORM_BUFFER), slot(1, sampled), slot(2, sampled), slot(3, sampled), slot(4, sampled), slot(5, sampled)]
}

/// The frame's view of the scene's materials: the imported textures (for passes to declare),
/// each texture's graph id and sampler, each material's block and texture indices.
#[derive(Default)]
pub struct MaterialTextures {
    pub handles: Vec<ImageHandle>,
    textures: Vec<(ResourceId, vk::Sampler)>,
    materials: Vec<(vk::Buffer, [usize; 5])>,
}

impl MaterialTextures {
    /// Imports every texture of `geometry` and binds it through `binds`.
    pub fn import(g: &mut FrameGraph, binds: &mut Vec<(ResourceId, Bound)>, geometry: &SceneGeometry) -> Self {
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
        MaterialTextures {
            textures: handles.iter().zip(&t.textures).map(|(h, tex)| (h.id(), tex.sampler)).collect(),
            materials: t.materials.iter().map(|m| (m.block.buffer, m.textures)).collect(),
            handles,
        }
    }

    /// The view a pass's recording keeps: the ids and samplers, without the handles.
    pub fn recorded(&self) -> MaterialTextures {
        MaterialTextures { handles: Vec::new(), textures: self.textures.clone(), materials: self.materials.clone() }
    }

    /// Material `material`'s block (binding 6) and its five textures (bindings 7–11).
    pub fn bindings(&self, material: usize) -> [Binding; 6] {
        let (block, textures) = self.materials[material];
        let tex = |k: usize| {
            let (image, sampler) = self.textures[textures[k]];
            Binding::Sampled { binding: BLOCK_BINDING + 1 + k as u32, image, sampler }
        };
        [Binding::ExternalUniform { binding: BLOCK_BINDING, buffer: block }, tex(0), tex(1), tex(2), tex(3), tex(4)]
    }
}
