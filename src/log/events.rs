//! The `/events` record: what changed during a run, as a `foxglove.Log` line.

use foxglove::messages::{log::Level, Log};

#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub t: f64,
    pub level: Level,
    /// `avoidance`, `saturation`, `collision`, `constraint`, `run`.
    pub kind: &'static str,
    pub message: String,
}

impl Event {
    pub fn new(t: f64, level: Level, kind: &'static str, message: String) -> Event {
        Event {
            t,
            level,
            kind,
            message,
        }
    }

    pub fn to_foxglove(&self) -> Log {
        Log {
            timestamp: Some(super::timestamp(self.t)),
            level: self.level as i32,
            message: self.message.clone(),
            name: format!("nsbsim.{}", self.kind),
            file: String::new(),
            line: 0,
        }
    }
}
