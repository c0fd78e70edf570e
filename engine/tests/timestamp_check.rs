//! The timestamp check (`timestamp_check`): a pass doing twice the work of another reads about
//! twice where the device's timestamps measure passes. Under validation with synchronization
//! validation.
mod support;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::timestamp_check::check;

/// On llvmpipe both pairs are known to fail, for reasons found outside this check (draws are
/// binned and rasterized after their closing timestamp; dispatches read ~0.05 ms however long
/// they run: `timestamp_check`'s notes): the check must say so. Its verdict on readings is
/// tested on made-up devices both ways in `timestamp_check`'s unit tests.
#[test]
fn llvmpipe_timestamps_are_not_trusted_for_draws_or_dispatches() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let c = check(&ctx, 3).unwrap();
    eprintln!("{c:?}");
    for (what, p) in [("draw", c.draw), ("dispatch", c.dispatch)] {
        assert!(p.once_ms.is_finite() && p.once_ms >= 0.0 && p.twice_ms.is_finite() && p.twice_ms >= 0.0, "{what}: {p:?}");
        assert!(p.work >= 1, "{what}: {p:?}");
    }
    if ctx.device_name.contains("llvmpipe") {
        assert!(!c.draw.trusted, "llvmpipe's draw timestamps do not measure draws, yet the check trusted them: {:?}", c.draw);
        assert!(!c.dispatch.trusted, "llvmpipe's dispatch timestamps read ~0 however long the dispatch, yet the check trusted them: {:?}", c.dispatch);
    }
    support::finish_clean(ctx);
}
