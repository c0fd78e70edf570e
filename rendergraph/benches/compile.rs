//! Compile time per pass (target: at most 10 µs per pass at 100 passes / 300 resources,
//! near n log n up to 1000), plan-cache hit cost, and the memory numbers of the synthetic
//! deferred frame (1080p, float16, 4× MSAA).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rendergraph::stages::{Stages, PHASES};
use rendergraph::{synthetic, NullDevice, PlanCache};
use std::hint::black_box;
use std::time::Duration;

fn memory_report() {
    let plan = synthetic::deferred_frame(1920, 1080).compile(&NullDevice).expect("frame compiles");
    let t = plan.memory.transient_bytes;
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    eprintln!(
        "deferred 1080p f16 4xMSAA: unaliased {:.1} MiB, aliased {:.1} MiB ({:.0}% of unaliased), peak_live {:.1} MiB (aliased/peak {:.3})",
        mib(t.unaliased),
        mib(t.aliased),
        100.0 * t.aliased as f64 / t.unaliased as f64,
        mib(t.peak_live),
        t.aliased as f64 / t.peak_live as f64
    );
}

fn compile(c: &mut Criterion) {
    memory_report();
    let mut group = c.benchmark_group("compile");
    group.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    for passes in [10usize, 100, 1000] {
        let graph = synthetic::chain(passes);
        group.throughput(Throughput::Elements(passes as u64));
        group.bench_with_input(BenchmarkId::from_parameter(passes), &graph, |b, g| {
            b.iter(|| black_box(g.compile(&NullDevice).expect("compiles")))
        });
    }
    group.finish();

    // Each phase alone, on the saved results of the phases before it: the per-pass cost of a
    // phase that grows faster than the graph shows here, where the whole compile blurs it.
    for (phase, name) in PHASES.iter().enumerate() {
        let mut group = c.benchmark_group(format!("phase_{name}"));
        // 20 samples: the medians in docs/render-graph.md come from a VM shared with builds.
        group.sample_size(20).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
        for passes in [10usize, 100, 1000] {
            let graph = synthetic::chain(passes);
            let stages = Stages::new(&graph, &NullDevice).expect("compiles");
            group.throughput(Throughput::Elements(passes as u64));
            group.bench_with_input(BenchmarkId::from_parameter(passes), &stages, |b, s| b.iter(|| black_box(s.run(phase))));
        }
        group.finish();
    }

    let mut group = c.benchmark_group("cache_hit");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    for passes in [100usize, 1000] {
        let graph = synthetic::chain(passes);
        let mut cache = PlanCache::new();
        cache.get_or_compile(&graph, &NullDevice).expect("compiles");
        group.bench_with_input(BenchmarkId::from_parameter(passes), &graph, |b, g| {
            b.iter(|| black_box(cache.get_or_compile(g, &NullDevice).expect("cached").shape_hash))
        });
    }
    group.finish();
}

criterion_group!(benches, compile);
criterion_main!(benches);
