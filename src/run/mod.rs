//! A whole run: simulation, summary, events and log together, stoppable at a
//! tick boundary; and what is judged of it afterwards (checks, replay).

pub mod bench;
pub mod checks;
pub mod dt_study;
mod events;
mod pace;
#[cfg(feature = "progress")]
mod progress;
mod record;
mod recorder;
pub mod replay;
mod summary;

pub use recorder::Recorder;
pub use summary::summary_of;
#[cfg(feature = "report")]
pub(crate) use summary::Q_TILDE;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use foxglove::messages::log::Level;

use crate::log::recover::{RecoverError, Recovered};
use crate::log::{Event, LogError, LogWriter, RunMeta, RunSummary};
use crate::sim::{NonFinite, Simulation};
use crate::world::World;
#[cfg(feature = "progress")]
use progress::Progress;

#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub output: PathBuf,
    /// Recorded in the log's metadata.
    pub command_line: String,
    /// Set (e.g. by a signal handler) to stop at the end of the current tick.
    pub stop: Option<Arc<AtomicBool>>,
    /// Set to true by the run once its start-up (log created, simulation
    /// built) is over; a signal handler ends the process at once before that.
    pub started: Option<Arc<AtomicBool>>,
    /// Why `stop` was set, for the log ("SIGINT", …); read when it fires.
    pub stop_reason: Option<Arc<std::sync::Mutex<String>>>,
    /// Show a progress bar when stderr is a terminal.
    #[cfg(feature = "progress")]
    pub progress: bool,
    /// Also close log chunks this often in wall time (bounds a killed run's loss
    /// in seconds, but the log's bytes then depend on the machine's speed).
    pub chunk_wall: Option<std::time::Duration>,
    /// Measure where the time goes (`nsbsim bench`): fills [`RunOutcome::timing`].
    pub timing: bool,
    /// Also publish every logged message to this live-view server.
    #[cfg(feature = "live")]
    pub live: Option<Arc<crate::log::live::LiveServer>>,
    /// Hold the run at t = 0 until a client subscribes on `live`.
    #[cfg(feature = "live")]
    pub wait_for_client: bool,
    /// Pace the run to this many simulated seconds per wall second; 0 = as fast as possible.
    pub realtime: f64,
    /// Threads for the per-agent work (perception, controller, records); `None`
    /// uses rayon's current pool (all cores, or `RAYON_NUM_THREADS`). The log's
    /// bytes do not depend on it.
    pub threads: Option<usize>,
}

/// The slowest and fastest [`RunOptions::realtime`] factor besides 0: slower,
/// a run of one simulated second takes more than 17 minutes of wall time
/// (1e-300 never ends); faster, pacing changes nothing.
pub(crate) const REALTIME_RANGE: (f64, f64) = (1e-3, 1e6);

/// The largest [`RunOptions::chunk_wall`], s: one day (a chunk still closes
/// every simulated second, so a longer wall-time bound would change nothing).
pub(crate) const MAX_CHUNK_WALL: f64 = 86_400.0;

/// A pacing option out of its range, named by its `nsbsim run` flag (as
/// [`crate::world::OverrideError`] names `--duration`).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum OptionError {
    #[error(
        "--realtime {}: expected 0 (as fast as possible) or a factor in [{:e}, {:e}]",
        crate::math::show(*.0), REALTIME_RANGE.0, REALTIME_RANGE.1
    )]
    Realtime(f64),
    #[error(
        "--chunk-wall {}: expected a number of seconds > 0 and ≤ {MAX_CHUNK_WALL} (one day)",
        crate::math::show(*.0)
    )]
    ChunkWall(f64),
}

/// `factor` as a [`RunOptions::realtime`]: 0, or within `REALTIME_RANGE`.
///
/// ```
/// assert_eq!(nsbsim::run::realtime_factor(2.0), Ok(2.0));
/// assert!(nsbsim::run::realtime_factor(1e-300).is_err());
/// ```
pub fn realtime_factor(factor: f64) -> Result<f64, OptionError> {
    let (lo, hi) = REALTIME_RANGE;
    if factor.is_finite() && (factor == 0.0 || (lo..=hi).contains(&factor)) {
        Ok(factor)
    } else {
        Err(OptionError::Realtime(factor))
    }
}

/// `seconds` as a [`RunOptions::chunk_wall`]: > 0 and ≤ `MAX_CHUNK_WALL`.
///
/// ```
/// use std::time::Duration;
/// assert_eq!(nsbsim::run::chunk_wall(0.5), Ok(Duration::from_millis(500)));
/// assert!(nsbsim::run::chunk_wall(0.0).is_err());
/// ```
pub fn chunk_wall(seconds: f64) -> Result<std::time::Duration, OptionError> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_CHUNK_WALL {
        Ok(std::time::Duration::from_secs_f64(seconds))
    } else {
        Err(OptionError::ChunkWall(seconds))
    }
}

/// Wall time of a run's parts, s (`RunOptions::timing`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunTiming {
    /// Opening the log and building the simulation.
    pub startup: f64,
    /// Every tick, everything included.
    pub ticks: f64,
    /// The summary, events and handing each tick to the log within `ticks`
    /// (the run's own thread).
    pub logging: f64,
    /// The log writer's thread: encoding, compressing and writing, busy s
    /// (alongside `ticks`, on the second core).
    pub log_thread: f64,
    /// The simulation's own parts within `ticks`.
    pub step: crate::sim::StepTimes,
}

impl RunOptions {
    /// Why the run was asked to stop, once it was.
    fn stop_requested(&self) -> Option<String> {
        let stop = self.stop.as_ref()?;
        stop.load(Ordering::SeqCst).then(|| {
            self.stop_reason
                .as_ref()
                .map_or("stopped".to_string(), |r| {
                    r.lock().expect("not poisoned").clone()
                })
        })
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    Completed,
    Stopped(String),
    NonFinite(NonFinite),
}

impl Ending {
    /// The `/events` line that closes the log; `t` is when the run stopped.
    fn event(&self, t: f64) -> Event {
        match self {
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
            Ending::NonFinite(e) => Event::new(t, Level::Error, "run", format!("run stopped: {e}")),
        }
    }

    /// The summary's `stop_reason`: `None` for a completed run.
    fn reason(&self, t: f64) -> Option<String> {
        match self {
            Ending::Completed => None,
            Ending::Stopped(why) => Some(format!("stopped at t = {t:.3} s: {why}")),
            Ending::NonFinite(e) => Some(e.to_string()),
        }
    }
}

#[derive(Debug)]
pub struct RunOutcome {
    pub world: World,
    pub summary: RunSummary,
    pub ending: Ending,
    pub output: PathBuf,
    /// Where the time went, when `RunOptions::timing` asked.
    pub timing: Option<RunTiming>,
}

/// Runs `world` to its end (or until stopped) and writes its log. The log is
/// finished whatever happens to the simulation; only a failure to write it is an error.
pub fn run(world: World, opts: &RunOptions) -> Result<RunOutcome, LogError> {
    run_simulation(Simulation::new(world), opts)
}

/// [`run`] for a simulation built by the caller, e.g. with its own law
/// ([`Simulation::with_controller`]); the log names that law as its controller.
pub fn run_simulation(sim: Simulation, opts: &RunOptions) -> Result<RunOutcome, LogError> {
    match opts.threads {
        None => run_here(sim, opts),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map_err(|e| LogError::Io {
                    path: opts.output.clone(),
                    source: std::io::Error::other(format!("cannot start {n} threads: {e}")),
                })?;
            pool.install(|| run_here(sim, opts))
        }
    }
}

/// [`run`] on the current rayon pool.
fn run_here(mut sim: Simulation, opts: &RunOptions) -> Result<RunOutcome, LogError> {
    let started = std::time::Instant::now();
    let world = sim.world.clone();
    let meta = RunMeta::of(&sim, &opts.command_line);
    let mut log = LogWriter::create(&opts.output, &world, &meta)?;
    log.set_chunk_wall(opts.chunk_wall);
    if opts.timing {
        sim.time_steps();
    }
    if let Some(started) = &opts.started {
        started.store(true, Ordering::SeqCst);
    }
    #[cfg(feature = "live")]
    if let Some(live) = &opts.live {
        log.set_live(live);
        if opts.wait_for_client {
            live.wait_for_subscriber(&|| opts.stop_requested().is_some());
        }
    }
    // Encoding and compression run beside the simulation; the bytes are the same.
    let mut recorder = Recorder::start(&world, log, &meta)?;
    #[cfg(feature = "progress")]
    let progress = Progress::new(&world, opts.progress);
    let tick_dt = world.simulation.dt;
    let startup = started.elapsed().as_secs_f64();
    let ticking = std::time::Instant::now();
    let mut logging = 0.0;
    let pacer = pace::Pacer::new(opts.realtime);
    let ending = loop {
        if sim.finished() {
            break Ending::Completed;
        }
        if let Some(why) = opts.stop_requested() {
            break Ending::Stopped(why);
        }
        let tick = match sim.step() {
            Ok(tick) => tick,
            Err(e) => break Ending::NonFinite(e),
        };
        let logged = opts.timing.then(std::time::Instant::now);
        recorder.observe(&tick)?;
        if let Some(logged) = logged {
            logging += logged.elapsed().as_secs_f64();
        }
        #[cfg(feature = "progress")]
        progress.tick(tick.k, tick.t);
        pacer.wait_until(tick.t + tick_dt, &|| opts.stop_requested().is_some());
    };
    #[cfg(feature = "progress")]
    progress.finish();
    // The run's end: the simulated time reached (ticks run × dt, 90.000 s for a
    // completed 90 s run). The final event, `/summary`'s `t_end` and its log
    // time all use it, and `/summary` is the last message in log time.
    let t = sim.time();
    let (summary, log_thread) = recorder.close(t, &ending)?;
    // Up to the file closed: the writer may still have had ticks to write.
    let ticks = ticking.elapsed().as_secs_f64();
    Ok(RunOutcome {
        world,
        summary,
        ending,
        output: opts.output.clone(),
        timing: opts.timing.then(|| RunTiming {
            startup,
            ticks,
            logging,
            log_thread,
            step: sim.step_times().unwrap_or_default(),
        }),
    })
}

/// `nsbsim recover`: rewrites a cut-off log as a finished file, with a summary
/// rebuilt from its logged ticks when it has none.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    crate::log::recover::recover(input, output, summary_of)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_completed_run_folds_every_tick_and_finishes_its_log() {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            output: dir.path().join("a.mcap"),
            ..RunOptions::default()
        };
        let o = run(World::default_for(0.5), &opts).unwrap();
        assert_eq!(o.ending, Ending::Completed);
        assert_eq!(o.summary.ticks, 100);
        assert!(o.summary.completed && o.summary.stop_reason.is_none());
        let data = crate::log::read_log(&opts.output).unwrap();
        assert_eq!(data.summary.as_ref(), Some(&o.summary));
    }

    #[test]
    fn a_stop_request_ends_the_run_at_a_tick_boundary_with_its_reason() {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            output: dir.path().join("s.mcap"),
            stop: Some(Arc::new(AtomicBool::new(true))),
            stop_reason: Some(Arc::new(std::sync::Mutex::new("SIGINT received".into()))),
            ..RunOptions::default()
        };
        let o = run(World::default_for(0.5), &opts).unwrap();
        assert_eq!(o.ending, Ending::Stopped("SIGINT received".into()));
        assert_eq!(o.summary.ticks, 0);
        assert_eq!(
            o.summary.stop_reason.as_deref(),
            Some("stopped at t = 0.000 s: SIGINT received")
        );
        assert!(crate::log::read_log(&opts.output)
            .unwrap()
            .truncated
            .is_none());
    }

    #[test]
    fn endings_name_themselves_in_the_closing_event() {
        assert_eq!(
            Ending::Completed.event(2.0).message,
            "run completed at t = 2.000 s"
        );
        assert_eq!(Ending::Completed.reason(2.0), None);
        let e = Ending::Stopped("SIGTERM received".into()).event(1.5);
        assert_eq!(e.level, Level::Warning);
        assert_eq!(e.message, "run stopped at t = 1.500 s: SIGTERM received");
    }
}
