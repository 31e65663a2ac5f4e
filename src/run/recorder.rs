//! What a run does with each tick besides stepping it: the summary, the
//! events and the log. [`run`](super::run) drives it from its own loop; a
//! program that steps a [`Simulation`] itself (the Python package) drives it
//! the same way, so both write the same log.

use std::path::Path;

use foxglove::messages::log::Level;

use super::events::EventTracker;
use super::summary::{self, AgentSample};
use super::Ending;
use crate::log::{BackgroundLog, Collision, Event, LogError, LogWriter, RunMeta, RunSummary};
use crate::sim::{NonFinite, Simulation, Tick};
use crate::world::World;

impl RunMeta {
    /// What the log says of the run of `sim`: its law, the values that law
    /// logs, and the command line.
    pub(crate) fn of(sim: &Simulation, command_line: &str) -> RunMeta {
        RunMeta {
            controller: sim.controller_name().to_string(),
            command_line: command_line.to_string(),
            logged_names: sim.logged_names().iter().map(|n| n.to_string()).collect(),
        }
    }
}

/// A log being written tick by tick, with the run's summary and events.
pub struct Recorder {
    log: BackgroundLog,
    summary: RunSummary,
    /// When the communication graph's current disconnected stretch began:
    /// the summary's folding state, which its record does not carry.
    disconnected_since: Option<f64>,
    tracker: EventTracker,
    /// The world's tick count: its last tick closes the log's last chunk.
    total: u64,
    dt: f64,
    events: Vec<Event>,
    collisions: Vec<Collision>,
}

impl Recorder {
    /// Opens the log `path` for the run of `sim` (its world and law; the
    /// command line recorded in its metadata), with its encoder on a thread
    /// of its own.
    pub fn create(sim: &Simulation, path: &Path, command_line: &str) -> Result<Recorder, LogError> {
        let meta = RunMeta::of(sim, command_line);
        let log = LogWriter::create(path, &sim.world, &meta)?;
        Recorder::start(&sim.world, log, &meta)
    }

    /// Takes over an opened log: its encoder goes on a thread of its own
    /// (the bytes are the same), and the world's warnings are its first events.
    pub(crate) fn start(
        world: &World,
        log: LogWriter,
        meta: &RunMeta,
    ) -> Result<Recorder, LogError> {
        let mut log = BackgroundLog::spawn(log);
        // Unlocated (the log's own world has other lines), so a replay logs the same bytes.
        for w in &world.warnings {
            let key = w.key.as_ref().map_or(String::new(), |k| format!("`{k}`: "));
            log.event(&Event::new(
                0.0,
                Level::Warning,
                "world",
                format!("{key}{}", w.message),
            ))?;
        }
        let mut summary = RunSummary::new(world, &meta.controller);
        summary.controller_values = meta.logged_names.clone();
        Ok(Recorder {
            log,
            summary,
            disconnected_since: None,
            tracker: EventTracker::new(&world.checks, world.agents.len(), world.simulation.dt),
            total: world.ticks(),
            dt: world.simulation.dt,
            events: Vec::new(),
            collisions: Vec::new(),
        })
    }

    /// Folds one tick into the summary and events and hands it to the log.
    pub fn observe(&mut self, tick: &Tick<'_>) -> Result<(), LogError> {
        let dt = self.dt;
        self.collisions.clear();
        self.collisions.extend(
            tick.contacts
                .iter()
                .filter(|c| c.started)
                // Contacts arise during the step from t to t + dt: stamp them at its end.
                .map(|c| summary::collision(tick.t + dt, c)),
        );
        self.summary.observe(
            tick.k,
            (tick.t, dt),
            tick.agents.iter().map(AgentSample::from),
            &self.collisions,
        );
        if let Some(net) = &tick.network {
            let since = &mut self.disconnected_since;
            self.summary.observe_network(tick.t, dt, net, since);
        }
        let failed = |i: usize| tick.agents.get(i).is_none_or(|a| a.failed);
        self.summary.observe_logged(tick.t, tick.logged, failed);
        self.events.clear();
        self.tracker
            .observe(tick, &self.collisions, &mut self.events);
        for e in &self.events {
            self.log.event(e)?;
        }
        self.log.tick(tick, tick.k + 1 == self.total)
    }

    /// Ends the log at simulated time `t` (ticks run × dt): the trackers'
    /// last events, the closing event and `/summary`, last in log time.
    /// Returns the summary and the log thread's busy time, s.
    pub(crate) fn close(mut self, t: f64, ending: &Ending) -> Result<(RunSummary, f64), LogError> {
        self.events.clear();
        self.tracker.finish(t, &mut self.events);
        for e in &self.events {
            self.log.event(e)?;
        }
        self.log.event(&ending.event(t))?;
        let mut summary = self.summary;
        summary.finish();
        summary.t_end = t;
        summary.completed = *ending == Ending::Completed;
        summary.stop_reason = ending.reason(t);
        let log_thread = self.log.finish(&summary)?;
        Ok((summary, log_thread))
    }

    /// Ends the log of a simulation stepped by its caller: completed when
    /// it reached the world's duration, stopped by `failure` when a tick
    /// failed, else stopped early.
    pub fn finish(
        self,
        sim: &Simulation,
        failure: Option<NonFinite>,
    ) -> Result<RunSummary, LogError> {
        let ending = match failure {
            Some(e) => Ending::NonFinite(e),
            None if sim.finished() => Ending::Completed,
            None => Ending::Stopped("closed before the end".into()),
        };
        self.close(sim.time(), &ending).map(|(summary, _)| summary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{run, RunOptions};
    use crate::world::Overrides;

    fn short() -> World {
        World::default_world()
            .with_overrides(&Overrides {
                duration: Some(0.5),
                ..Overrides::default()
            })
            .unwrap()
    }

    #[test]
    fn a_simulation_stepped_by_hand_logs_what_its_run_logs() {
        let dir = tempfile::tempdir().unwrap();
        let (by_run, by_hand) = (dir.path().join("run.mcap"), dir.path().join("hand.mcap"));
        let opts = RunOptions {
            output: by_run.clone(),
            command_line: "same".into(),
            ..RunOptions::default()
        };
        run(short(), &opts).unwrap();
        let mut sim = Simulation::new(short());
        let mut rec = Recorder::create(&sim, &by_hand, "same").unwrap();
        while !sim.finished() {
            let tick = sim.step().unwrap();
            rec.observe(&tick).unwrap();
        }
        let summary = rec.finish(&sim, None).unwrap();
        assert!(summary.completed && summary.ticks == 100);
        assert_eq!(
            std::fs::read(&by_run).unwrap(),
            std::fs::read(&by_hand).unwrap(),
            "the same bytes"
        );
    }

    #[test]
    fn a_log_finished_early_says_it_stopped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("early.mcap");
        let mut sim = Simulation::new(short());
        let mut rec = Recorder::create(&sim, &path, "t").unwrap();
        for _ in 0..10 {
            let tick = sim.step().unwrap();
            rec.observe(&tick).unwrap();
        }
        let summary = rec.finish(&sim, None).unwrap();
        assert!(!summary.completed);
        assert_eq!(summary.ticks, 10);
        assert_eq!(
            summary.stop_reason.as_deref(),
            Some("stopped at t = 0.050 s: closed before the end")
        );
        let data = crate::log::read_log(&path).unwrap();
        assert!(data.truncated.is_none());
        assert_eq!(data.summary, Some(summary));
    }
}
