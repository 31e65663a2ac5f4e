//! The run log: one MCAP file per run, the contract other tools read.
//!
//! Channels (log time = simulated time in ns):
//! - `/agents`  `nsbsim.Agents` (protobuf, [`AgentsMsg`] in memory), one per logged tick;
//! - `/metrics` `nsbsim.Metrics` (protobuf, [`MetricsMsg`]), one per logged tick;
//! - `/scene/…` `foxglove.SceneUpdate` (protobuf), one topic per entity type
//!   ([`SCENE_TOPICS`]: a seek in Foxglove shows the last message of each topic);
//! - `/events`  `foxglove.Log` (protobuf);
//! - `/summary` `nsbsim.Summary` (protobuf, [`RunSummary`]), once, last, at the run's end.
//!
//! The nsbsim schemas are in [`proto`]; logs written before them (JSON) still read.
//!
//! [`live`] serves the same channels to Foxglove over WebSocket while a run goes on.
//!
//! Attachments `world.toml` (the file as written) and `resolved.toml` (every
//! default and command-line override filled in); metadata `nsbsim`.

mod background;
mod bounds;
mod events;
pub mod layout;
#[cfg(feature = "live")]
pub mod live;
#[cfg(not(feature = "live"))]
#[path = "live_off.rs"]
mod live;
pub mod proto;
pub mod raw;
mod reader;
mod record;
pub mod recover;
pub(crate) mod scene;
pub mod size;
mod summary;
mod time;
mod walk;
mod writer;

pub use background::BackgroundLog;
pub use events::Event;
pub(crate) use reader::parse_log_with;
pub use reader::{parse_log, read_log, LogData, LogReadError, RawMessage};
#[cfg(feature = "report")]
pub(crate) use reader::{read_log_bytes, visit_log};
pub(crate) use record::TickRecord;
pub use summary::{AgentSummary, Collision, Extreme, PhaseSummary, RunSummary, INNER_TOLERANCE};
pub use time::nanos;
pub(crate) use time::timestamp;
pub(crate) use walk::OnDamage;
pub use walk::MAX_CHUNK_BYTES;
pub use writer::{LogError, LogWriter, RunMeta, CHUNK_BYTES};

use serde::{Deserialize, Serialize};

pub const AGENTS_TOPIC: &str = "/agents";
pub const METRICS_TOPIC: &str = "/metrics";
/// The scene's topics, one per entity type, in the order each update writes
/// them (`log::scene::SceneLayer`). On a seek Foxglove clears the 3D scene
/// and backfills the last message of each topic only, so each type needs its
/// own topic to be drawn whole after a seek.
pub const SCENE_TOPICS: [&str; 6] = [
    "/scene/obstacles",
    "/scene/rings",
    "/scene/moving_obstacles",
    "/scene/agents",
    "/scene/trails",
    "/scene/formation",
];
/// The one scene topic of logs written before [`SCENE_TOPICS`]; still read.
pub const LEGACY_SCENE_TOPIC: &str = "/scene";
pub const EVENTS_TOPIC: &str = "/events";
pub const SUMMARY_TOPIC: &str = "/summary";
pub const WORLD_ATTACHMENT: &str = "world.toml";
pub const RESOLVED_ATTACHMENT: &str = "resolved.toml";
pub const METADATA_NAME: &str = "nsbsim";
pub const AGENTS_SCHEMA: &str = "nsbsim.Agents";
pub const METRICS_SCHEMA: &str = "nsbsim.Metrics";
pub const SUMMARY_SCHEMA: &str = "nsbsim.Summary";

/// One agent in one logged tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentMsg {
    pub id: usize,
    /// Position, m.
    pub q: [f64; 2],
    /// Velocity, m/s.
    pub v: [f64; 2],
    /// Reference position `q_r`, m.
    pub q_r: [f64; 2],
    /// Shaped reference velocity `q̇_r`, m/s.
    pub v_r: [f64; 2],
    /// Inner-loop error `q̃ = q − q_r`, m.
    pub q_tilde: [f64; 2],
    /// Sliding variable `σ`.
    pub sigma: [f64; 2],
    /// Applied control force `τ` (after saturation, without disturbance), N.
    pub force: [f64; 2],
    /// Parameter estimate `Θ̂ = [mass, damping, g_x, g_y]` after this tick's
    /// adaptive update (the force used the value before it).
    pub theta: [f64; 4],
    /// Clearance to the nearest obstacle, m; null without obstacles.
    pub clearance: Option<f64>,
    /// Index of the nearest obstacle; null without obstacles.
    pub obstacle: Option<usize>,
    pub avoiding: bool,
    pub saturated: bool,
    /// Desired point `P_i(t)`, m.
    pub desired: [f64; 2],
    /// `‖q − P_i(t)‖`, m.
    pub position_error: f64,
    /// The agent has failed (`fail_at`); absent (false) while it is alive.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub failed: bool,
    /// With `[noise]`: the position the controller read, m; absent without noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_q: Option<[f64; 2]>,
    /// With `[noise]`: the velocity the controller read, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_v: Option<[f64; 2]>,
    /// The velocity `v_o` of the nearest obstacle, m/s, as the agent sees it;
    /// absent when that obstacle is still (every fixed obstacle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacle_velocity: Option<[f64; 2]>,
    /// Speed `‖v‖`, m/s (0 in logs written before it).
    #[serde(default)]
    pub speed: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentsMsg {
    /// Simulated time, s.
    pub t: f64,
    pub agents: Vec<AgentMsg>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsMsg {
    pub t: f64,
    pub max_position_error: f64,
    /// Null in a world without obstacles.
    pub min_clearance: Option<f64>,
    /// Largest `‖τ‖∞` over the agents, N.
    pub max_force: f64,
    /// `‖mean q − b_d(t)‖`, m.
    pub barycenter_error: f64,
    /// Largest `‖q̃‖` over the agents, m.
    pub max_q_tilde: f64,
    /// Smallest clearance over every tick since the previous logged tick.
    pub window_min_clearance: Option<f64>,
    /// Largest `‖τ‖∞` over every tick since the previous logged tick.
    pub window_max_force: f64,
    /// Largest speed `‖v‖` over the live agents, m/s (0 in logs written before it).
    #[serde(default)]
    pub max_speed: f64,
}

/// The world a log ran: its `resolved.toml` (every default and command-line
/// override filled in), or, when that is missing or does not validate (a log
/// from an older nsbsim), `world.toml` with the logged controller and duration,
/// and a note saying so. `Err` says why neither gives a world.
pub fn world_of(
    data: &LogData,
    path: &std::path::Path,
) -> Result<(crate::world::World, Option<String>), String> {
    use crate::world::{ControllerKind, World};
    let name = format!("{} (embedded world)", path.display());
    let resolved = data
        .resolved_text
        .as_deref()
        .map(|t| World::parse(t, &name));
    let first_error = match resolved {
        Some(Ok(w)) => return Ok((w, None)),
        Some(Err(e)) => Some(e.to_string()),
        None => None,
    };
    let Some(text) = data.world_text.as_deref() else {
        return Err(first_error.unwrap_or_else(|| {
            format!(
                "{} holds no world (no world.toml or resolved.toml attachment)",
                path.display()
            )
        }));
    };
    let mut world = World::parse(text, &name)
        .map_err(|e| first_error.clone().unwrap_or_else(|| e.to_string()))?;
    let md = &data.metadata;
    if let Some(kind) = md
        .get("controller")
        .and_then(|c| c.parse::<ControllerKind>().ok())
    {
        world.controller.kind = kind;
    }
    if let Some(d) = md.get("duration").and_then(|d| d.parse::<f64>().ok()) {
        world.simulation.duration = d;
    }
    let note = format!(
        "world.toml with the logged controller and duration ({})",
        first_error.map_or("no resolved.toml".into(), |e| format!(
            "resolved.toml does not validate: {}",
            e.trim()
        ))
    );
    Ok((world, Some(note)))
}
