//! A plan-cache hit allocates nothing: it runs every frame.

use rendergraph::{synthetic, NullDevice, PlanCache};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn plan_cache_hit_does_not_allocate() {
    let graph = synthetic::deferred_frame(1920, 1080);
    let mut cache = PlanCache::new();
    cache.get_or_compile(&graph, &NullDevice).expect("compiles");
    COUNTING.with(|c| c.set(true));
    let hash = cache.get_or_compile(&graph, &NullDevice).expect("cached").shape_hash;
    COUNTING.with(|c| c.set(false));
    assert_eq!(hash, graph.shape_hash());
    assert_eq!(cache.compiles(), 1);
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "a cache hit allocated");
}
