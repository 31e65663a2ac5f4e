//! A whole run: simulation, summary, events and log together, stoppable at a tick boundary.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use foxglove::messages::log::Level;

use crate::events::{Event, EventTracker};
use crate::log::{LogError, LogWriter, RunMeta};
use crate::sim::{NonFinite, Simulation};
use crate::summary::{self, RunSummary};
use crate::world::{ControllerKind, World};

#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides `[controller] kind`.
    pub controller: Option<ControllerKind>,
    /// Overrides `[simulation] duration`, s.
    pub duration: Option<f64>,
    pub output: PathBuf,
    /// Recorded in the log's metadata.
    pub command_line: String,
    /// Set (e.g. by a signal handler) to stop at the end of the current tick.
    pub stop: Option<Arc<AtomicBool>>,
    /// Why `stop` was set, for the log ("SIGINT", …); read when it fires.
    pub stop_reason: Option<Arc<std::sync::Mutex<String>>>,
    /// Show a progress bar when stderr is a terminal.
    pub progress: bool,
    /// Also close log chunks this often in wall time (bounds a killed run's loss
    /// in seconds, but the log's bytes then depend on the machine's speed).
    pub chunk_wall: Option<std::time::Duration>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    Completed,
    Stopped(String),
    NonFinite(NonFinite),
}

#[derive(Debug)]
pub struct RunOutcome {
    pub world: World,
    pub summary: RunSummary,
    pub ending: Ending,
    pub output: PathBuf,
}

/// Applies the command-line overrides to a world, so the log records what really ran.
pub fn apply_overrides(world: &mut World, opts: &RunOptions) {
    if let Some(kind) = opts.controller {
        world.controller.kind = kind;
    }
    if let Some(d) = opts.duration {
        world.simulation.duration = d;
    }
}

fn progress_bar(world: &World, enabled: bool) -> indicatif::ProgressBar {
    if !enabled {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(world.ticks());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:25}] {msg}  eta {eta}")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_prefix(world.name.clone());
    bar.set_message(format!("t = 0.0 / {:.1} s", world.simulation.duration));
    bar
}

/// Runs `world` to its end (or until stopped) and writes its log. The log is
/// finished whatever happens to the simulation; only a failure to write it is an error.
pub fn run(mut world: World, opts: &RunOptions) -> Result<RunOutcome, LogError> {
    apply_overrides(&mut world, opts);
    let kind = world.controller.kind;
    let meta = RunMeta {
        controller: kind.to_string(),
        command_line: opts.command_line.clone(),
    };
    let mut log = LogWriter::create(&opts.output, &world, &meta)?;
    log.set_chunk_wall(opts.chunk_wall);
    let mut summary = RunSummary::new(&world, &meta.controller);
    let mut tracker = EventTracker::new(&world.checks, world.agents.len());
    let total = world.ticks();
    let bar = progress_bar(&world, opts.progress);
    let duration = world.simulation.duration;
    let tick_dt = world.simulation.dt;
    let mut sim = Simulation::new(world.clone());
    let mut events = Vec::new();
    let mut collisions = Vec::new();
    let ending = loop {
        if sim.finished() {
            break Ending::Completed;
        }
        if opts.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)) {
            let why = opts
                .stop_reason
                .as_ref()
                .map_or("stopped".to_string(), |r| {
                    r.lock().expect("not poisoned").clone()
                });
            break Ending::Stopped(why);
        }
        let tick = match sim.step() {
            Ok(tick) => tick,
            Err(e) => break Ending::NonFinite(e),
        };
        collisions.clear();
        collisions.extend(
            tick.contacts
                .iter()
                .filter(|c| c.started)
                // Contacts arise during the step from t to t + dt: stamp them at its end.
                .map(|c| summary::collision(tick.t + tick_dt, c)),
        );
        summary.observe(&tick, &collisions);
        events.clear();
        tracker.observe(&tick, &collisions, &mut events);
        for e in &events {
            log.event(e)?;
        }
        let last = tick.k + 1 == total;
        log.tick(&tick, last)?;
        if tick.k.is_multiple_of(256) {
            bar.set_position(tick.k);
            let rate = tick.k as f64 / bar.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!(
                "t = {:.1} / {duration:.1} s  {rate:.0} ticks/s",
                tick.t
            ));
        }
    };
    bar.finish_and_clear();
    let t = sim.time();
    let end_event = match &ending {
        Ending::Completed => Event::new(
            t,
            Level::Info,
            "run",
            format!("run completed at t = {t:.3} s"),
        ),
        Ending::Stopped(why) => Event::new(
            t,
            Level::Warning,
            "run",
            format!("run stopped at t = {t:.3} s: {why}"),
        ),
        Ending::NonFinite(e) => Event::new(e.t, Level::Error, "run", format!("run stopped: {e}")),
    };
    log.event(&end_event)?;
    summary.finish();
    summary.completed = ending == Ending::Completed;
    summary.stop_reason = match &ending {
        Ending::Completed => None,
        Ending::Stopped(why) => Some(format!("stopped at t = {t:.3} s: {why}")),
        Ending::NonFinite(e) => Some(e.to_string()),
    };
    log.finish(&summary)?;
    Ok(RunOutcome {
        world,
        summary,
        ending,
        output: opts.output.clone(),
    })
}
