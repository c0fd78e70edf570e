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
            let caps = surface
                .loader
                .get_physical_device_surface_capabilities(self.physical, surface.surface)
                .map_err(vk_err("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))?;
            let formats = surface
                .loader
                .get_physical_device_surface_formats(self.physical, surface.surface)
                .map_err(vk_err("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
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
            let loader = ash::khr::swapchain::Device::new(&self.instance, &self.device);
            let old_handle = old.as_ref().map_or(vk::SwapchainKHR::null(), |o| o.swapchain);
            let info = vk::SwapchainCreateInfoKHR::default()
                .surface(surface.surface)
                .min_image_count(count)
                .image_format(format.format)
                .image_color_space(format.color_space)
                .image_extent(extent)
                .image_array_layers(1)
                .image_usage(vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::COLOR_ATTACHMENT)
                .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
                .pre_transform(caps.current_transform)
                .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
                .present_mode(vk::PresentModeKHR::FIFO)
                .clipped(true)
                .old_swapchain(old_handle);
            let swapchain = loader.create_swapchain(&info, None).map_err(vk_err("vkCreateSwapchainKHR"))?;
            if let Some(old) = old {
                self.destroy_swapchain(old);
            }
            let images = loader.get_swapchain_images(swapchain).map_err(vk_err("vkGetSwapchainImagesKHR"))?;
            for (i, image) in images.iter().enumerate() {
                self.set_name(*image, &format!("swapchain[{i}]"));
            }
            let render_done = images.iter().map(|_| self.semaphore()).collect::<Result<Vec<_>>>()?;
            Ok(Swapchain { loader, swapchain, images, format: format.format, extent, render_done })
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
