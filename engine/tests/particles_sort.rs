//! The particle bitonic sort (`techniques::particles::sort`) on the GPU, under validation with
//! synchronization validation: keys against the CPU twin `sort_f64` exactly, values a
//! permutation that stays with its key, the tie order equal to the CPU run of the same network
//! (`bitonic_cpu`), both variants (shared-memory local stages and all-global) byte-identical,
//! repeated runs byte-identical, and f32 distance keys in descending float order.
//!
//! Each run is one graph: a transfer pass copies the entries from an imported host-visible
//! upload buffer into a graph buffer, the sort pass sorts it in place, and a readback copies
//! it into a host-visible buffer, so the graph plans every barrier around the sort.
mod support;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport, PassKind};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::compile;
use whiteout_engine::techniques::particles::sort::{bitonic_cpu, capacity_for, sort_f64, BitonicSort, ENTRY_BYTES};

use whiteout_engine::rng::XorShift64 as Rng;

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

fn assert_no_validation_messages(ctx: &Context) {
    let c = ctx.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "{:#?}", ctx.validation_messages());
}

/// Sorts `entries` (a power-of-two length) on the GPU and returns what the sort left.
fn gpu_sort(ctx: &Context, sort: &BitonicSort, entries: &[[u32; 2]]) -> Vec<[u32; 2]> {
    let capacity = entries.len() as u32;
    let size = capacity as u64 * ENTRY_BYTES;
    let upload = Buffer::with_data(ctx, "particle_sort_upload", vk::BufferUsageFlags::TRANSFER_SRC, entries).unwrap();
    let readback = Buffer::new(ctx, "particle_sort_readback", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    let mut g = FrameGraph::typed();
    let desc = || BufferDesc { size, usage: vk::BufferUsageFlags::empty() };
    // The host wrote the upload buffer before the submit, which makes those writes visible to
    // the device; the graph only ever reads it, as a copy source.
    let up_import = BufferImport { initial: Some(Access::TransferSrc), final_access: Access::TransferSrc, read_only: true };
    let up = g.import_buffer("particle_sort_upload", desc(), up_import);
    let mut sorted = g.create_buffer("particle_sort_entries", desc());
    let rb_import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut rb = g.import_buffer("particle_sort_readback", desc(), rb_import);
    let (src, dst) = (up.id(), sorted.id());
    let mut fill = g.add_pass("particle_sort_upload", PassKind::Transfer);
    fill.read_buffer(&up, Access::TransferSrc);
    fill.write_buffer(&mut sorted, Access::TransferDst);
    fill.record(move |ctx| ctx.copy_buffer(src, dst));
    sort.add_pass(&mut g, "particle_sort", &mut sorted, capacity);
    whiteout_engine::display::add_buffer_readback(&mut g, "readback_particle_sort", &sorted, &mut rb);
    g.export_buffer(&rb);

    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    exec.bind_buffer(up.id(), upload.buffer);
    exec.bind_buffer(rb.id(), readback.buffer);
    let frame = ctx.frame_slot("particle-sort-test").unwrap();
    ctx.begin_frame(&frame).unwrap();
    exec.record(&gpu, frame.cmd, &FrameParams::default().into()).unwrap();
    ctx.submit_frame(&frame, None, None).unwrap();
    ctx.wait_frame(&frame).unwrap();
    let bytes = readback.read_bytes().unwrap();
    ctx.destroy_frame_slot(frame);
    exec.destroy(&gpu, &mut ctx.allocator());
    readback.destroy(ctx);
    upload.destroy(ctx);
    let word = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    bytes[..size as usize].chunks_exact(8).map(|e| [word(&e[..4]), word(&e[4..])]).collect()
}

/// `count` entries with keys from `key` and value = index, padded to the capacity as the
/// caller does (key 0, values continuing the indices so every value is unique).
fn padded(count: u32, mut key: impl FnMut(u32) -> u32) -> Vec<[u32; 2]> {
    let capacity = capacity_for(count);
    (0..capacity).map(|i| [if i < count { key(i) } else { 0 }, i]).collect()
}

/// Keys mixing the extremes with many duplicates and arbitrary values.
fn mixed_key(rng: &mut Rng) -> u32 {
    match rng.next_u32() % 8 {
        0 => 0,
        1 => u32::MAX,
        2 | 3 => rng.next_u32() % 32,
        4 => 0x3f80_0000 + rng.next_u32() % 4, // a few near-equal floats' bit patterns
        _ => rng.next_u32(),
    }
}

/// The checks every GPU result passes: keys exactly the twin's; values a permutation of the
/// input's, each still beside its own key.
fn assert_sorted_like_the_twin(input: &[[u32; 2]], got: &[[u32; 2]], what: &str) {
    let mut want = input.to_vec();
    sort_f64(&mut want);
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (pos, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g[0], w[0], "{what}: key at {pos}");
    }
    let mut seen = vec![false; input.len()];
    for (pos, e) in got.iter().enumerate() {
        let v = e[1] as usize;
        assert!(v < input.len() && !seen[v], "{what}: value {v} at {pos} is not from the input or repeats");
        seen[v] = true;
        assert_eq!(input[v][0], e[0], "{what}: value {v} at {pos} left its key");
    }
}

#[test]
fn bitonic_sort_matches_the_cpu_sort() {
    let ctx = ctx();
    let mut sort = BitonicSort::new(&ctx).unwrap();
    let mut rng = Rng(0x0bad_5eed_1234_5678);
    for count in [1u32, 2, 3, 255, 1000, 4096, 100_000] {
        let input = padded(count, |_| mixed_key(&mut rng));
        sort.use_local = true;
        let got = gpu_sort(&ctx, &sort, &input);
        assert_sorted_like_the_twin(&input, &got, &format!("{count} entries"));
        // The tie order too is the network's: the CPU run of the same compare-exchanges.
        let mut network = input.clone();
        bitonic_cpu(&mut network);
        assert!(got == network, "{count} entries: GPU differs from bitonic_cpu");
        if count <= 4096 {
            // The all-global variant runs the same network in more dispatches.
            sort.use_local = false;
            assert!(gpu_sort(&ctx, &sort, &input) == got, "{count} entries: the global-only variant differs");
        }
    }
    let _ = ctx.wait_idle();
    sort.destroy(&ctx);
    assert_no_validation_messages(&ctx);
    support::finish_clean(ctx);
}

#[test]
fn sort_is_deterministic() {
    let ctx = ctx();
    let sort = BitonicSort::new(&ctx).unwrap();
    let mut rng = Rng(0xdede_7e27_0000_0001);
    // Few distinct keys, so nearly every comparison is a tie whose outcome must not vary.
    let input = padded(50_000, |_| rng.next_u32() % 8);
    let first = gpu_sort(&ctx, &sort, &input);
    let second = gpu_sort(&ctx, &sort, &input);
    assert!(first == second, "two runs of the same input differ");
    assert_sorted_like_the_twin(&input, &first, "deterministic run");
    let _ = ctx.wait_idle();
    sort.destroy(&ctx);
    assert_no_validation_messages(&ctx);
    support::finish_clean(ctx);
}

/// Positive f32s across the whole range: zero, subnormals, normals of every exponent, the
/// largest finite value and +Inf, with repeats.
fn positive_float(rng: &mut Rng) -> f32 {
    match rng.next_u32() % 10 {
        0 => 0.0,
        1 => f32::INFINITY,
        2 => f32::from_bits(1 + rng.next_u32() % 0x007f_ffff), // subnormal
        3 => [f32::MIN_POSITIVE, f32::MAX, 1.0, f32::from_bits(1)][rng.next_u32() as usize % 4],
        _ => f32::from_bits(rng.next_u32() % 0x7f80_0000), // any finite non-negative
    }
}

#[test]
fn f32_distance_keys_sort_in_descending_float_order() {
    let ctx = ctx();
    let sort = BitonicSort::new(&ctx).unwrap();
    let mut rng = Rng(0xf10a_7000_cafe_0042);
    let count = 5000;
    let distances: Vec<f32> = (0..count).map(|_| positive_float(&mut rng)).collect();
    let input = padded(count, |i| distances[i as usize].to_bits());
    let got = gpu_sort(&ctx, &sort, &input);
    // Far first: the keys read back as floats never increase, and equal the float sort.
    let floats: Vec<f32> = got.iter().map(|e| f32::from_bits(e[0])).collect();
    assert!(floats.windows(2).all(|w| w[0] >= w[1]), "not in descending float order");
    let mut want: Vec<f32> = distances.clone();
    want.resize(input.len(), 0.0); // the padding, key 0 = +0.0
    want.sort_by(|a, b| b.partial_cmp(a).unwrap());
    assert_eq!(floats.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), want.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
    assert_eq!(floats[0], f32::INFINITY, "+Inf is the farthest");
    assert!(floats.iter().any(|f| f.is_subnormal()), "the input had subnormals");
    assert_sorted_like_the_twin(&input, &got, "f32 keys");
    let _ = ctx.wait_idle();
    sort.destroy(&ctx);
    assert_no_validation_messages(&ctx);
    support::finish_clean(ctx);
}
