//! The timestamp check (`timestamp_check`): a pass doing twice the work of another reads about
//! twice where the device's timestamps measure passes. Under validation with synchronization
//! validation.
mod support;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::timestamp_check::{check, MIN_MS, TRUSTED};

#[test]
fn a_pass_doing_twice_the_work_reads_about_twice_where_timestamps_hold() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let c = check(&ctx, 3).unwrap();
    eprintln!("{c:?}");
    for (what, p) in [("draw", c.draw), ("dispatch", c.dispatch)] {
        assert!(p.once_ms.is_finite() && p.once_ms >= 0.0 && p.twice_ms.is_finite() && p.twice_ms >= 0.0, "{what}: {p:?}");
        assert!(p.work >= 1, "{what}: {p:?}");
        assert_eq!(p.trusted, p.once_ms >= MIN_MS && TRUSTED.contains(&p.ratio), "{what}: the verdict must follow the readings: {p:?}");
    }
    if ctx.device_name.contains("llvmpipe") {
        // llvmpipe rasterizes draws after their timestamps: the check must say so.
        assert!(!c.draw.trusted, "llvmpipe's draw timestamps do not measure draws, yet the check trusted them: {:?}", c.draw);
    }
    support::finish_clean(ctx);
}
