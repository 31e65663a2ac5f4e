//! The run log: one MCAP file per run, the contract other tools read.
//!
//! Channels (log time = simulated time in ns):
//! - `/agents`  `nsbsim.Agents` (protobuf), one per logged tick;
//! - `/controller` `nsbsim.controller.<law>.Controller` (protobuf, its schema
//!   built from the law's logged names: [`ControllerSchema`]), one per logged
//!   tick, when the law logs values;
//! - `/metrics` `nsbsim.Metrics` (protobuf), one per logged tick;
//! - `/network` `nsbsim.Network` (protobuf), one per logged tick, and its
//!   scene `/scene/network`, in worlds whose `[network]` is not `complete`
//!   ([`logs_network`]);
//! - `/scene/…` `foxglove.SceneUpdate` (protobuf), one topic per entity type
//!   ([`SCENE_TOPICS`]: a seek in Foxglove shows the last message of each topic);
//! - `/events`  `foxglove.Log` (protobuf);
//! - `/summary` `nsbsim.Summary` (protobuf, [`RunSummary`]), once, last, at the run's end.
//!
//! The nsbsim messages are defined once, in `proto/nsbsim.proto`; [`proto`]
//! holds the Rust types `build.rs` generates from it, and what the run writes
//! and the readers read are those types ([`AgentsMsg`], [`AgentMsg`] and
//! [`MetricsMsg`] are their names here).
//!
//! [`live`] serves the same channels to Foxglove over WebSocket while a run goes on.
//!
//! Attachments `world.toml` (the file as written) and `resolved.toml` (every
//! default and command-line override filled in); metadata `nsbsim`.

mod background;
mod bounds;
mod controller;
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
pub(crate) use controller::ControllerDecoder;
pub use controller::{ControllerLog, ControllerSchema, ControllerTick};
pub use events::Event;
pub(crate) use reader::parse_log_with;
pub use reader::{parse_log, read_log, LogData, LogReadError, RawMessage};
#[cfg(feature = "report")]
pub(crate) use reader::{read_log_bytes, visit_log, Visited};
pub(crate) use record::{Place, TickRecord};
pub use summary::{
    AgentSummary, Collision, Extreme, NetworkSummary, PhaseSummary, RunSummary, INNER_TOLERANCE,
};
pub use time::nanos;
pub(crate) use time::timestamp;
pub(crate) use walk::OnDamage;
pub use walk::MAX_CHUNK_BYTES;
pub(crate) use writer::log_every;
pub use writer::{LogError, LogWriter, RunMeta, CHUNK_BYTES};

/// One agent in one logged tick, as `/agents` carries it (f32 values; its
/// f64 views are methods).
pub use proto::Agent as AgentMsg;
/// One `/agents` message: `t` and every agent, `agents[i]` being agent `i`.
pub use proto::Agents as AgentsMsg;
/// One `/metrics` message.
pub use proto::Metrics as MetricsMsg;
/// One `/network` message: the graph in force at a logged tick.
pub use proto::Network as NetworkMsg;

pub const AGENTS_TOPIC: &str = "/agents";
/// The law's own values ([`ControllerSchema`]), one message per logged tick
/// at which a law ran, in runs whose law logs any.
pub const CONTROLLER_TOPIC: &str = "/controller";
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
/// The communication graph ([`NetworkMsg`]) and its drawing, only in worlds
/// that [`logs_network`]; not among [`SCENE_TOPICS`], so every other log keeps
/// its channels.
pub const NETWORK_TOPIC: &str = "/network";
pub const NETWORK_SCENE_TOPIC: &str = "/scene/network";
pub const EVENTS_TOPIC: &str = "/events";
pub const SUMMARY_TOPIC: &str = "/summary";
pub const WORLD_ATTACHMENT: &str = "world.toml";
pub const RESOLVED_ATTACHMENT: &str = "resolved.toml";
pub const METADATA_NAME: &str = "nsbsim";
pub const AGENTS_SCHEMA: &str = "nsbsim.Agents";
pub const METRICS_SCHEMA: &str = "nsbsim.Metrics";
pub const SUMMARY_SCHEMA: &str = "nsbsim.Summary";
pub const NETWORK_SCHEMA: &str = "nsbsim.Network";

/// Whether a run of `world` writes `/network` and `/scene/network`: its
/// `[network]` (or one of its phases) is not `complete`. A complete graph of
/// n agents is n² edges, which say nothing a reader does not know.
pub fn logs_network(world: &crate::world::World) -> bool {
    use crate::world::GraphKind;
    let n = &world.network;
    n.kind != GraphKind::Complete || n.phases.iter().any(|p| p.kind != GraphKind::Complete)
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
