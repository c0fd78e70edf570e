//! The display encode (linear HDR → clamped sRGB 8-bit) and the passes that take a finished
//! frame off the GPU: readback for captures, blit for the swapchain.
//!
//! `encode_srgb_f64` is the CPU twin of `glsl/display/encode_srgb.comp`.
#![deny(unsafe_code)]
use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::Result;
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, PassKind, Stage};

pub const LDR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// IEC 61966-2-1 sRGB encoding of a linear value, clamped to [0, 1]; NaN encodes as 0.
pub fn encode_srgb_f64(x: f64) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    let x = x.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// One RGBA8 texel as the encode pass should write it (round to nearest, alpha 255).
pub fn encode_pixel_f64(rgb: [f64; 3]) -> [u8; 4] {
    let q = |x: f64| (encode_srgb_f64(x) * 255.0).round() as u8;
    [q(rgb[0]), q(rgb[1]), q(rgb[2]), 255]
}

pub struct Display {
    encode: Pipeline,
    sampler: vk::Sampler,
}

impl Display {
    pub fn destroy(self, ctx: &Context) {
        self.release(ctx);
    }

    /// Gives the pipeline and sampler back to the context (by reference, for owners that free
    /// the rest on `Drop`).
    pub fn release(&self, ctx: &Context) {
        ctx.release_pipeline(&self.encode);
        ctx.release_sampler(self.sampler);
    }

    pub fn new(ctx: &Context) -> Result<Self> {
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::COMPUTE },
            SlotDesc { binding: 1, ty: vk::DescriptorType::STORAGE_IMAGE, stages: vk::ShaderStageFlags::COMPUTE },
        ];
        let encode = ctx.compute_pipeline("display.encode_srgb", whiteout_spirv::get("display/encode_srgb.comp")?, &slots, 0)?;
        Ok(Display { encode, sampler: ctx.sampler(false)? })
    }

    /// Adds `encode_srgb`: HDR in, RGBA8 (sRGB-encoded values in a UNORM image) out.
    pub fn add_encode(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32) -> ImageHandle {
        let mut ldr = g.create_image("ldr", ImageDesc::new_2d(LDR_FORMAT, width, height));
        let (pipeline, sampler, hdr_id, ldr_id) = (self.encode, self.sampler, hdr.id(), ldr.id());
        let mut pass = g.add_pass("encode_srgb", PassKind::Compute);
        pass.read_image(hdr, Access::SampledRead(Stage::Compute));
        pass.write_image(&mut ldr, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(
                &pipeline,
                &[Binding::Sampled { binding: 0, image: hdr_id, sampler }, Binding::StorageImage { binding: 1, image: ldr_id }],
            );
            ctx.dispatch(width.div_ceil(8), height.div_ceil(8), 1);
        });
        ldr
    }
}

/// A transfer pass `name` copying `src` into `dst` (images of one description).
pub fn add_image_copy(g: &mut FrameGraph, name: &str, src: &ImageHandle, dst: &mut ImageHandle) {
    let (from, to) = (src.id(), dst.id());
    let mut pass = g.add_pass(name, PassKind::Transfer);
    pass.read_image(src, Access::TransferSrc);
    pass.write_image(dst, Access::TransferDst);
    pass.record(move |c| c.copy_image(from, to));
}

/// Adds a transfer pass copying `image` into the (imported, host-visible) `buffer`.
pub fn add_readback(g: &mut FrameGraph, name: &str, image: &ImageHandle, buffer: &mut BufferHandle) {
    let (image_id, buffer_id) = (image.id(), buffer.id());
    let mut pass = g.add_pass(name, PassKind::Transfer);
    pass.read_image(image, Access::TransferSrc);
    pass.write_buffer(buffer, Access::TransferDst);
    pass.record(move |ctx| ctx.copy_image_to_buffer(image_id, buffer_id));
}

/// Adds a transfer pass copying a graph buffer into the (imported, host-visible) `buffer`.
pub fn add_buffer_readback(g: &mut FrameGraph, name: &str, src: &BufferHandle, buffer: &mut BufferHandle) {
    let (s, d) = (src.id(), buffer.id());
    let mut pass = g.add_pass(name, PassKind::Transfer);
    pass.read_buffer(src, Access::TransferSrc);
    pass.write_buffer(buffer, Access::TransferDst);
    pass.record(move |ctx| ctx.copy_buffer(s, d));
}

/// Adds the pass that blits the encoded frame onto the (imported) swapchain image.
pub fn add_present_blit(g: &mut FrameGraph, ldr: &ImageHandle, swapchain: &mut ImageHandle) {
    let (src, dst) = (ldr.id(), swapchain.id());
    let mut pass = g.add_pass("present_blit", PassKind::Transfer);
    pass.read_image(ldr, Access::BlitSrc);
    pass.write_image(swapchain, Access::BlitDst);
    pass.record(move |ctx| ctx.blit(src, dst));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_encode_matches_the_standard_at_its_knee_and_ends() {
        assert_eq!(encode_srgb_f64(0.0), 0.0);
        assert!((encode_srgb_f64(1.0) - 1.0).abs() < 1e-12);
        // Both branches meet at the knee to within the rounding of the standard's constants.
        let k = 0.0031308;
        assert!((12.92 * k - (1.055 * f64::powf(k, 1.0 / 2.4) - 0.055)).abs() < 1e-6);
        assert_eq!(encode_pixel_f64([0.5, 0.5, 0.5])[0], 188);
    }

    #[test]
    fn srgb_encode_maps_nan_and_inf_to_the_display_range() {
        assert_eq!(encode_pixel_f64([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]), [0, 255, 0, 255]);
    }
}

/// How a host readback buffer is imported: written by the frame, read by the host after it.
pub fn readback_import() -> rendergraph::BufferImport {
    rendergraph::BufferImport { initial: None, final_access: rendergraph::Access::HostRead, read_only: false }
}


