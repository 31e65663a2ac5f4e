//! The log writer on a thread of its own: the run hands each tick over (a
//! copy of what the writer reads of it) and goes on simulating while the tick
//! is encoded and compressed on the second core. One thread writes every
//! message in the run's order, so the file's bytes are those of
//! [`LogWriter`] called in line.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;
use std::time::Instant;

use super::writer::Schedule;
use super::{AgentMsg, Event, LogError, LogWriter, MetricsMsg, RunSummary, TickRecord};

/// Ticks the run may be ahead of the writer before it waits.
const QUEUE: usize = 256;

/// One tick as the writer reads it; `agents` is empty on ticks it does not read them.
struct Snapshot {
    k: u64,
    t: f64,
    agents: Vec<AgentMsg>,
    metrics: MetricsMsg,
}

impl TickRecord for Snapshot {
    fn k(&self) -> u64 {
        self.k
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn agent_count(&self) -> usize {
        self.agents.len()
    }

    fn agent(&self, i: usize) -> AgentMsg {
        self.agents[i].clone()
    }

    fn metrics(&self) -> MetricsMsg {
        self.metrics.clone()
    }
}

enum Job {
    Tick(Snapshot, bool),
    Event(Event),
    Finish(Box<RunSummary>),
}

/// [`LogWriter`]'s `tick`/`event`/`finish` from the run's thread, done on another.
pub struct BackgroundLog {
    jobs: Option<SyncSender<Job>>,
    /// Emptied agent lists coming back, so a long run allocates none per tick.
    spare: Receiver<Vec<AgentMsg>>,
    writer: Option<JoinHandle<Result<f64, LogError>>>,
    schedule: Schedule,
}

impl BackgroundLog {
    /// Moves `log` to a new thread.
    pub fn spawn(log: LogWriter) -> BackgroundLog {
        let (jobs, inbox) = sync_channel::<Job>(QUEUE);
        let (give_back, spare) = sync_channel::<Vec<AgentMsg>>(QUEUE);
        let schedule = log.schedule();
        let writer = std::thread::Builder::new()
            .name("nsbsim-log".into())
            .spawn(move || {
                let mut log = log;
                let mut busy = 0.0;
                for job in inbox {
                    let start = Instant::now();
                    match job {
                        Job::Tick(mut tick, last) => {
                            log.tick(&tick, last)?;
                            tick.agents.clear();
                            let _ = give_back.try_send(tick.agents);
                        }
                        Job::Event(e) => log.event(&e)?,
                        Job::Finish(summary) => {
                            log.finish(&summary)?;
                            return Ok(busy + start.elapsed().as_secs_f64());
                        }
                    }
                    busy += start.elapsed().as_secs_f64();
                }
                Ok(busy)
            })
            .expect("a thread starts");
        BackgroundLog {
            jobs: Some(jobs),
            spare,
            writer: Some(writer),
            schedule,
        }
    }

    /// The writer's error once it has stopped (it stops at its first).
    fn failed(&mut self) -> LogError {
        self.jobs = None;
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => e,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            _ => unreachable!("the writer only stops early on an error"),
        }
    }

    fn send(&mut self, job: Job) -> Result<(), LogError> {
        let sent = self.jobs.as_ref().map(|j| j.send(job).is_ok());
        if sent == Some(true) {
            Ok(())
        } else {
            Err(self.failed())
        }
    }

    /// [`LogWriter::tick`]: copies what the writer reads of `tick` and queues it.
    pub(crate) fn tick(&mut self, tick: &impl TickRecord, last: bool) -> Result<(), LogError> {
        let mut agents = self.spare.try_recv().unwrap_or_default();
        if self.schedule.reads_agents(tick.k(), tick.t(), last) {
            agents.extend((0..tick.agent_count()).map(|i| tick.agent(i)));
        }
        let snapshot = Snapshot {
            k: tick.k(),
            t: tick.t(),
            agents,
            metrics: tick.metrics(),
        };
        self.send(Job::Tick(snapshot, last))
    }

    /// [`LogWriter::event`], queued.
    pub fn event(&mut self, event: &Event) -> Result<(), LogError> {
        self.send(Job::Event(event.clone()))
    }

    /// [`LogWriter::finish`]: waits until everything is written and the file
    /// closed; returns the writer thread's busy time, s.
    pub fn finish(mut self, summary: &RunSummary) -> Result<f64, LogError> {
        self.send(Job::Finish(Box::new(summary.clone())))?;
        self.jobs = None;
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => unreachable!("finish runs once"),
        }
    }
}

impl Drop for BackgroundLog {
    /// A run that ends early (an error before `finish`) still waits for its
    /// writer, so the file is as complete as in-line writing left it when
    /// `run` returns.
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(writer) = self.writer.take() {
            let _ = writer.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;
    use crate::log::RunMeta;
    use crate::world::World;

    /// A tick that notes whether the writer read its agents.
    struct Watched {
        k: u64,
        n: usize,
        read: Cell<bool>,
    }

    impl TickRecord for Watched {
        fn k(&self) -> u64 {
            self.k
        }
        fn t(&self) -> f64 {
            self.k as f64 * 0.005
        }
        fn agent_count(&self) -> usize {
            self.n
        }
        fn agent(&self, id: usize) -> AgentMsg {
            self.read.set(true);
            AgentMsg {
                id,
                q: [self.k as f64, id as f64],
                v: [0.0; 2],
                q_r: [0.0; 2],
                v_r: [0.0; 2],
                q_tilde: [0.0; 2],
                sigma: [0.0; 2],
                force: [0.0; 2],
                theta: [1.0, 0.0, 0.0, 0.0],
                clearance: None,
                obstacle: None,
                avoiding: false,
                saturated: false,
                desired: [0.0; 2],
                position_error: 0.0,
                failed: false,
                measured_q: None,
                measured_v: None,
                obstacle_velocity: None,
            }
        }
        fn metrics(&self) -> MetricsMsg {
            MetricsMsg {
                t: self.t(),
                max_position_error: 0.0,
                min_clearance: None,
                max_force: 0.0,
                barycenter_error: 0.0,
                max_q_tilde: 0.0,
                window_min_clearance: None,
                window_max_force: 0.0,
            }
        }
    }

    #[test]
    fn the_schedule_copies_the_agents_of_every_tick_the_writer_reads_and_no_others() {
        let dir = tempfile::tempdir().unwrap();
        let mut world = World::default_world();
        world.simulation.log_rate = Some(10.0);
        world.simulation.scene_rate = 4.0;
        let meta = RunMeta {
            controller: "nftsm".into(),
            command_line: String::new(),
        };
        let mut log = LogWriter::create(&dir.path().join("s.mcap"), &world, &meta).unwrap();
        let mut schedule = log.schedule();
        let n = world.agents.len();
        let total = 1000;
        let mut reads = 0;
        for k in 0..total {
            let last = k + 1 == total;
            let tick = Watched {
                k,
                n,
                read: Cell::new(false),
            };
            let copies = schedule.reads_agents(k, tick.t(), last);
            log.tick(&tick, last).unwrap();
            assert_eq!(tick.read.get(), copies, "tick {k}");
            reads += copies as u64;
        }
        // 10 Hz, 4 Hz scene and 4 Hz trail points over 5 s at dt = 5 ms: a
        // fraction of the ticks (k = 0 and the last one always).
        assert!(reads > 50 && reads < 200, "{reads} of {total}");
    }
}
