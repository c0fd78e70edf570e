//! Lifetimes: first and last use of each resource in execution order, and the usage flags it
//! must be created with (the union over its live accesses, since aliasing needs the final
//! memory requirements before any resource exists).

use super::Validated;
use crate::graph::{Declarations, ResourceDesc};
use crate::plan::PlannedResource;
use crate::resource::PassId;
use ash::vk;

pub(crate) fn lifetimes(graph: &Declarations, v: &Validated, order: &[PassId]) -> Vec<PlannedResource> {
    let mut out: Vec<PlannedResource> = graph
        .resources
        .iter()
        .map(|r| {
            let (image_usage, buffer_usage) = match &r.desc {
                ResourceDesc::Image(d) => (d.usage, vk::BufferUsageFlags::empty()),
                ResourceDesc::Buffer(d) => (vk::ImageUsageFlags::empty(), d.usage),
            };
            PlannedResource {
                name: r.name.clone(),
                first_use: None,
                last_use: None,
                image_usage,
                buffer_usage,
                live: false,
                imported: r.import.is_some(),
            }
        })
        .collect();
    for (index, p) in order.iter().enumerate() {
        for u in &v.uses[p.0 as usize] {
            let r = &mut out[u.resource.0 as usize];
            r.first_use.get_or_insert(index);
            r.last_use = Some(index);
            r.live = true;
            r.image_usage |= u.image_usage;
            r.buffer_usage |= u.buffer_usage;
        }
    }
    out
}
