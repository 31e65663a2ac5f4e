//! The progress bar of a run on a terminal: simulated time and ticks per second.

use indicatif::{ProgressBar, ProgressStyle};

use crate::world::World;

/// How often (in ticks) the bar is redrawn.
const EVERY: u64 = 256;

pub(crate) struct Progress {
    bar: ProgressBar,
    duration: f64,
}

impl Progress {
    /// A bar for `world`, hidden unless `enabled`.
    pub fn new(world: &World, enabled: bool) -> Progress {
        let duration = world.simulation.duration;
        if !enabled {
            return Progress {
                bar: ProgressBar::hidden(),
                duration,
            };
        }
        let bar = ProgressBar::new(world.ticks());
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:25}] {msg}  eta {eta}")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
        bar.set_prefix(world.name.clone());
        bar.set_message(format!("t = 0.0 / {duration:.1} s"));
        Progress { bar, duration }
    }

    /// Tick `k` at time `t` is done.
    pub fn tick(&self, k: u64, t: f64) {
        if !k.is_multiple_of(EVERY) {
            return;
        }
        self.bar.set_position(k);
        let rate = k as f64 / self.bar.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_message(format!(
            "t = {t:.1} / {:.1} s  {rate:.0} ticks/s",
            self.duration
        ));
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
