//! The one access table.
//!
//! Every use of a resource by a pass is declared as an [`Access`]. The kind alone determines
//! the synchronization2 stage mask, access mask, image layout, whether it writes, and which
//! usage flags the resource must be created with. Barrier generation, usage inference and
//! validation all read [`Access::info`]; nothing else in the crate hard-codes a stage or layout.
#![deny(unsafe_code)]

use ash::vk;

/// Shader stage that performs a shader access (sampled, storage or uniform).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    Vertex,
    Fragment,
    Compute,
}

impl Stage {
    /// The synchronization2 pipeline stage of this shader stage.
    pub const fn pipeline_stage(self) -> vk::PipelineStageFlags2 {
        match self {
            Stage::Vertex => vk::PipelineStageFlags2::VERTEX_SHADER,
            Stage::Fragment => vk::PipelineStageFlags2::FRAGMENT_SHADER,
            Stage::Compute => vk::PipelineStageFlags2::COMPUTE_SHADER,
        }
    }
}

/// How a pass uses a resource. See [`Access::info`] for the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Access {
    /// Render into a color attachment, overwriting it (load op Clear or DontCare).
    ColorAttachmentWrite,
    /// Blend onto or load the existing contents of a color attachment.
    ColorAttachmentReadWrite,
    /// Target of a dynamic-rendering MSAA resolve (`VkRenderingAttachmentInfo::resolveImageView`).
    ///
    /// Dynamic-rendering resolves happen in the COLOR_ATTACHMENT_OUTPUT stage with
    /// COLOR_ATTACHMENT_WRITE access (Vulkan spec, "Render Pass Load/Store/Resolve" for
    /// dynamic rendering). The RESOLVE stage belongs to `vkCmdResolveImage` only; using it here
    /// would leave the resolve write unsynchronized.
    ResolveWrite,
    /// Depth test and write.
    DepthAttachmentWrite,
    /// Depth test without write (read-only depth attachment).
    DepthAttachmentRead,
    /// Sampled image read through a sampler in the given stage.
    SampledRead(Stage),
    /// Storage image / storage buffer read.
    StorageRead(Stage),
    /// Storage image / storage buffer write that does not need the previous contents.
    StorageWrite(Stage),
    /// Storage read-modify-write (atomics, accumulation); reads the previous version.
    StorageReadWrite(Stage),
    /// Uniform buffer read. Buffers only.
    UniformRead(Stage),
    /// Source of a `vkCmdCopy*` command.
    TransferSrc,
    /// Destination of a `vkCmdCopy*` command.
    TransferDst,
    /// Source of `vkCmdBlitImage` (BLIT stage: the COPY stage does not cover blits).
    BlitSrc,
    /// Destination of `vkCmdBlitImage`.
    BlitDst,
    /// Destination of `vkCmdFillBuffer` / `vkCmdClearColorImage`. The stage is ALL_TRANSFER:
    /// the spec calls fill a "transfer" operation without naming a sub-stage, and validation
    /// files `vkCmdFillBuffer` under COPY while clears of images run in CLEAR.
    ClearDst,
    /// Vertex buffer bound with `vkCmdBindVertexBuffers`. Buffers only.
    VertexBuffer,
    /// Index buffer. Buffers only.
    IndexBuffer,
    /// Indirect draw or dispatch arguments. Buffers only.
    IndirectBuffer,
    /// Read by the host after the frame (readback). Buffers only; only valid as an import's
    /// `final_access`.
    HostRead,
    /// Swapchain image handed to the presentation engine. Images only; only valid as an
    /// import's `initial` or `final_access`. Stage and access are NONE: presentation is
    /// ordered by the semaphore, not by a pipeline stage.
    Present,
}

/// Which kind of resource an access applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Applies {
    Images,
    Buffers,
    Both,
}

/// One row of the access table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AccessInfo {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    /// Layout for images (depth-only layout for depth accesses; see [`Access::image_layout`]).
    pub layout: vk::ImageLayout,
    pub is_write: bool,
    /// Whether the access consumes the previous contents (so the write also reads the
    /// previous version). Plain reads are reads regardless of this flag.
    pub reads_previous: bool,
    pub image_usage: vk::ImageUsageFlags,
    pub buffer_usage: vk::BufferUsageFlags,
    pub applies: Applies,
    /// Usable by a pass (false for frame-boundary states: Present, HostRead).
    pub in_pass: bool,
}

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;
type L = vk::ImageLayout;
type IU = vk::ImageUsageFlags;
type BU = vk::BufferUsageFlags;

#[allow(clippy::too_many_arguments)]
const fn row(
    stage: S,
    access: A,
    layout: L,
    is_write: bool,
    reads_previous: bool,
    image_usage: IU,
    buffer_usage: BU,
    applies: Applies,
) -> AccessInfo {
    AccessInfo {
        stage,
        access,
        layout,
        is_write,
        reads_previous,
        image_usage,
        buffer_usage,
        applies,
        in_pass: true,
    }
}

impl Access {
    /// The access table.
    pub const fn info(self) -> AccessInfo {
        use Applies::*;
        const COLOR_OUT: S = S::COLOR_ATTACHMENT_OUTPUT;
        const TESTS: S = S::from_raw(
            S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw(),
        );
        match self {
            Access::ColorAttachmentWrite => row(
                COLOR_OUT,
                A::COLOR_ATTACHMENT_WRITE,
                L::COLOR_ATTACHMENT_OPTIMAL,
                true,
                false,
                IU::COLOR_ATTACHMENT,
                BU::empty(),
                Images,
            ),
            Access::ColorAttachmentReadWrite => row(
                COLOR_OUT,
                A::from_raw(A::COLOR_ATTACHMENT_READ.as_raw() | A::COLOR_ATTACHMENT_WRITE.as_raw()),
                L::COLOR_ATTACHMENT_OPTIMAL,
                true,
                true,
                IU::COLOR_ATTACHMENT,
                BU::empty(),
                Images,
            ),
            Access::ResolveWrite => row(
                COLOR_OUT,
                A::COLOR_ATTACHMENT_WRITE,
                L::COLOR_ATTACHMENT_OPTIMAL,
                true,
                false,
                IU::COLOR_ATTACHMENT,
                BU::empty(),
                Images,
            ),
            Access::DepthAttachmentWrite => row(
                TESTS,
                A::from_raw(
                    A::DEPTH_STENCIL_ATTACHMENT_READ.as_raw()
                        | A::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
                ),
                L::DEPTH_ATTACHMENT_OPTIMAL,
                true,
                false,
                IU::DEPTH_STENCIL_ATTACHMENT,
                BU::empty(),
                Images,
            ),
            Access::DepthAttachmentRead => row(
                TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                L::DEPTH_READ_ONLY_OPTIMAL,
                false,
                false,
                IU::DEPTH_STENCIL_ATTACHMENT,
                BU::empty(),
                Images,
            ),
            Access::SampledRead(s) => row(
                s.pipeline_stage(),
                A::SHADER_SAMPLED_READ,
                L::SHADER_READ_ONLY_OPTIMAL,
                false,
                false,
                IU::SAMPLED,
                BU::empty(),
                Images,
            ),
            Access::StorageRead(s) => row(
                s.pipeline_stage(),
                A::SHADER_STORAGE_READ,
                L::GENERAL,
                false,
                false,
                IU::STORAGE,
                BU::STORAGE_BUFFER,
                Both,
            ),
            Access::StorageWrite(s) => row(
                s.pipeline_stage(),
                A::SHADER_STORAGE_WRITE,
                L::GENERAL,
                true,
                false,
                IU::STORAGE,
                BU::STORAGE_BUFFER,
                Both,
            ),
            Access::StorageReadWrite(s) => row(
                s.pipeline_stage(),
                A::from_raw(A::SHADER_STORAGE_READ.as_raw() | A::SHADER_STORAGE_WRITE.as_raw()),
                L::GENERAL,
                true,
                true,
                IU::STORAGE,
                BU::STORAGE_BUFFER,
                Both,
            ),
            Access::UniformRead(s) => row(
                s.pipeline_stage(),
                A::UNIFORM_READ,
                L::UNDEFINED,
                false,
                false,
                IU::empty(),
                BU::UNIFORM_BUFFER,
                Buffers,
            ),
            Access::TransferSrc => row(
                S::COPY,
                A::TRANSFER_READ,
                L::TRANSFER_SRC_OPTIMAL,
                false,
                false,
                IU::TRANSFER_SRC,
                BU::TRANSFER_SRC,
                Both,
            ),
            Access::TransferDst => row(
                S::COPY,
                A::TRANSFER_WRITE,
                L::TRANSFER_DST_OPTIMAL,
                true,
                false,
                IU::TRANSFER_DST,
                BU::TRANSFER_DST,
                Both,
            ),
            Access::BlitSrc => row(
                S::BLIT,
                A::TRANSFER_READ,
                L::TRANSFER_SRC_OPTIMAL,
                false,
                false,
                IU::TRANSFER_SRC,
                BU::empty(),
                Images,
            ),
            Access::BlitDst => row(
                S::BLIT,
                A::TRANSFER_WRITE,
                L::TRANSFER_DST_OPTIMAL,
                true,
                false,
                IU::TRANSFER_DST,
                BU::empty(),
                Images,
            ),
            Access::ClearDst => row(
                S::ALL_TRANSFER,
                A::TRANSFER_WRITE,
                L::TRANSFER_DST_OPTIMAL,
                true,
                false,
                IU::TRANSFER_DST,
                BU::TRANSFER_DST,
                Both,
            ),
            Access::VertexBuffer => row(
                S::VERTEX_ATTRIBUTE_INPUT,
                A::VERTEX_ATTRIBUTE_READ,
                L::UNDEFINED,
                false,
                false,
                IU::empty(),
                BU::VERTEX_BUFFER,
                Buffers,
            ),
            Access::IndexBuffer => row(
                S::INDEX_INPUT,
                A::INDEX_READ,
                L::UNDEFINED,
                false,
                false,
                IU::empty(),
                BU::INDEX_BUFFER,
                Buffers,
            ),
            Access::IndirectBuffer => row(
                S::DRAW_INDIRECT,
                A::INDIRECT_COMMAND_READ,
                L::UNDEFINED,
                false,
                false,
                IU::empty(),
                BU::INDIRECT_BUFFER,
                Buffers,
            ),
            Access::HostRead => AccessInfo {
                in_pass: false,
                ..row(
                    S::HOST,
                    A::HOST_READ,
                    L::UNDEFINED,
                    false,
                    false,
                    IU::empty(),
                    BU::empty(),
                    Buffers,
                )
            },
            Access::Present => AccessInfo {
                in_pass: false,
                ..row(
                    S::NONE,
                    A::NONE,
                    L::PRESENT_SRC_KHR,
                    false,
                    false,
                    IU::empty(),
                    BU::empty(),
                    Images,
                )
            },
        }
    }

    /// Layout for an image with the given aspect. Depth accesses on a depth+stencil format use
    /// the combined DEPTH_STENCIL layouts, because the depth-only layouts would leave the
    /// stencil aspect in an unspecified state.
    pub fn image_layout(self, aspect: vk::ImageAspectFlags) -> vk::ImageLayout {
        let layout = self.info().layout;
        if aspect.contains(vk::ImageAspectFlags::STENCIL) {
            match layout {
                L::DEPTH_ATTACHMENT_OPTIMAL => L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                L::DEPTH_READ_ONLY_OPTIMAL => L::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
                other => other,
            }
        } else {
            layout
        }
    }

    /// Whether this access is a depth attachment access (needs a depth format).
    pub const fn is_depth_attachment(self) -> bool {
        matches!(self, Access::DepthAttachmentWrite | Access::DepthAttachmentRead)
    }

    /// Whether this access is a color attachment or resolve access (needs a color format).
    pub const fn is_color_attachment(self) -> bool {
        matches!(
            self,
            Access::ColorAttachmentWrite | Access::ColorAttachmentReadWrite | Access::ResolveWrite
        )
    }

    /// The shader stage of a shader access, if any.
    pub const fn shader_stage(self) -> Option<Stage> {
        match self {
            Access::SampledRead(s)
            | Access::StorageRead(s)
            | Access::StorageWrite(s)
            | Access::StorageReadWrite(s)
            | Access::UniformRead(s) => Some(s),
            _ => None,
        }
    }
}

/// Every access bit that writes memory. Used to split a combined access mask into the part a
/// later barrier must make available (writes) and the part that only needs visibility (reads).
pub const WRITE_ACCESS: vk::AccessFlags2 = vk::AccessFlags2::from_raw(
    vk::AccessFlags2::SHADER_WRITE.as_raw()
        | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::TRANSFER_WRITE.as_raw()
        | vk::AccessFlags2::HOST_WRITE.as_raw()
        | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
);

/// The write bits of an access mask.
pub fn write_part(a: vk::AccessFlags2) -> vk::AccessFlags2 {
    a & WRITE_ACCESS
}

/// The read bits of an access mask.
pub fn read_part(a: vk::AccessFlags2) -> vk::AccessFlags2 {
    a & !WRITE_ACCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Access; 22] = [
        Access::ColorAttachmentWrite,
        Access::ColorAttachmentReadWrite,
        Access::ResolveWrite,
        Access::DepthAttachmentWrite,
        Access::DepthAttachmentRead,
        Access::SampledRead(Stage::Fragment),
        Access::StorageRead(Stage::Compute),
        Access::StorageWrite(Stage::Compute),
        Access::StorageReadWrite(Stage::Compute),
        Access::UniformRead(Stage::Vertex),
        Access::TransferSrc,
        Access::TransferDst,
        Access::BlitSrc,
        Access::BlitDst,
        Access::ClearDst,
        Access::VertexBuffer,
        Access::IndexBuffer,
        Access::IndirectBuffer,
        Access::HostRead,
        Access::Present,
        Access::SampledRead(Stage::Compute),
        Access::StorageWrite(Stage::Fragment),
    ];

    #[test]
    fn write_flag_matches_write_bits_in_access_mask() {
        for a in ALL {
            let i = a.info();
            assert_eq!(i.is_write, !write_part(i.access).is_empty(), "{a:?}");
        }
    }

    #[test]
    fn resolve_write_uses_color_output_not_resolve_stage() {
        let i = Access::ResolveWrite.info();
        assert_eq!(i.stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
        assert!(!i.stage.contains(vk::PipelineStageFlags2::RESOLVE));
    }

    #[test]
    fn depth_layouts_switch_to_depth_stencil_for_stencil_formats() {
        let ds = vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL;
        assert_eq!(
            Access::DepthAttachmentWrite.image_layout(ds),
            vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
        );
        assert_eq!(
            Access::DepthAttachmentRead.image_layout(vk::ImageAspectFlags::DEPTH),
            vk::ImageLayout::DEPTH_READ_ONLY_OPTIMAL
        );
    }

    #[test]
    fn image_accesses_have_a_layout_and_buffer_only_accesses_do_not() {
        for a in ALL {
            let i = a.info();
            match i.applies {
                Applies::Images | Applies::Both => {
                    assert_ne!(i.layout, vk::ImageLayout::UNDEFINED, "{a:?}")
                }
                Applies::Buffers => assert_eq!(i.layout, vk::ImageLayout::UNDEFINED, "{a:?}"),
            }
        }
    }
}
