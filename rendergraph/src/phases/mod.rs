//! The compiler, one file per phase (AMD RPS's layout):
//! validate → cull → order → lifetimes → rendering → alias → barriers.
//!
//! Each phase reads the declaration plus the previous phases' results and returns plain data;
//! only this file knows the sequence.
#![deny(unsafe_code)]

pub(crate) mod alias;
pub(crate) mod barriers;
pub(crate) mod cull;
pub(crate) mod lifetimes;
pub(crate) mod order;
pub(crate) mod rendering;
pub mod stages;
pub(crate) mod validate;

use crate::error::GraphError;
use crate::graph::Declarations;
use crate::plan::{Plan, PlannedPass};
use crate::requirements::MemoryRequirements;
use crate::resource::{PassId, ResourceId};
use ash::vk;

/// One resource as one pass uses it, all of that pass's accesses to it merged.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PassUse {
    pub resource: ResourceId,
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
    pub reads: Option<u32>,
    pub writes: Option<u32>,
    pub image_usage: vk::ImageUsageFlags,
    pub buffer_usage: vk::BufferUsageFlags,
}

/// Who wrote one version of a resource and who read it.
#[derive(Clone, Debug, Default)]
pub(crate) struct VersionInfo {
    pub writer: Option<PassId>,
    pub readers: Vec<PassId>,
}

/// What validation establishes: merged uses per pass and the version history per resource.
pub(crate) struct Validated {
    /// Per pass (declaration order), one entry per resource in first-use order.
    pub uses: Vec<Vec<PassUse>>,
    /// Per resource, indexed by version.
    pub versions: Vec<Vec<VersionInfo>>,
}

pub(crate) fn compile(graph: &Declarations, reqs: &dyn MemoryRequirements) -> Result<Plan, GraphError> {
    let validated = validate::validate(graph)?;
    let live = cull::cull(graph, &validated);
    let order = order::order(graph, &validated, &live)?;
    let resources = lifetimes::lifetimes(graph, &validated, &order);
    let rendering = rendering::rendering(graph, &validated, &order, &live);
    let memory = alias::alias(graph, &resources, reqs);
    let barriers = barriers::barriers(graph, &validated, &order, &memory);

    let passes = order
        .iter()
        .zip(rendering)
        .zip(barriers.per_pass)
        .map(|((&id, rendering), barriers)| PlannedPass {
            id,
            name: graph.pass_name(id).to_owned(),
            kind: graph.passes[id.0 as usize].kind,
            barriers,
            rendering,
            uses: validated.uses[id.0 as usize].iter().map(|u| u.to_public()).collect(),
        })
        .collect();
    let culled: Vec<PassId> =
        (0..graph.passes.len() as u32).map(PassId).filter(|p| !live[p.0 as usize]).collect();
    let culled_names = culled.iter().map(|&p| graph.pass_name(p).to_owned()).collect();
    Ok(Plan {
        passes,
        culled,
        culled_names,
        resources,
        final_barriers: barriers.final_batch,
        memory,
        shape_hash: graph.shape_hash(),
    })
}

impl PassUse {
    fn to_public(self) -> crate::plan::ResourceUse {
        crate::plan::ResourceUse {
            resource: self.resource,
            stage: self.stage,
            access: self.access,
            layout: self.layout,
            reads: self.reads,
            writes: self.writes,
        }
    }
}
