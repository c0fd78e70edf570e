//! GPU bitonic sort of `(key, value)` pairs, for back-to-front alpha blending of particles.
//!
//! The entries are `uvec2(key, value)` (std430, 8 bytes each) in a render-graph buffer of
//! `capacity` entries, a power of two ([`capacity_for`]); the caller pads past the particle
//! count with key 0. The result is DESCENDING by key: keys are f32 bit patterns of positive
//! view distances, which order like u32, so the farthest particle comes first and key-0
//! padding sinks to the end. Equal keys come out in no particular order, but always the same
//! one: the network's compare-exchanges do not depend on the data.
//!
//! One compute pass runs the classic network (k = 2 … n doubling, j = k/2 … 1 halving, partner
//! i ^ j, block direction from i & k) as consecutive dispatches separated by
//! `PassContext::compute_barrier`. The stages with j < [`BLOCK`] only compare entries within
//! aligned blocks of `BLOCK`, so where the capacity allows, `bitonic_local.comp` runs a whole
//! run of them in shared memory in one dispatch ([`schedule`]): log2 n = L needs
//! (L − 8)(L − 7)/2 dispatches instead of L(L + 1)/2 ([`dispatch_count`]).
//!
//! The CPU twins: [`sort_f64`] defines the expected order (keys descending, ties stable);
//! [`bitonic_cpu`] runs this module's exact network on the CPU, ties included.
use crate::frame_state::FrameGraph;
use crate::context::{Context, SlotDesc};
use crate::error::Result;
use ash::vk;
use rendergraph::executor::{Binding, PassContext, Pipeline};
use rendergraph::{Access, BufferHandle, PassKind, ResourceId, Stage};

/// Invocations per workgroup of both shaders.
pub const GROUP: u32 = 256;
/// Entries one `bitonic_local.comp` workgroup holds in shared memory (two per invocation).
pub const BLOCK: u32 = 2 * GROUP;
/// The smallest capacity: one entry (nothing to sort, no dispatch), so that an empty particle
/// system still has a valid (non-zero-sized) buffer.
pub const MIN_CAPACITY: u32 = 1;
/// The largest capacity: a global stage dispatches capacity / 512 workgroups, and Vulkan only
/// guarantees 65535 in x (2^25 entries would need 65536).
pub const MAX_CAPACITY: u32 = 1 << 24;
/// Bytes per entry (`uvec2`).
pub const ENTRY_BYTES: u64 = 8;

/// The push constants of both shaders, 16 bytes. `bitonic.comp` reads `k`, `j` and `pairs`;
/// `bitonic_local.comp` reads `k`, `j` and `k_end`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StagePush {
    /// Merge size (the stage's bitonic sequences are k long).
    pub k: u32,
    /// Compare distance.
    pub j: u32,
    /// Local variant: the last merge size it runs (inclusive).
    pub k_end: u32,
    /// Global variant: capacity / 2, the number of compare-exchange pairs.
    pub pairs: u32,
}

/// One dispatch of the sort.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dispatch {
    /// `bitonic.comp`: the single stage (k, j) over the whole array.
    Global { k: u32, j: u32 },
    /// `bitonic_local.comp`: the stages (k, j), (k, j/2) … (k, 1), then every stage of each
    /// merge 2k … k_end, all in shared memory. Always j < BLOCK.
    Local { k: u32, j: u32, k_end: u32 },
}

impl Dispatch {
    fn push(self, capacity: u32) -> StagePush {
        let pairs = capacity / 2;
        match self {
            Dispatch::Global { k, j } => StagePush { k, j, k_end: k, pairs },
            Dispatch::Local { k, j, k_end } => StagePush { k, j, k_end, pairs },
        }
    }

    fn groups(self, capacity: u32) -> u32 {
        match self {
            Dispatch::Global { .. } => (capacity / 2).div_ceil(GROUP),
            Dispatch::Local { .. } => capacity / BLOCK,
        }
    }
}

/// The capacity for `count` particles: the next power of two, at least [`MIN_CAPACITY`].
/// Panics above [`MAX_CAPACITY`].
pub fn capacity_for(count: u32) -> u32 {
    assert!(count <= MAX_CAPACITY, "{count} particles exceed the sort's capacity limit {MAX_CAPACITY}");
    count.max(MIN_CAPACITY).next_power_of_two()
}

/// The dispatches that sort `capacity` entries (a power of two), in order. With `local`, the
/// stages with j < BLOCK run in shared memory: one dispatch for k = 2 … BLOCK, then per merge
/// k ≥ 2·BLOCK the global stages j = k/2 … BLOCK and one local dispatch for the rest. Below
/// BLOCK entries there is no whole block, so every stage is global.
pub fn schedule(capacity: u32, local: bool) -> Vec<Dispatch> {
    check_capacity(capacity);
    let local = local && capacity >= BLOCK;
    let mut out = Vec::new();
    let mut k = 2;
    if local {
        out.push(Dispatch::Local { k: 2, j: 1, k_end: BLOCK });
        k = 2 * BLOCK;
    }
    while k <= capacity {
        let mut j = k / 2;
        while j >= 1 {
            if local && j < BLOCK {
                out.push(Dispatch::Local { k, j, k_end: k });
                break;
            }
            out.push(Dispatch::Global { k, j });
            j /= 2;
        }
        k *= 2;
    }
    out
}

/// How many dispatches [`schedule`] makes: with L = log2 capacity, L(L + 1)/2 stages when all
/// are global, (L − 8)(L − 7)/2 with the local variant once capacity ≥ BLOCK (L ≥ 9).
pub fn dispatch_count(capacity: u32, local: bool) -> usize {
    check_capacity(capacity);
    let l = capacity.trailing_zeros() as usize;
    if local && capacity >= BLOCK {
        (l - 8) * (l - 7) / 2
    } else {
        l * (l + 1) / 2
    }
}

fn check_capacity(capacity: u32) {
    assert!(
        capacity.is_power_of_two() && capacity <= MAX_CAPACITY,
        "sort capacity {capacity} must be a power of two in {MIN_CAPACITY}..={MAX_CAPACITY}"
    );
}

/// The expected result: descending by key. Stable, but the GPU need not keep the input order
/// of equal keys, so compare keys exactly and values only as a key-consistent permutation.
pub fn sort_f64(entries: &mut [[u32; 2]]) {
    entries.sort_by(|a, b| b[0].cmp(&a[0]));
}

/// The GPU's network run on the CPU: the same compare-exchanges in the same order, so the
/// output equals the GPU's bit for bit, equal keys included. `entries.len()` must be a power
/// of two.
pub fn bitonic_cpu(entries: &mut [[u32; 2]]) {
    let n = entries.len() as u32;
    check_capacity(n);
    let mut k = 2;
    while k <= n {
        let mut j = k / 2;
        while j >= 1 {
            stage_cpu(entries, k, j);
            j /= 2;
        }
        k *= 2;
    }
}

/// One stage (k, j), as `bitonic.comp` does it per pair.
fn stage_cpu(entries: &mut [[u32; 2]], k: u32, j: u32) {
    for t in 0..entries.len() as u32 / 2 {
        let low = t & (j - 1);
        let i = ((t - low) << 1) | low;
        compare_exchange(entries, i, i | j, k);
    }
}

/// Orders entries i < p for the block of size k that holds i: descending where i & k == 0.
/// Strict comparisons, so equal keys never move.
fn compare_exchange(entries: &mut [[u32; 2]], i: u32, p: u32, k: u32) {
    let (a, b) = (entries[i as usize][0], entries[p as usize][0]);
    let descending = i & k == 0;
    if (descending && a < b) || (!descending && a > b) {
        entries.swap(i as usize, p as usize);
    }
}

/// The compute pipelines of the sort (one per shader).
pub struct BitonicSort {
    global: Pipeline,
    local: Pipeline,
    /// Whether `add_pass` uses the shared-memory variant for the stages with j < BLOCK (on by
    /// default; off runs every stage globally, for comparison). Both give identical output.
    pub use_local: bool,
}

impl BitonicSort {
    pub fn new(ctx: &Context) -> Result<Self> {
        let slots = [SlotDesc { binding: 0, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE }];
        let push_bytes = std::mem::size_of::<StagePush>() as u32;
        let global = ctx.compute_pipeline("particles.bitonic", whiteout_spirv::get("particles/bitonic.comp")?, &slots, push_bytes)?;
        let local = match whiteout_spirv::get("particles/bitonic_local.comp") {
            Ok(words) => ctx.compute_pipeline("particles.bitonic_local", words, &slots, push_bytes),
            Err(e) => Err(e.into()),
        };
        let local = match local {
            Ok(p) => p,
            Err(e) => {
                ctx.release_pipeline(&global);
                return Err(e);
            }
        };
        Ok(BitonicSort { global, local, use_local: true })
    }

    /// Releases the pipelines; the GPU must be done with every pass that used them.
    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.global);
        ctx.release_pipeline(&self.local);
    }

    /// Adds one compute pass that sorts `entries` (at least `capacity` entries; `capacity` a
    /// power of two) descending by key, in place. Capacity 1 records no dispatch.
    pub fn add_pass(&self, g: &mut FrameGraph, name: &str, entries: &mut BufferHandle, capacity: u32) {
        check_capacity(capacity);
        if let Some(desc) = g.buffer_desc(entries.id()) {
            assert!(desc.size >= capacity as u64 * ENTRY_BYTES, "{name}: buffer of {} bytes is smaller than {capacity} entries", desc.size);
        }
        let commands = commands(capacity, self.use_local);
        let pipelines = [self.global, self.local];
        let buffer = entries.id();
        let mut pass = g.add_pass(name, PassKind::Compute);
        pass.write_buffer(entries, Access::StorageReadWrite(Stage::Compute));
        pass.record(move |ctx| record(ctx, &commands, &pipelines, buffer));
    }
}

/// Which shader a dispatch runs (an index into `[global, local]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Variant {
    Global = 0,
    Local = 1,
}

/// The sort pass's commands in recording order, kept as data so that the barrier placement is
/// unit-tested: sync validation 1.3.239 does not report a missing barrier between two
/// dispatches that write the same storage buffer descriptor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Command {
    /// `PassContext::compute_barrier`: the previous dispatch's writes before the next one.
    Barrier,
    /// Bind the pipeline and push its descriptor (each pipeline has its own layout, so the
    /// descriptor is pushed again after every switch).
    Bind(Variant),
    Push(StagePush),
    Dispatch(u32),
}

fn commands(capacity: u32, local: bool) -> Vec<Command> {
    let mut out = Vec::new();
    let mut bound = None;
    for (n, d) in schedule(capacity, local).into_iter().enumerate() {
        if n > 0 {
            out.push(Command::Barrier);
        }
        let variant = match d {
            Dispatch::Global { .. } => Variant::Global,
            Dispatch::Local { .. } => Variant::Local,
        };
        if bound != Some(variant) {
            out.push(Command::Bind(variant));
            bound = Some(variant);
        }
        out.push(Command::Push(d.push(capacity)));
        out.push(Command::Dispatch(d.groups(capacity)));
    }
    out
}

fn record<F>(ctx: &mut PassContext<F>, commands: &[Command], pipelines: &[Pipeline; 2], buffer: ResourceId) {
    let mut current = &pipelines[0];
    for c in commands {
        match *c {
            Command::Barrier => ctx.compute_barrier(),
            Command::Bind(v) => {
                current = &pipelines[v as usize];
                ctx.bind_pipeline(current);
                ctx.push_bindings(current, &[Binding::StorageBuffer { binding: 0, buffer }]);
            }
            Command::Push(push) => ctx.push_constants(current, vk::ShaderStageFlags::COMPUTE, &push),
            Command::Dispatch(groups) => ctx.dispatch(groups, 1, 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::rng::XorShift64 as Rng;

    /// What the shaders do for each dispatch of `schedule`, on the CPU: `Global` as
    /// `bitonic.comp`, `Local` block by block with `bitonic_local.comp`'s own loop (so its
    /// "next merge starts at j = k" step is checked too).
    fn run_schedule(entries: &mut [[u32; 2]], dispatches: &[Dispatch]) {
        for &d in dispatches {
            match d {
                Dispatch::Global { k, j } => stage_cpu(entries, k, j),
                Dispatch::Local { k, j, k_end } => {
                    for block in entries.chunks_mut(BLOCK as usize).enumerate() {
                        local_block(block.1, block.0 as u32 * BLOCK, k, j, k_end);
                    }
                }
            }
        }
    }

    fn local_block(block: &mut [[u32; 2]], base: u32, k0: u32, j0: u32, k_end: u32) {
        assert!(j0 < BLOCK && k0 <= k_end);
        let (mut k, mut j) = (k0, j0);
        while k <= k_end {
            while j > 0 {
                for t in 0..GROUP {
                    let low = t & (j - 1);
                    let i = ((t - low) << 1) | low;
                    // Direction from the global index, as in the shader.
                    let descending = (base + i) & k == 0;
                    let (a, b) = (block[i as usize][0], block[(i | j) as usize][0]);
                    if (descending && a < b) || (!descending && a > b) {
                        block.swap(i as usize, (i | j) as usize);
                    }
                }
                j >>= 1;
            }
            j = k;
            k <<= 1;
        }
    }

    fn random_entries(rng: &mut Rng, n: usize) -> Vec<[u32; 2]> {
        (0..n as u32)
            .map(|i| {
                let key = match rng.next_u32() % 8 {
                    0 => 0,
                    1 => u32::MAX,
                    2 | 3 => rng.next_u32() % 16, // many duplicates
                    _ => rng.next_u32(),
                };
                [key, i]
            })
            .collect()
    }

    #[test]
    fn capacity_is_the_next_power_of_two_and_at_least_one() {
        assert_eq!(capacity_for(0), 1);
        assert_eq!(capacity_for(1), 1);
        assert_eq!(capacity_for(2), 2);
        assert_eq!(capacity_for(3), 4);
        assert_eq!(capacity_for(1000), 1024);
        assert_eq!(capacity_for(4096), 4096);
        assert_eq!(capacity_for(100_000), 131_072);
        assert_eq!(capacity_for(MAX_CAPACITY), MAX_CAPACITY);
    }

    #[test]
    #[should_panic(expected = "capacity limit")]
    fn counts_beyond_the_limit_are_refused() {
        capacity_for(MAX_CAPACITY + 1);
    }

    #[test]
    #[should_panic(expected = "power of two")]
    fn a_capacity_that_is_not_a_power_of_two_is_refused() {
        schedule(768, true);
    }

    #[test]
    fn dispatch_counts_follow_the_formulas() {
        for l in 0..=24u32 {
            let n = 1u32 << l;
            for local in [false, true] {
                assert_eq!(schedule(n, local).len(), dispatch_count(n, local), "capacity {n}, local {local}");
            }
        }
        assert_eq!(dispatch_count(1, true), 0);
        assert_eq!(dispatch_count(2, true), 1);
        assert_eq!(dispatch_count(256, true), 36);
        assert_eq!(dispatch_count(512, true), 1);
        assert_eq!(dispatch_count(1024, true), 3);
        assert_eq!(dispatch_count(131_072, true), 45);
        assert_eq!(dispatch_count(131_072, false), 153);
    }

    #[test]
    fn the_local_schedule_covers_exactly_the_global_stages() {
        // Expanding every local dispatch into its stages must give the global stage list.
        for l in 0..=20u32 {
            let n = 1u32 << l;
            let expand = |d: &Dispatch| -> Vec<(u32, u32)> {
                match *d {
                    Dispatch::Global { k, j } => vec![(k, j)],
                    Dispatch::Local { k, j, k_end } => {
                        let mut v = Vec::new();
                        let (mut k, mut j) = (k, j);
                        while k <= k_end {
                            while j > 0 {
                                v.push((k, j));
                                j /= 2;
                            }
                            j = k;
                            k *= 2;
                        }
                        v
                    }
                }
            };
            let global: Vec<_> = schedule(n, false).iter().flat_map(expand).collect();
            let local: Vec<_> = schedule(n, true).iter().flat_map(expand).collect();
            assert_eq!(local, global, "capacity {n}");
            assert!(schedule(n, true).iter().all(|d| !matches!(d, Dispatch::Local { j, .. } if *j >= BLOCK)));
        }
    }

    #[test]
    fn zero_one_inputs_prove_the_network_for_sixteen_entries() {
        // The 0-1 principle: a comparator network that sorts every 0/1 input sorts every input.
        for bits in 0u32..1 << 16 {
            let mut e: Vec<[u32; 2]> = (0..16).map(|i| [(bits >> i) & 1, i]).collect();
            bitonic_cpu(&mut e);
            assert!(e.windows(2).all(|w| w[0][0] >= w[1][0]), "input {bits:016b}: {e:?}");
        }
    }

    #[test]
    fn both_schedules_sort_like_the_twin_and_agree_with_bitonic_cpu() {
        let mut rng = Rng(0x5eed_b170_71c5_0a7d);
        for l in 0..=14u32 {
            let n = 1usize << l;
            let input = random_entries(&mut rng, n);
            let mut want = input.clone();
            sort_f64(&mut want);
            let mut network = input.clone();
            bitonic_cpu(&mut network);
            for local in [false, true] {
                let mut got = input.clone();
                run_schedule(&mut got, &schedule(n as u32, local));
                // Bit-identical to the plain network (tie order included), whichever variant.
                assert_eq!(got, network, "capacity {n}, local {local}");
            }
            let keys = |v: &[[u32; 2]]| v.iter().map(|e| e[0]).collect::<Vec<_>>();
            assert_eq!(keys(&network), keys(&want), "capacity {n}");
            let mut values: Vec<u32> = network.iter().map(|e| e[1]).collect();
            values.sort_unstable();
            assert!(values.iter().copied().eq(0..n as u32), "capacity {n}: values are not a permutation");
            assert!(network.iter().all(|e| input[e[1] as usize][0] == e[0]), "capacity {n}: a value left its key");
        }
    }

    #[test]
    fn pushes_and_group_counts_fit_the_shaders() {
        let n = 4096;
        for d in schedule(n, true) {
            let p = d.push(n);
            assert_eq!(p.pairs, n / 2);
            match d {
                Dispatch::Global { k, j } => {
                    assert_eq!((p.k, p.j), (k, j));
                    assert_eq!(d.groups(n) * GROUP, n / 2);
                }
                Dispatch::Local { k, j, k_end } => {
                    assert_eq!((p.k, p.j, p.k_end), (k, j, k_end));
                    assert_eq!(d.groups(n) * BLOCK, n);
                }
            }
        }
        // Fewer pairs than a workgroup: one group, the shader masks the rest.
        assert_eq!(Dispatch::Global { k: 2, j: 1 }.groups(4), 1);
        // The largest capacity stays within the guaranteed maxComputeWorkGroupCount[0].
        assert!(Dispatch::Global { k: 2, j: 1 }.groups(MAX_CAPACITY) <= 65535);
        assert_eq!(std::mem::size_of::<StagePush>(), 16);
    }

    #[test]
    fn every_dispatch_after_the_first_waits_on_a_barrier() {
        for capacity in [1, 2, 4, 256, 512, 1024, 131_072] {
            for local in [false, true] {
                let c = commands(capacity, local);
                let dispatches = c.iter().filter(|c| matches!(c, Command::Dispatch(_))).count();
                assert_eq!(dispatches, dispatch_count(capacity, local), "capacity {capacity}");
                // Exactly one barrier between consecutive dispatches, none before the first or
                // after the last (the graph's own barriers order the pass against others).
                let mut since_dispatch: Option<usize> = None;
                for cmd in &c {
                    match cmd {
                        Command::Barrier => *since_dispatch.as_mut().expect("barrier before the first dispatch") += 1,
                        Command::Dispatch(_) => {
                            assert!(since_dispatch.is_none_or(|b| b == 1), "capacity {capacity}, local {local}: {c:?}");
                            since_dispatch = Some(0);
                        }
                        _ => {}
                    }
                }
                assert_eq!(since_dispatch.unwrap_or(0), 0, "a barrier after the last dispatch");
                // Every dispatch has its push constants, after the bind it uses.
                for (i, cmd) in c.iter().enumerate() {
                    if matches!(cmd, Command::Dispatch(_)) {
                        assert!(matches!(c[i - 1], Command::Push(_)), "capacity {capacity}: {c:?}");
                    }
                }
                assert!(c.first().is_none_or(|f| matches!(f, Command::Bind(_))));
            }
        }
        // The local schedule switches shaders: global stages, then a local tail, per merge.
        let binds: Vec<_> = commands(2048, true).into_iter().filter(|c| matches!(c, Command::Bind(_))).collect();
        let (g, l) = (Command::Bind(Variant::Global), Command::Bind(Variant::Local));
        assert_eq!(binds, vec![l, g, l, g, l]);
    }
}
