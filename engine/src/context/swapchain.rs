//! Window surface and swapchain (FIFO). Out-of-date and suboptimal swapchains are reported to
//! the caller, which recreates them.
use super::device::{Context, ContextDesc};
use crate::error::{vk_err, EngineError, Result};
use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};

pub struct Surface {
    loader: ash::khr::surface::Instance,
    pub surface: vk::SurfaceKHR,
}

pub struct Swapchain {
    loader: ash::khr::swapchain::Device,
    pub swapchain: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// One per image, signalled by the frame's submission and waited on by its present.
    pub render_done: Vec<vk::Semaphore>,
}

/// What acquiring an image gave.
pub enum Acquired {
    Image { index: u32, suboptimal: bool },
    OutOfDate,
}

fn window_err(e: impl std::fmt::Display) -> EngineError {
    EngineError::Window(e.to_string())
}

/// What the frame does to a swapchain image: the display image is copied into it (transfer)
/// and the overlay may draw on it (colour attachment).
const SWAPCHAIN_USAGE: vk::ImageUsageFlags =
    vk::ImageUsageFlags::from_raw(vk::ImageUsageFlags::TRANSFER_DST.as_raw() | vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw());

/// The swapchain's settings, chosen from what the surface supports.
#[derive(Debug, PartialEq)]
struct Pick {
    format: vk::SurfaceFormatKHR,
    extent: vk::Extent2D,
    count: u32,
    composite_alpha: vk::CompositeAlphaFlagsKHR,
}

/// Chooses the format, extent, image count and compositing from the surface's capabilities;
/// an error where the surface cannot take the frame's usage or offers nothing to choose.
fn pick(caps: &vk::SurfaceCapabilitiesKHR, formats: &[vk::SurfaceFormatKHR], width: u32, height: u32) -> Result<Pick> {
    if !caps.supported_usage_flags.contains(SWAPCHAIN_USAGE) {
        return Err(EngineError::Window(format!(
            "the surface's images support {:?}, and the frame needs {SWAPCHAIN_USAGE:?}",
            caps.supported_usage_flags
        )));
    }
    // The encode pass writes sRGB-encoded values, so a UNORM swapchain shows them as is.
    let format = formats
        .iter()
        .find(|f| f.format == vk::Format::B8G8R8A8_UNORM || f.format == vk::Format::R8G8B8A8_UNORM)
        .or(formats.first())
        .copied()
        .ok_or_else(|| EngineError::Window("the surface offers no formats".into()))?;
    let extent = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D {
            width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    };
    let mut count = caps.min_image_count + 1;
    if caps.max_image_count > 0 {
        count = count.min(caps.max_image_count);
    }
    // Opaque where the compositor offers it (the frame's alpha is not coverage); otherwise
    // the first mode it has, in the order that best ignores alpha.
    let composite_alpha = [
        vk::CompositeAlphaFlagsKHR::OPAQUE,
        vk::CompositeAlphaFlagsKHR::INHERIT,
        vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
        vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
    ]
    .into_iter()
    .find(|&a| caps.supported_composite_alpha.contains(a))
    .ok_or_else(|| EngineError::Window("the surface supports no composite alpha mode".into()))?;
    Ok(Pick { format, extent, count, composite_alpha })
}

impl Context {
    /// A context whose instance can present to `window`, and the window's surface.
    pub fn with_window(desc: &ContextDesc, window: &(impl HasDisplayHandle + HasWindowHandle)) -> Result<(Context, Surface)> {
        let display = window.display_handle().map_err(window_err)?.as_raw();
        let handle = window.window_handle().map_err(window_err)?.as_raw();
        let exts = ash_window::enumerate_required_extensions(display).map_err(vk_err("enumerate_required_extensions"))?;
        let ctx = Context::new_with_instance_extensions(desc, exts)?;
        // SAFETY: the display and window handles are live for the duration of the call, and the
        // caller keeps the window alive for as long as the surface.
        let surface = unsafe { ash_window::create_surface(&ctx.entry, &ctx.instance, display, handle, None) }
            .map_err(vk_err("vkCreateSurfaceKHR"))?;
        let loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        // SAFETY: a live surface and physical device of this instance.
        let supported = unsafe { loader.get_physical_device_surface_support(ctx.physical, ctx.queue_family, surface) }
            .map_err(vk_err("vkGetPhysicalDeviceSurfaceSupportKHR"))?;
        if !supported {
            return Err(EngineError::Window(format!("{} cannot present to this window", ctx.device_name)));
        }
        Ok((ctx, Surface { loader, surface }))
    }

    /// Creates (or re-creates, retiring `old`) a FIFO swapchain of about `width`×`height`.
    pub fn swapchain(&self, surface: &Surface, width: u32, height: u32, old: Option<Swapchain>) -> Result<Swapchain> {
        // SAFETY: queries on a live surface; the old swapchain is retired by the create call
        // and destroyed after the device is idle.
        unsafe {
            // On any error below, the retired swapchain goes too (its caller gave it up).
            let retire = |old: Option<Swapchain>| {
                if let Some(o) = old {
                    self.destroy_swapchain(o);
                }
            };
            let chosen = surface
                .loader
                .get_physical_device_surface_capabilities(self.physical, surface.surface)
                .map_err(vk_err("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))
                .and_then(|caps| {
                    let formats = surface
                        .loader
                        .get_physical_device_surface_formats(self.physical, surface.surface)
                        .map_err(vk_err("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
                    Ok((caps, pick(&caps, &formats, width, height)?))
                });
            let (caps, pick) = match chosen {
                Ok(c) => c,
                Err(e) => {
                    retire(old);
                    return Err(e);
                }
            };
            let loader = ash::khr::swapchain::Device::new(&self.instance, &self.device);
            let old_handle = old.as_ref().map_or(vk::SwapchainKHR::null(), |o| o.swapchain);
            let info = vk::SwapchainCreateInfoKHR::default()
                .surface(surface.surface)
                .min_image_count(pick.count)
                .image_format(pick.format.format)
                .image_color_space(pick.format.color_space)
                .image_extent(pick.extent)
                .image_array_layers(1)
                .image_usage(SWAPCHAIN_USAGE)
                .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
                .pre_transform(caps.current_transform)
                .composite_alpha(pick.composite_alpha)
                .present_mode(vk::PresentModeKHR::FIFO)
                .clipped(true)
                .old_swapchain(old_handle);
            let created = loader.create_swapchain(&info, None).map_err(vk_err("vkCreateSwapchainKHR"));
            retire(old);
            let swapchain = created?;
            let mut sc = Swapchain { loader, swapchain, images: Vec::new(), format: pick.format.format, extent: pick.extent, render_done: Vec::new() };
            // A failure from here on destroys the new swapchain and what it has so far.
            let filled = (|| {
                sc.images = sc.loader.get_swapchain_images(swapchain).map_err(vk_err("vkGetSwapchainImagesKHR"))?;
                for (i, image) in sc.images.iter().enumerate() {
                    self.set_name(*image, &format!("swapchain[{i}]"));
                }
                for _ in 0..sc.images.len() {
                    sc.render_done.push(self.semaphore()?);
                }
                Ok(())
            })();
            match filled {
                Ok(()) => Ok(sc),
                Err(e) => {
                    self.destroy_swapchain(sc);
                    Err(e)
                }
            }
        }
    }

    pub fn acquire(&self, sc: &Swapchain, signal: vk::Semaphore) -> Result<Acquired> {
        // SAFETY: a live swapchain; `signal` is unsignalled (its last wait completed).
        match unsafe { sc.loader.acquire_next_image(sc.swapchain, u64::MAX, signal, vk::Fence::null()) } {
            Ok((index, suboptimal)) => Ok(Acquired::Image { index, suboptimal }),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(e) => Err(vk_err("vkAcquireNextImageKHR")(e)),
        }
    }

    /// Presents image `index`; returns true when the swapchain must be re-created.
    pub fn present(&self, sc: &Swapchain, index: u32) -> Result<bool> {
        let waits = [sc.render_done[index as usize]];
        let swapchains = [sc.swapchain];
        let indices = [index];
        let info = vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
        // SAFETY: the image was acquired and rendered by the submission that signals `waits`.
        match unsafe { sc.loader.queue_present(self.queue, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(true),
            Err(e) => Err(vk_err("vkQueuePresentKHR")(e)),
        }
    }

    pub fn destroy_swapchain(&self, sc: Swapchain) {
        let _ = self.wait_idle();
        for s in sc.render_done {
            self.destroy_semaphore(s);
        }
        // SAFETY: the device is idle, so no image of the swapchain is in use.
        unsafe { sc.loader.destroy_swapchain(sc.swapchain, None) };
    }

    pub fn destroy_surface(&self, s: Surface) {
        // SAFETY: every swapchain of the surface was destroyed before.
        unsafe { s.loader.destroy_surface(s.surface, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps() -> vk::SurfaceCapabilitiesKHR {
        vk::SurfaceCapabilitiesKHR {
            min_image_count: 2,
            max_image_count: 0,
            current_extent: vk::Extent2D { width: u32::MAX, height: u32::MAX },
            min_image_extent: vk::Extent2D { width: 1, height: 1 },
            max_image_extent: vk::Extent2D { width: 4096, height: 4096 },
            supported_usage_flags: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::COLOR_ATTACHMENT,
            supported_composite_alpha: vk::CompositeAlphaFlagsKHR::OPAQUE,
            ..Default::default()
        }
    }

    const UNORM: vk::SurfaceFormatKHR =
        vk::SurfaceFormatKHR { format: vk::Format::B8G8R8A8_UNORM, color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR };
    const SRGB: vk::SurfaceFormatKHR =
        vk::SurfaceFormatKHR { format: vk::Format::B8G8R8A8_SRGB, color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR };

    #[test]
    fn an_opaque_compositor_and_a_free_extent_give_opaque_and_the_clamped_size() {
        let p = pick(&caps(), &[SRGB, UNORM], 9000, 300).unwrap();
        assert_eq!(p.format, UNORM);
        assert_eq!(p.extent, vk::Extent2D { width: 4096, height: 300 });
        assert_eq!(p.count, 3);
        assert_eq!(p.composite_alpha, vk::CompositeAlphaFlagsKHR::OPAQUE);
    }

    #[test]
    fn a_compositor_without_opaque_gets_the_mode_it_has() {
        let mut c = caps();
        c.supported_composite_alpha = vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED | vk::CompositeAlphaFlagsKHR::INHERIT;
        c.max_image_count = 2;
        c.current_extent = vk::Extent2D { width: 640, height: 480 };
        let p = pick(&c, &[SRGB], 10, 10).unwrap();
        assert_eq!(p.composite_alpha, vk::CompositeAlphaFlagsKHR::INHERIT);
        assert_eq!((p.format, p.count, p.extent), (SRGB, 2, c.current_extent));
    }

    #[test]
    fn a_surface_without_transfer_dst_or_any_alpha_mode_is_an_error() {
        let mut c = caps();
        c.supported_usage_flags = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        let e = pick(&c, &[UNORM], 10, 10).unwrap_err().to_string();
        assert!(e.contains("TRANSFER_DST"), "{e}");
        let mut c = caps();
        c.supported_composite_alpha = vk::CompositeAlphaFlagsKHR::empty();
        assert!(pick(&c, &[UNORM], 10, 10).unwrap_err().to_string().contains("composite alpha"));
        assert!(pick(&caps(), &[], 10, 10).unwrap_err().to_string().contains("no formats"));
    }
}
