//! What each live pass declares it touches, in bytes: every resource it reads or writes, whole
//! (all mips, layers and MSAA samples, tightly packed), once per direction. This is the memory
//! input of a model (`whiteout gpu-model`), not a measurement: a pass that reads a corner of a
//! texture, or whose reads a cache holds, moves less.
use crate::plan::Plan;
use crate::requirements::null_image_size;
use crate::ImageDesc;

/// One pass's declared traffic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassTraffic {
    pub read_bytes: u64,
    pub written_bytes: u64,
    /// Colour attachments of its rendering (resolve targets not counted).
    pub colour_attachments: u32,
}

/// Per live pass, in execution order: each use's resource size, counted once as read when the
/// pass reads it and once as written when it writes it.
pub(super) fn traffic(plan: &Plan, descs: &[Option<ImageDesc>], buffer_sizes: &[u64]) -> Vec<PassTraffic> {
    let size = |r: usize| descs.get(r).and_then(|d| d.as_ref()).map_or_else(|| buffer_sizes.get(r).copied().unwrap_or(0), null_image_size);
    plan.passes
        .iter()
        .map(|p| {
            let mut t = PassTraffic { colour_attachments: p.rendering.as_ref().map_or(0, |r| r.color.len() as u32), ..Default::default() };
            for u in &p.uses {
                let bytes = size(u.resource.0 as usize);
                if u.reads.is_some() {
                    t.read_bytes += bytes;
                }
                if u.writes.is_some() {
                    t.written_bytes += bytes;
                }
            }
            t
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Access, BufferDesc, BufferImport, Graph, LoadOp, NullDevice, PassKind, ResourceId, Stage};
    use ash::vk;

    #[test]
    fn a_pass_is_charged_each_resource_whole_once_per_direction() {
        let mut g: Graph = Graph::default();
        // 16 × 8 texels of 8 bytes (RGBA16F) at 4 samples: 4,096 bytes; the buffer 256.
        let mut msaa = g.create_image("msaa", ImageDesc::new_2d(vk::Format::R16G16B16A16_SFLOAT, 16, 8).samples(vk::SampleCountFlags::TYPE_4));
        let mut sums = g.import_buffer("sums", BufferDesc::new(256), BufferImport { initial: None, final_access: Access::HostRead, read_only: false });
        let mut draw = g.add_pass("draw", PassKind::Raster);
        draw.color_attachment(&mut msaa, LoadOp::Clear([0.0; 4]));
        let mut sum = g.add_pass("sum", PassKind::Compute);
        sum.read_image(&msaa, Access::SampledRead(Stage::Compute));
        sum.write_buffer(&mut sums, Access::StorageWrite(Stage::Compute));
        g.export_buffer(&sums);
        let plan = g.compile(&NullDevice).unwrap();
        let n = plan.resources.len() as u32;
        let descs: Vec<Option<ImageDesc>> = (0..n).map(|i| g.image_desc(ResourceId(i)).cloned()).collect();
        let sizes: Vec<u64> = (0..n).map(|i| g.buffer_desc(ResourceId(i)).map_or(0, |d| d.size)).collect();
        let t = traffic(&plan, &descs, &sizes);
        assert_eq!(t, vec![PassTraffic { read_bytes: 0, written_bytes: 4096, colour_attachments: 1 }, PassTraffic { read_bytes: 4096, written_bytes: 256, colour_attachments: 0 }]);
    }
}
