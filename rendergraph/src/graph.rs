//! Graph declaration: resources, passes and the accesses between them.
//!
//! Declaring records data only; every check happens in [`Graph::compile`], so that a mistake
//! becomes a named [`GraphError`] instead of a panic deep inside engine code.
#![deny(unsafe_code)]

use crate::access::Access;
use crate::error::GraphError;
use crate::hash::Fnv1a;
use crate::plan::Plan;
use crate::requirements::MemoryRequirements;
use crate::resource::{
    BufferDesc, BufferHandle, BufferImport, ImageDesc, ImageHandle, ImageImport, PassId, ResourceId,
};
use std::hash::{Hash, Hasher};

/// The pass's recording closure. The executor calls it once per execution with the pass's
/// command buffer context, which hands it the frame's state `F` (typed: the graph is
/// `Graph<F>`, so a pass cannot ask for another frame type).
pub type RecordFn<F> = dyn FnMut(&mut crate::executor::PassContext<'_, F>) + Send;

/// What a color or depth attachment starts with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadOp {
    Clear([f32; 4]),
    ClearDepth(f32),
    Load,
    DontCare,
}

impl Hash for LoadOp {
    fn hash<H: Hasher>(&self, state: &mut H) {
        match *self {
            LoadOp::Clear(c) => {
                state.write_u8(0);
                for v in c {
                    state.write_u32(v.to_bits());
                }
            }
            LoadOp::ClearDepth(d) => {
                state.write_u8(1);
                state.write_u32(d.to_bits());
            }
            LoadOp::Load => state.write_u8(2),
            LoadOp::DontCare => state.write_u8(3),
        }
    }
}

/// What kind of commands a pass records; decides which accesses it may declare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PassKind {
    /// Draws inside one dynamic-rendering instance.
    Raster,
    /// Dispatches (and copies outside a render pass).
    Compute,
    /// Copies only.
    Transfer,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ResourceDesc {
    Image(ImageDesc),
    Buffer(BufferDesc),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Import {
    pub initial: Option<Access>,
    pub final_access: Access,
    pub read_only: bool,
}

#[derive(Clone, Debug, Hash)]
pub(crate) struct ResourceDecl {
    pub name: String,
    pub desc: ResourceDesc,
    pub import: Option<Import>,
    pub exported: bool,
}

impl ResourceDecl {
    pub fn is_image(&self) -> bool {
        matches!(self.desc, ResourceDesc::Image(_))
    }

    pub fn image(&self) -> Option<&ImageDesc> {
        match &self.desc {
            ResourceDesc::Image(d) => Some(d),
            ResourceDesc::Buffer(_) => None,
        }
    }
}

/// Which handle type an access came through (a forged handle may point at the wrong kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum HandleKind {
    Image,
    Buffer,
}

/// One declared access, in call order.
#[derive(Clone, Copy, Debug, Hash)]
pub(crate) struct AccessDecl {
    pub resource: ResourceId,
    pub handle: HandleKind,
    pub access: Access,
    /// Handle version at the call: the version read, or the base a write builds on.
    pub version: u32,
    /// Declared through a write method (bumps the version).
    pub write: bool,
    /// The write also consumes `version` (blend, load, read-modify-write).
    pub reads_previous: bool,
}

#[derive(Clone, Copy, Debug, Hash)]
pub(crate) struct ColorSlot {
    pub resource: ResourceId,
    pub load: LoadOp,
}

#[derive(Clone, Copy, Debug, Hash)]
pub(crate) struct DepthSlot {
    pub resource: ResourceId,
    pub load: LoadOp,
    pub read_only: bool,
}

#[derive(Clone, Copy, Debug, Hash)]
pub(crate) struct ResolveDecl {
    pub source: ResourceId,
    pub target: ResourceId,
}

pub(crate) struct PassDecl {
    pub name: String,
    pub kind: PassKind,
    pub accesses: Vec<AccessDecl>,
    pub colors: Vec<ColorSlot>,
    pub depth: Vec<DepthSlot>,
    pub resolves: Vec<ResolveDecl>,
}

/// What a graph declares: its resources and passes, without the recording closures. Every
/// compiler phase reads only this.
#[derive(Default)]
pub struct Declarations {
    pub(crate) resources: Vec<ResourceDecl>,
    pub(crate) passes: Vec<PassDecl>,
}

/// A frame's render graph: declare resources and passes, then [`Graph::compile`]. `F` is the
/// per-frame state every pass closure reads through [`crate::executor::PassContext::frame`].
pub struct Graph<F = ()> {
    decls: Declarations,
    records: Vec<Option<Box<RecordFn<F>>>>,
}

impl<F> Default for Graph<F> {
    fn default() -> Self {
        Graph { decls: Declarations::default(), records: Vec::new() }
    }
}

impl<F> std::ops::Deref for Graph<F> {
    type Target = Declarations;
    fn deref(&self) -> &Declarations {
        &self.decls
    }
}

impl Graph<()> {
    /// A graph whose passes read no frame state (see [`Graph::typed`]).
    pub fn new() -> Self {
        Self::default()
    }
}

impl<F> Graph<F> {
    /// A graph whose passes read a frame state of type `F`.
    pub fn typed() -> Self {
        Self::default()
    }

    /// The declarations, for the compiler phases.
    pub fn declarations(&self) -> &Declarations {
        &self.decls
    }
}

impl std::fmt::Debug for Declarations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Graph")
            .field("resources", &self.resources.len())
            .field("passes", &self.passes.len())
            .finish()
    }
}

impl<F> Graph<F> {
    fn add_resource(&mut self, name: &str, desc: ResourceDesc, import: Option<Import>) -> ResourceId {
        let id = ResourceId(self.decls.resources.len() as u32);
        self.decls.resources.push(ResourceDecl { name: name.to_owned(), desc, import, exported: false });
        id
    }

    /// A transient image: created by the graph, memory aliased, undefined until first written.
    pub fn create_image(&mut self, name: &str, desc: ImageDesc) -> ImageHandle {
        ImageHandle { id: self.add_resource(name, ResourceDesc::Image(desc), None), version: 0 }
    }

    /// A transient buffer.
    pub fn create_buffer(&mut self, name: &str, desc: BufferDesc) -> BufferHandle {
        BufferHandle { id: self.add_resource(name, ResourceDesc::Buffer(desc), None), version: 0 }
    }

    /// An image owned outside the graph (swapchain, history). Version 0 is its incoming
    /// contents.
    pub fn import_image(&mut self, name: &str, desc: ImageDesc, import: ImageImport) -> ImageHandle {
        let import = Import {
            initial: import.initial,
            final_access: import.final_access,
            read_only: import.read_only,
        };
        ImageHandle { id: self.add_resource(name, ResourceDesc::Image(desc), Some(import)), version: 0 }
    }

    /// A buffer owned outside the graph (readback, persistent data).
    pub fn import_buffer(&mut self, name: &str, desc: BufferDesc, import: BufferImport) -> BufferHandle {
        let import = Import {
            initial: import.initial,
            final_access: import.final_access,
            read_only: import.read_only,
        };
        BufferHandle { id: self.add_resource(name, ResourceDesc::Buffer(desc), Some(import)), version: 0 }
    }

    fn export(&mut self, id: ResourceId) {
        if let Some(r) = self.decls.resources.get_mut(id.0 as usize) {
            r.exported = true;
        }
    }

    /// Mark an imported image as a frame output; passes that do not lead to an output are
    /// culled. Exporting a transient is reported by `compile`.
    pub fn export_image(&mut self, h: &ImageHandle) {
        self.export(h.id);
    }

    pub fn export_buffer(&mut self, h: &BufferHandle) {
        self.export(h.id);
    }

    /// Start declaring a pass. The pass exists from this call on, even if the builder is
    /// dropped without [`PassBuilder::record`].
    pub fn add_pass(&mut self, name: &str, kind: PassKind) -> PassBuilder<'_, F> {
        let id = PassId(self.decls.passes.len() as u32);
        self.records.push(None);
        self.decls.passes.push(PassDecl {
            name: name.to_owned(),
            kind,
            accesses: Vec::new(),
            colors: Vec::new(),
            depth: Vec::new(),
            resolves: Vec::new(),
        });
        PassBuilder { graph: self, id }
    }

    /// Validate, cull, order, place memory and compute barriers.
    pub fn compile(&self, reqs: &dyn MemoryRequirements) -> Result<Plan, GraphError> {
        crate::phases::compile(&self.decls, reqs)
    }

    /// Take a pass's recording closure out of the graph (the executor does this once).
    pub fn take_record(&mut self, p: PassId) -> Option<Box<RecordFn<F>>> {
        self.records.get_mut(p.0 as usize)?.take()
    }

    /// Graphviz DOT of the resource versions with the plan's culling, barriers and alias
    /// slots: the view that shows every placement, so tests compare plans through it.
    pub fn to_dot(&self, plan: &Plan) -> String {
        crate::dot::to_resource_dot(&self.decls, plan)
    }

    /// Graphviz DOT of `view` (the pass graph, or the resource versions of [`Self::to_dot`]).
    pub fn to_dot_view(&self, plan: &Plan, view: crate::dot::DotView) -> String {
        crate::dot::to_dot_view(&self.decls, plan, view)
    }
}

impl Declarations {
    /// Deterministic hash of everything that affects the plan: names, descriptions, imports,
    /// exports, accesses, attachments and their order. Closures are not part of the shape.
    /// Allocation-free, so a plan-cache hit costs only this walk.
    pub fn shape_hash(&self) -> u64 {
        let mut h = Fnv1a::default();
        self.resources.len().hash(&mut h);
        for r in &self.resources {
            r.hash(&mut h);
        }
        self.passes.len().hash(&mut h);
        for p in &self.passes {
            p.name.hash(&mut h);
            p.kind.hash(&mut h);
            p.accesses.hash(&mut h);
            p.colors.hash(&mut h);
            p.depth.hash(&mut h);
            p.resolves.hash(&mut h);
        }
        h.finish()
    }

    pub fn pass_count(&self) -> usize {
        self.passes.len()
    }

    pub fn resource_count(&self) -> usize {
        self.resources.len()
    }

    /// Name of a pass ("<unknown>" for an id from another graph).
    pub fn pass_name(&self, p: PassId) -> &str {
        self.passes.get(p.0 as usize).map_or("<unknown>", |p| p.name.as_str())
    }

    pub fn pass_kind(&self, p: PassId) -> Option<PassKind> {
        self.passes.get(p.0 as usize).map(|p| p.kind)
    }

    /// Name of a resource ("<unknown>" for an id from another graph).
    pub fn resource_name(&self, r: ResourceId) -> &str {
        self.resources.get(r.0 as usize).map_or("<unknown>", |r| r.name.as_str())
    }

    pub fn image_desc(&self, r: ResourceId) -> Option<&ImageDesc> {
        self.resources.get(r.0 as usize).and_then(|r| r.image())
    }

    pub fn buffer_desc(&self, r: ResourceId) -> Option<&BufferDesc> {
        match &self.resources.get(r.0 as usize)?.desc {
            ResourceDesc::Buffer(d) => Some(d),
            ResourceDesc::Image(_) => None,
        }
    }

    pub fn is_imported(&self, r: ResourceId) -> bool {
        self.resources.get(r.0 as usize).is_some_and(|r| r.import.is_some())
    }

    pub fn is_exported(&self, r: ResourceId) -> bool {
        self.resources.get(r.0 as usize).is_some_and(|r| r.exported)
    }

    /// `(initial, final_access, read_only)` of an imported resource.
    pub fn import_state(&self, r: ResourceId) -> Option<(Option<Access>, Access, bool)> {
        let i = self.resources.get(r.0 as usize)?.import?;
        Some((i.initial, i.final_access, i.read_only))
    }

}

/// Declares one pass's accesses. Dropping it without `record` keeps the pass, closure-less.
pub struct PassBuilder<'g, F = ()> {
    graph: &'g mut Graph<F>,
    id: PassId,
}

impl<'g, F> PassBuilder<'g, F> {
    pub fn id(&self) -> PassId {
        self.id
    }

    fn pass(&mut self) -> &mut PassDecl {
        &mut self.graph.decls.passes[self.id.0 as usize]
    }

    fn push(&mut self, resource: ResourceId, handle: HandleKind, access: Access, version: u32, write: bool) {
        let reads_previous = write && access.info().reads_previous;
        self.push_with(AccessDecl { resource, handle, access, version, write, reads_previous });
    }

    fn push_with(&mut self, decl: AccessDecl) {
        self.pass().accesses.push(decl);
    }

    pub fn read_image(&mut self, h: &ImageHandle, access: Access) {
        self.push(h.id, HandleKind::Image, access, h.version, false);
    }

    /// Write a new version of `h`. `StorageReadWrite` and `ColorAttachmentReadWrite` also read
    /// the previous version.
    pub fn write_image(&mut self, h: &mut ImageHandle, access: Access) {
        self.push(h.id, HandleKind::Image, access, h.version, true);
        h.version = h.version.wrapping_add(1);
    }

    pub fn read_buffer(&mut self, h: &BufferHandle, access: Access) {
        self.push(h.id, HandleKind::Buffer, access, h.version, false);
    }

    pub fn write_buffer(&mut self, h: &mut BufferHandle, access: Access) {
        self.push(h.id, HandleKind::Buffer, access, h.version, true);
        h.version = h.version.wrapping_add(1);
    }

    /// Bind `h` as the next color attachment slot. `Load` blends onto the previous version
    /// (ColorAttachmentReadWrite); anything else overwrites it (ColorAttachmentWrite).
    pub fn color_attachment(&mut self, h: &mut ImageHandle, load: LoadOp) {
        let access = if load == LoadOp::Load {
            Access::ColorAttachmentReadWrite
        } else {
            Access::ColorAttachmentWrite
        };
        let resource = h.id;
        self.write_image(h, access);
        self.pass().colors.push(ColorSlot { resource, load });
    }

    /// Resolve color attachment `msaa` (AVERAGE) into `target` at the end of the pass.
    pub fn resolve_into(&mut self, msaa: &ImageHandle, target: &mut ImageHandle) {
        let source = msaa.id;
        let resource = target.id;
        self.write_image(target, Access::ResolveWrite);
        self.pass().resolves.push(ResolveDecl { source, target: resource });
    }

    /// Bind `h` as the depth attachment with depth test and write. `Load` keeps the previous
    /// version's depth (so it is read).
    pub fn depth_attachment(&mut self, h: &mut ImageHandle, load: LoadOp) {
        let resource = h.id;
        self.push_with(AccessDecl {
            resource,
            handle: HandleKind::Image,
            access: Access::DepthAttachmentWrite,
            version: h.version,
            write: true,
            reads_previous: load == LoadOp::Load,
        });
        h.version = h.version.wrapping_add(1);
        self.pass().depth.push(DepthSlot { resource, load, read_only: false });
    }

    /// Bind `h` as a read-only depth attachment (depth test, no write).
    pub fn depth_read_only(&mut self, h: &ImageHandle) {
        self.read_image(h, Access::DepthAttachmentRead);
        self.pass().depth.push(DepthSlot { resource: h.id, load: LoadOp::Load, read_only: true });
    }

    /// Attach the recording closure and finish the pass.
    pub fn record(self, f: impl FnMut(&mut crate::executor::PassContext<'_, F>) + Send + 'static) -> PassId {
        self.graph.records[self.id.0 as usize] = Some(Box::new(f));
        self.id
    }
}
