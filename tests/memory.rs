//! `nsbsim bench --memory`: a run's own peak RSS. Alone in its test binary,
//! so no other test's allocations share the process while it measures.

use nsbsim::run::bench::{measure_memory, world_text};
use nsbsim::world::{Overrides, World};

fn with(w: &World, duration: f64) -> World {
    let o = Overrides {
        duration: Some(duration),
        ..Overrides::default()
    };
    w.clone().with_overrides(&o).unwrap()
}

#[test]
fn a_run_measures_its_own_peak_memory() {
    let w = World::parse(&world_text(50, 20, 1), "m.toml").unwrap();
    let Some(short) = measure_memory(with(&w, 0.05)).unwrap() else {
        // No resettable peak on this kernel: nothing to measure per run.
        assert!(std::fs::write("/proc/self/clear_refs", "5").is_err());
        return;
    };
    assert_eq!((short.agents, short.obstacles, short.ticks), (50, 20, 10));
    assert!(short.peak_rss >= short.rss_before && short.rss_before > 0);
    // A peak from before the reset does not count: 300 MB touched and freed
    // before the run leaves the run's own peak far below it.
    let mut big = vec![1u8; 300 << 20];
    std::hint::black_box(&mut big);
    drop(big);
    let after = measure_memory(with(&w, 0.05)).unwrap().unwrap();
    assert!(
        after.peak_rss < short.peak_rss + (100 << 20),
        "{after:?} vs {short:?}"
    );
    // A longer run of the same world: its peak is its own, and grows with
    // what it holds (here nothing grows with the run's length).
    let long = measure_memory(with(&w, 1.0)).unwrap().unwrap();
    assert_eq!(long.ticks, 200);
    assert!(
        long.peak_rss < short.peak_rss + (50 << 20),
        "{long:?} vs {short:?}"
    );
}
