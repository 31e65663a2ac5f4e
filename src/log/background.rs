//! The log writer on a thread of its own: the run hands each tick over (a
//! copy of what the writer reads of it) and goes on simulating while the tick
//! is encoded and compressed on the second core. One thread writes every
//! message in the run's order, so the file's bytes are those of
//! [`LogWriter`] called in line.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::writer::Schedule;
use super::{
    AgentMsg, Event, LogError, LogWriter, MetricsMsg, NetworkMsg, Place, RunSummary, TickRecord,
};

/// A batch is handed over once it holds this many ticks and events: one
/// hand-over (a wake-up of the writer) per tick cost a small run more than
/// encoding it.
const BATCH_JOBS: usize = 64;
/// …or this many copied agents, so a batch of a large world stays a few MB.
const BATCH_AGENTS: usize = 16_384;
/// …or once this long has passed since the last hand-over, so the writer of
/// a world whose ticks take long is never many ticks behind (what is
/// written does not depend on when it is handed over: the bytes stay the same).
const BATCH_WAIT: Duration = Duration::from_millis(50);
/// Batches the run may be ahead of the writer before it waits: with the one
/// being filled and the one being written, the copies held stay below
/// (`QUEUE` + 2) · max(`BATCH_AGENTS`, one tick's agents) agent messages.
const QUEUE: usize = 4;

/// One tick as the writer reads it: its agents are `agents[start..end]` of its batch.
struct Snapshot<'a> {
    k: u64,
    t: f64,
    agents: &'a [(AgentMsg, Place)],
    metrics: &'a MetricsMsg,
    network: Option<&'a NetworkMsg>,
    logged: &'a [f64],
}

impl TickRecord for Snapshot<'_> {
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
        self.agents[i].0
    }

    fn place(&self, i: usize) -> Place {
        self.agents[i].1
    }

    fn metrics(&self) -> MetricsMsg {
        *self.metrics
    }

    fn network(&self) -> Option<NetworkMsg> {
        self.network.cloned()
    }

    fn logged(&self) -> &[f64] {
        self.logged
    }
}

enum Job {
    /// A tick whose agents are `Batch::agents[start..end]` (empty on ticks
    /// the writer does not read them).
    Tick {
        k: u64,
        t: f64,
        start: usize,
        end: usize,
        /// Its logged values are `Batch::logged[values.0..values.1]` (copied on logged ticks).
        values: (usize, usize),
        metrics: MetricsMsg,
        /// Copied on the ticks the writer logs or draws it.
        network: Option<NetworkMsg>,
        last: bool,
    },
    Event(Event),
}

/// Ticks and events in the run's order, with the agents of those ticks.
#[derive(Default)]
struct Batch {
    jobs: Vec<Job>,
    agents: Vec<(AgentMsg, Place)>,
    logged: Vec<f64>,
}

impl Batch {
    fn is_full(&self) -> bool {
        self.jobs.len() >= BATCH_JOBS || self.agents.len() >= BATCH_AGENTS
    }

    fn write(&self, log: &mut LogWriter) -> Result<(), LogError> {
        for job in &self.jobs {
            match job {
                Job::Tick {
                    k,
                    t,
                    start,
                    end,
                    values,
                    metrics,
                    network,
                    last,
                } => {
                    let tick = Snapshot {
                        k: *k,
                        t: *t,
                        agents: &self.agents[*start..*end],
                        metrics,
                        network: network.as_ref(),
                        logged: &self.logged[values.0..values.1],
                    };
                    log.tick(&tick, *last)?;
                }
                Job::Event(e) => log.event(e)?,
            }
        }
        Ok(())
    }
}

enum Message {
    Batch(Batch),
    Finish(Batch, Box<RunSummary>),
}

/// [`LogWriter`]'s `tick`/`event`/`finish` from the run's thread, done on
/// another, handed over in batches.
pub struct BackgroundLog {
    jobs: Option<SyncSender<Message>>,
    /// Emptied batches coming back, so a long run allocates none per batch.
    spare: Receiver<Batch>,
    writer: Option<JoinHandle<Result<f64, LogError>>>,
    schedule: Schedule,
    batch: Batch,
    /// Hand every tick over at once (a live view must not lag by a batch).
    unbatched: bool,
    last_handover: Instant,
}

impl BackgroundLog {
    /// Moves `log` to a new thread.
    pub fn spawn(log: LogWriter) -> BackgroundLog {
        let (jobs, inbox) = sync_channel::<Message>(QUEUE);
        let (give_back, spare) = sync_channel::<Batch>(QUEUE + 2);
        let schedule = log.schedule();
        let unbatched = log.is_live();
        let writer = std::thread::Builder::new()
            .name("nsbsim-log".into())
            .spawn(move || {
                let mut log = log;
                let mut busy = 0.0;
                for message in inbox {
                    let start = Instant::now();
                    match message {
                        Message::Batch(mut batch) => {
                            batch.write(&mut log)?;
                            batch.jobs.clear();
                            batch.agents.clear();
                            batch.logged.clear();
                            let _ = give_back.try_send(batch);
                        }
                        Message::Finish(batch, summary) => {
                            batch.write(&mut log)?;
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
            batch: Batch::default(),
            unbatched,
            last_handover: Instant::now(),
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

    fn send(&mut self, message: Message) -> Result<(), LogError> {
        let sent = self.jobs.as_ref().map(|j| j.send(message).is_ok());
        if sent == Some(true) {
            Ok(())
        } else {
            Err(self.failed())
        }
    }

    /// Hands the batch over once it is full (at once when unbatched).
    fn push(&mut self, job: Job) -> Result<(), LogError> {
        self.batch.jobs.push(job);
        let due = self.last_handover.elapsed() >= BATCH_WAIT;
        if self.unbatched || self.batch.is_full() || due {
            self.last_handover = Instant::now();
            let next = self.spare.try_recv().unwrap_or_default();
            let full = std::mem::replace(&mut self.batch, next);
            self.send(Message::Batch(full))?;
        }
        Ok(())
    }

    /// [`LogWriter::tick`]: copies what the writer reads of `tick` and queues it.
    pub(crate) fn tick(&mut self, tick: &impl TickRecord, last: bool) -> Result<(), LogError> {
        let start = self.batch.agents.len();
        if self.schedule.reads_agents(tick.k(), tick.t(), last) {
            let agents = (0..tick.agent_count()).map(|i| (tick.agent(i), tick.place(i)));
            self.batch.agents.extend(agents);
        }
        let from = self.batch.logged.len();
        if self.schedule.logs(tick.k(), last) {
            self.batch.logged.extend_from_slice(tick.logged());
        }
        let job = Job::Tick {
            k: tick.k(),
            t: tick.t(),
            start,
            end: self.batch.agents.len(),
            values: (from, self.batch.logged.len()),
            metrics: tick.metrics(),
            network: self
                .schedule
                .reads_network(tick.k(), last)
                .then(|| tick.network())
                .flatten(),
            last,
        };
        self.push(job)
    }

    /// [`LogWriter::event`], queued.
    pub fn event(&mut self, event: &Event) -> Result<(), LogError> {
        self.push(Job::Event(event.clone()))
    }

    /// [`LogWriter::finish`]: waits until everything is written and the file
    /// closed; returns the writer thread's busy time, s.
    pub fn finish(mut self, summary: &RunSummary) -> Result<f64, LogError> {
        let batch = std::mem::take(&mut self.batch);
        self.send(Message::Finish(batch, Box::new(summary.clone())))?;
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
        if !self.batch.jobs.is_empty() {
            let batch = std::mem::take(&mut self.batch);
            let _ = self.jobs.as_ref().map(|j| j.send(Message::Batch(batch)));
        }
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
                q: Some(crate::math::Vec2::new(self.k as f64, id as f64).into()),
                ..AgentMsg::default()
            }
        }
        fn place(&self, id: usize) -> Place {
            self.read.set(true);
            Place {
                q: [self.k as f64, id as f64],
                desired: [0.0; 2],
            }
        }
        fn metrics(&self) -> MetricsMsg {
            MetricsMsg {
                t: self.t(),
                ..MetricsMsg::default()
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
            logged_names: Vec::new(),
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

    /// Ticks and events written in line and through the thread, in batches
    /// that close on both bounds (jobs and agents) and at `finish`.
    #[test]
    fn batches_write_the_bytes_of_the_writer_in_line() {
        // 5 agents: batches close on BATCH_JOBS; 300 agents a tick: on
        // BATCH_AGENTS (after 55 ticks), before BATCH_JOBS.
        for agents in [5, 300] {
            let dir = tempfile::tempdir().unwrap();
            let mut world = World::default_world();
            world.agents = vec![world.agents[0].clone(); agents];
            let (inline, threaded) = write_both(&world, dir.path());
            assert!(inline == threaded, "{agents} agents");
        }
    }

    /// The same ticks and events through [`LogWriter`] in line and through
    /// [`BackgroundLog`]: the two files' bytes.
    fn write_both(world: &World, dir: &std::path::Path) -> (Vec<u8>, Vec<u8>) {
        let meta = RunMeta {
            logged_names: Vec::new(),
            controller: "nftsm".into(),
            command_line: String::new(),
        };
        let summary = crate::log::RunSummary::new(world, "nftsm");
        let total = 1000;
        let n = world.agents.len();
        let event = |k: u64| {
            crate::log::Event::new(
                k as f64 * 0.005,
                foxglove::messages::log::Level::Info,
                "run",
                format!("{k}"),
            )
        };
        let tick = |k| Watched {
            k,
            n,
            read: Cell::new(false),
        };
        let path = |name: &str| dir.join(name);
        let mut inline = LogWriter::create(&path("inline.mcap"), world, &meta).unwrap();
        let mut threaded =
            BackgroundLog::spawn(LogWriter::create(&path("thread.mcap"), world, &meta).unwrap());
        for k in 0..total {
            let last = k + 1 == total;
            if k % 7 == 0 {
                inline.event(&event(k)).unwrap();
                threaded.event(&event(k)).unwrap();
            }
            inline.tick(&tick(k), last).unwrap();
            threaded.tick(&tick(k), last).unwrap();
        }
        inline.finish(&summary).unwrap();
        threaded.finish(&summary).unwrap();
        let read = |name| std::fs::read(path(name)).unwrap();
        (read("inline.mcap"), read("thread.mcap"))
    }

    /// A run that stops before `finish` (an error on its side) still hands
    /// its pending batch to the writer: every tick it had is in the `.partial`.
    #[test]
    fn a_dropped_log_writes_its_pending_batch() {
        let dir = tempfile::tempdir().unwrap();
        let world = World::default_world();
        let meta = RunMeta {
            logged_names: Vec::new(),
            controller: "nftsm".into(),
            command_line: String::new(),
        };
        let path = dir.path().join("dropped.mcap");
        let mut log = BackgroundLog::spawn(LogWriter::create(&path, &world, &meta).unwrap());
        let n = world.agents.len();
        // 10 ticks: fewer than a batch, handed over within 50 ms only if slow.
        for k in 0..10 {
            let tick = Watched {
                k,
                n,
                read: Cell::new(false),
            };
            log.tick(&tick, false).unwrap();
        }
        drop(log);
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        // Never renamed into place (no `finish`), but every tick reached the writer.
        assert!(!path.exists());
        let data = crate::log::read_log(std::path::Path::new(&partial)).unwrap();
        let ks: Vec<f64> = data.agents.iter().map(|a| a.t).collect();
        assert_eq!(ks.len(), 10, "{ks:?}");
    }
}
