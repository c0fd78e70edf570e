//! Property tests over random DAGs of passes on random transient and imported resources,
//! compiled with the null device. The expected dependencies, producers and live set are
//! computed here from the declarations, independently of the compiler.

mod support;

use proptest::prelude::*;
use rendergraph::access::read_part;
use rendergraph::vk;
use rendergraph::*;
use std::collections::BTreeSet;

#[derive(Clone, Copy, Debug)]
enum Res {
    Image { big: bool },
    Buffer,
    ImportedImage { exported: bool, has_contents: bool },
    ImportedBuffer { exported: bool },
}

#[derive(Clone, Debug)]
struct PassSpec {
    raster: bool,
    reads: Vec<usize>,
    writes: Vec<usize>,
}

fn res_strategy() -> impl Strategy<Value = Res> {
    prop_oneof![
        4 => any::<bool>().prop_map(|big| Res::Image { big }),
        2 => Just(Res::Buffer),
        1 => (any::<bool>(), any::<bool>()).prop_map(|(exported, has_contents)| Res::ImportedImage { exported, has_contents }),
        1 => any::<bool>().prop_map(|exported| Res::ImportedBuffer { exported }),
    ]
}

fn pass_strategy() -> impl Strategy<Value = PassSpec> {
    (
        any::<bool>(),
        prop::collection::vec(0usize..64, 0..4),
        prop::collection::vec(0usize..64, 1..3),
    )
        .prop_map(|(raster, reads, writes)| PassSpec { raster, reads, writes })
}

fn spec_strategy() -> impl Strategy<Value = (Vec<Res>, Vec<PassSpec>)> {
    (prop::collection::vec(res_strategy(), 1..12), prop::collection::vec(pass_strategy(), 1..24))
}

/// One declared access, as the test recorded it.
#[derive(Clone, Copy, Debug)]
struct Decl {
    pass: usize,
    resource: usize,
    read: Option<u32>,
    write: Option<u32>,
}

struct Built {
    graph: Graph,
    decls: Vec<Decl>,
    imported: Vec<bool>,
    exported: Vec<bool>,
    passes: usize,
}

enum Handle {
    Image(ImageHandle),
    Buffer(BufferHandle),
}

/// Builds a valid graph from the spec: reads only resources that have contents, and a
/// resource both read and written by a pass becomes one read-modify-write.
fn build(resources: &[Res], passes: &[PassSpec]) -> Built {
    let mut g = Graph::new();
    // Resource 0 is always an exported swapchain-like image, so the graph has an output.
    let all: Vec<Res> = std::iter::once(Res::ImportedImage { exported: true, has_contents: false })
        .chain(resources.iter().copied())
        .collect();
    let mut handles = Vec::new();
    let mut has_contents = Vec::new();
    let mut imported = Vec::new();
    let mut exported = Vec::new();
    for (i, r) in all.iter().enumerate() {
        let name = format!("r{i}");
        let (h, contents, imp, exp) = match *r {
            Res::Image { big } => {
                // One extent for all, so any set of them can be one pass's attachments.
                let format = if big { vk::Format::R32G32B32A32_SFLOAT } else { vk::Format::R16G16B16A16_SFLOAT };
                let desc = ImageDesc::new_2d(format, 64, 64);
                (Handle::Image(g.create_image(&name, desc)), false, false, false)
            }
            Res::Buffer => (Handle::Buffer(g.create_buffer(&name, BufferDesc::new(1000 + i as u64))), false, false, false),
            Res::ImportedImage { exported, has_contents } => {
                let initial = has_contents.then_some(Access::SampledRead(Stage::Compute));
                let import = ImageImport { initial, final_access: Access::SampledRead(Stage::Fragment), read_only: false };
                let desc = ImageDesc::new_2d(vk::Format::R16G16B16A16_SFLOAT, 64, 64);
                let h = g.import_image(&name, desc, import);
                if exported {
                    g.export_image(&h);
                }
                (Handle::Image(h), has_contents, true, exported)
            }
            Res::ImportedBuffer { exported } => {
                let import = BufferImport { initial: Some(Access::UniformRead(Stage::Compute)), final_access: Access::HostRead, read_only: false };
                let h = g.import_buffer(&name, BufferDesc::new(512), import);
                if exported {
                    g.export_buffer(&h);
                }
                (Handle::Buffer(h), true, true, exported)
            }
        };
        handles.push(h);
        has_contents.push(contents);
        imported.push(imp);
        exported.push(exp);
    }
    let n = all.len();
    let mut decls = Vec::new();
    for (pi, spec) in passes.iter().enumerate() {
        let writes: BTreeSet<usize> = spec.writes.iter().map(|w| w % n).collect();
        let reads: BTreeSet<usize> = spec.reads.iter().map(|r| r % n).filter(|r| has_contents[*r]).collect();
        let kind = if spec.raster { PassKind::Raster } else { PassKind::Compute };
        let stage = if spec.raster { Stage::Fragment } else { Stage::Compute };
        let mut p = g.add_pass(&format!("p{pi}"), kind);
        for &r in reads.iter().filter(|r| !writes.contains(r)) {
            let version = match &handles[r] {
                Handle::Image(h) => {
                    p.read_image(h, Access::SampledRead(stage));
                    h.version
                }
                Handle::Buffer(h) => {
                    p.read_buffer(h, Access::StorageRead(stage));
                    h.version
                }
            };
            decls.push(Decl { pass: pi, resource: r, read: Some(version), write: None });
        }
        for &r in &writes {
            let rmw = reads.contains(&r);
            let access = if rmw { Access::StorageReadWrite(stage) } else { Access::StorageWrite(stage) };
            let base = match &mut handles[r] {
                Handle::Image(h) => {
                    let base = h.version;
                    if spec.raster && !rmw {
                        p.color_attachment(h, LoadOp::Clear([0.0; 4]));
                    } else {
                        p.write_image(h, access);
                    }
                    base
                }
                Handle::Buffer(h) => {
                    let base = h.version;
                    p.write_buffer(h, access);
                    base
                }
            };
            decls.push(Decl { pass: pi, resource: r, read: rmw.then_some(base), write: Some(base + 1) });
            has_contents[r] = true;
        }
    }
    // The swapchain must be written last so it is an output with a producer.
    if let Handle::Image(h) = &mut handles[0] {
        let base = h.version;
        g.add_pass("present", PassKind::Raster).color_attachment(h, LoadOp::DontCare);
        decls.push(Decl { pass: passes.len(), resource: 0, read: None, write: Some(base + 1) });
    }
    Built { graph: g, decls, imported, exported, passes: passes.len() + 1 }
}

fn writer_of(b: &Built, r: usize, v: u32) -> Option<usize> {
    b.decls.iter().find(|d| d.resource == r && d.write == Some(v)).map(|d| d.pass)
}

/// Live passes: writers of exported resources and, transitively, the writers of what they read.
fn expected_live(b: &Built) -> Vec<bool> {
    let mut live = vec![false; b.passes];
    let mut stack: Vec<usize> = b.decls.iter().filter(|d| d.write.is_some() && b.exported[d.resource]).map(|d| d.pass).collect();
    while let Some(p) = stack.pop() {
        if std::mem::replace(&mut live[p], true) {
            continue;
        }
        for d in b.decls.iter().filter(|d| d.pass == p) {
            if let Some(w) = d.read.and_then(|v| writer_of(b, d.resource, v)) {
                stack.push(w);
            }
        }
    }
    live
}

/// (before, after) pairs: RAW, WAR and WAW between declared passes.
fn dependencies(b: &Built) -> Vec<(usize, usize)> {
    let mut deps = Vec::new();
    for d in &b.decls {
        if let Some(w) = d.read.and_then(|v| writer_of(b, d.resource, v)) {
            deps.push((w, d.pass));
        }
        if let Some(v) = d.write {
            for e in b.decls.iter().filter(|e| e.resource == d.resource && e.pass != d.pass) {
                if e.read == Some(v - 1) || e.write == Some(v - 1) {
                    deps.push((e.pass, d.pass));
                }
            }
        }
    }
    deps
}

fn use_of(plan: &Plan, index: usize, r: usize) -> ResourceUse {
    *plan.passes[index].uses.iter().find(|u| u.resource.0 as usize == r).expect("use recorded")
}

/// Barriers on `r` in batches (after, upto].
fn barriers_between(plan: &Plan, r: usize, after: usize, upto: usize) -> Vec<(vk::PipelineStageFlags2, vk::AccessFlags2, vk::PipelineStageFlags2, vk::AccessFlags2)> {
    let id = ResourceId(r as u32);
    let mut out = Vec::new();
    for p in &plan.passes[after + 1..=upto] {
        out.extend(p.barriers.images.iter().filter(|b| b.image == id).map(|b| (b.src_stage, b.src_access, b.dst_stage, b.dst_access)));
        out.extend(p.barriers.buffers.iter().filter(|b| b.buffer == id).map(|b| (b.src_stage, b.src_access, b.dst_stage, b.dst_access)));
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_graphs_compile_and_satisfy_every_invariant((resources, passes_spec) in spec_strategy()) {
        let b = build(&resources, &passes_spec);
        let plan = b.graph.compile(&NullDevice).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let position: Vec<Option<usize>> = (0..b.passes).map(|p| plan.position(PassId(p as u32))).collect();

        // Culling keeps exactly the ancestors of the outputs.
        let live = expected_live(&b);
        for p in 0..b.passes {
            prop_assert_eq!(position[p].is_some(), live[p], "pass p{} liveness", p);
        }
        let culled: Vec<usize> = (0..b.passes).filter(|&p| !live[p]).collect();
        prop_assert_eq!(plan.culled.iter().map(|p| p.0 as usize).collect::<Vec<_>>(), culled);

        // Order respects every dependency between live passes.
        for (before, after) in dependencies(&b) {
            if let (Some(x), Some(y)) = (position[before], position[after]) {
                prop_assert!(x < y, "p{} must run before p{}", before, after);
            }
        }

        // Every live read has a live producer that runs first, or is an imported version 0.
        for d in b.decls.iter().filter(|d| live[d.pass]) {
            let Some(v) = d.read else { continue };
            if v == 0 {
                prop_assert!(b.imported[d.resource], "r{} v0 read but not imported", d.resource);
            } else {
                let w = writer_of(&b, d.resource, v).expect("producer declared");
                prop_assert!(position[w].is_some() && position[w] < position[d.pass]);
            }
        }

        // No two aliased resources overlap in both time and memory.
        let placed: Vec<(usize, Placement)> = plan.memory.placements.iter().enumerate().filter_map(|(r, p)| p.map(|p| (r, p))).collect();
        for (i, &(ra, pa)) in placed.iter().enumerate() {
            prop_assert!(!b.imported[ra], "imported r{} placed", ra);
            prop_assert!(pa.offset + pa.size <= plan.memory.heaps[pa.heap].size);
            for &(rb, pb) in &placed[i + 1..] {
                let (a, c) = (&plan.resources[ra], &plan.resources[rb]);
                let time = a.first_use <= c.last_use && c.first_use <= a.last_use;
                let memory = pa.heap == pb.heap && pa.offset < pb.offset + pb.size && pb.offset < pa.offset + pa.size;
                prop_assert!(!(time && memory), "r{} and r{} overlap in time and memory", ra, rb);
            }
        }
        let t = plan.memory.transient_bytes;
        // Aliasing never costs more than placing each resource on its own aligned slot.
        let padded: u64 = placed.iter().map(|(_, p)| p.size.div_ceil(plan.memory.heaps[p.heap].alignment) * plan.memory.heaps[p.heap].alignment).sum();
        prop_assert!(t.peak_live <= t.aliased && t.aliased <= padded, "{:?} padded {}", t, padded);

        // Layouts: every barrier starts from the layout the image is in, and every use sees
        // the layout it declared; imports end in their final layout.
        let mut layout: Vec<vk::ImageLayout> = (0..plan.resources.len()).map(|r| {
            match b.graph.import_state(ResourceId(r as u32)) {
                Some((Some(a), _, _)) if b.graph.image_desc(ResourceId(r as u32)).is_some() => a.info().layout,
                _ => vk::ImageLayout::UNDEFINED,
            }
        }).collect();
        for p in &plan.passes {
            for ib in &p.barriers.images {
                prop_assert_eq!(ib.old_layout, layout[ib.image.0 as usize], "pass {}", &p.name);
                layout[ib.image.0 as usize] = ib.new_layout;
            }
            for u in p.uses.iter().filter(|u| b.graph.image_desc(u.resource).is_some()) {
                prop_assert_eq!(u.layout, layout[u.resource.0 as usize], "pass {}", &p.name);
            }
        }
        for ib in &plan.final_barriers.images {
            prop_assert_eq!(ib.old_layout, layout[ib.image.0 as usize]);
            layout[ib.image.0 as usize] = ib.new_layout;
        }
        for (r, &l) in layout.iter().enumerate() {
            let id = ResourceId(r as u32);
            if let (Some((_, fin, _)), Some(_)) = (b.graph.import_state(id), b.graph.image_desc(id)) {
                prop_assert_eq!(l, fin.info().layout);
            }
        }

        // Hazards: a barrier between the passes makes each live write visible to each live
        // read (RAW), and orders each write after the previous version's readers (WAR).
        for d in b.decls.iter().filter(|d| live[d.pass]) {
            let y = position[d.pass].unwrap();
            let u = use_of(&plan, y, d.resource);
            if let Some(w) = d.read.and_then(|v| writer_of(&b, d.resource, v)) {
                let x = position[w].unwrap();
                let ok = barriers_between(&plan, d.resource, x, y).iter().any(|&(_, _, ds, da)| {
                    ds.contains(u.stage) && da.contains(read_part(u.access))
                });
                prop_assert!(ok, "RAW r{}: p{} -> p{} unsynchronized", d.resource, w, d.pass);
            }
            if let Some(v) = d.write {
                for e in b.decls.iter().filter(|e| e.resource == d.resource && e.pass != d.pass && e.read == Some(v - 1) && live[e.pass]) {
                    let x = position[e.pass].unwrap();
                    let reader_stage = use_of(&plan, x, d.resource).stage;
                    let ok = barriers_between(&plan, d.resource, x, y).iter().any(|&(ss, _, _, _)| ss.contains(reader_stage));
                    prop_assert!(ok, "WAR r{}: p{} -> p{} unsynchronized", d.resource, e.pass, d.pass);
                }
            }
        }

        // Determinism: compiling again gives the same plan and the same DOT.
        let again = b.graph.compile(&NullDevice).unwrap();
        prop_assert_eq!(b.graph.to_dot(&plan), b.graph.to_dot(&again));
        prop_assert!(again == plan);

        // The pass graph and the timeline, read back, draw this plan; a second build of the
        // same graph draws the same bytes.
        let passes = b.graph.to_dot_view(&plan, DotView::Passes);
        support::checks::check_pass_dot(&plan, &passes).map_err(TestCaseError::fail)?;
        support::checks::check_timeline(&plan, &plan.timeline_svg()).map_err(TestCaseError::fail)?;
        let rebuilt = build(&resources, &passes_spec);
        let plan2 = rebuilt.graph.compile(&NullDevice).unwrap();
        prop_assert_eq!(rebuilt.graph.to_dot_view(&plan2, DotView::Passes), passes);
        prop_assert_eq!(plan2.timeline_svg(), plan.timeline_svg());
    }
}
