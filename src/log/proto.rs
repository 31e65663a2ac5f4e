//! The protobuf encoding of `/agents`, `/metrics` and `/summary`.
//!
//! The messages are hand-written `prost` structs (no `protoc`, no build
//! script); [`SCHEMA`] describes the same messages once more, and from it come
//! both the `FileDescriptorSet` each MCAP schema record carries (what a
//! generic viewer such as Foxglove decodes with) and the `.proto` text the
//! README documents. A test decodes the structs' bytes with that descriptor,
//! so the two cannot drift apart.
//!
//! Why twice: `prost-build` with `protox` would generate the structs from one
//! `.proto`, but needs a build script and a dozen crates this project does not
//! otherwise build (none are in its lock file), and a generated file cannot
//! carry the doc comments; the test keeps the two copies equal instead.
//!
//! The in-memory types ([`AgentsMsg`], [`MetricsMsg`], [`RunSummary`]) stay
//! what the rest of the crate reads; this module only converts.

use std::sync::OnceLock;

use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet,
    OneofDescriptorProto,
};

use super::{
    AgentMsg, AgentSummary, AgentsMsg, Collision, Extreme, MetricsMsg, PhaseSummary, RunSummary,
};

/// The protobuf package of nsbsim's messages.
pub const PACKAGE: &str = "nsbsim";
/// The file name inside the descriptor set.
pub const FILE_NAME: &str = "nsbsim.proto";

/// A vector of one agent-tick, m or m/s or N: `foxglove.Vector2`'s shape, in
/// `float` (f32: the log's per-agent values are for viewing and plotting; the
/// run computes in f64, and the checks and `/summary` keep f64).
#[derive(Clone, Copy, PartialEq, Message)]
pub struct Vec2 {
    #[prost(float, tag = "1")]
    pub x: f32,
    #[prost(float, tag = "2")]
    pub y: f32,
}

/// The parameter estimate `Θ̂ = [m, d, g_x, g_y]` of one agent-tick, f32.
#[derive(Clone, Copy, PartialEq, Message)]
pub struct Theta {
    #[prost(float, tag = "1")]
    pub mass: f32,
    #[prost(float, tag = "2")]
    pub damping: f32,
    #[prost(float, tag = "3")]
    pub g_x: f32,
    #[prost(float, tag = "4")]
    pub g_y: f32,
}

/// `Θ̂` in f64: `/summary`'s final estimate.
#[derive(Clone, Copy, PartialEq, Message)]
pub struct Theta64 {
    #[prost(double, tag = "1")]
    pub mass: f64,
    #[prost(double, tag = "2")]
    pub damping: f64,
    #[prost(double, tag = "3")]
    pub g_x: f64,
    #[prost(double, tag = "4")]
    pub g_y: f64,
}

/// One agent in one logged tick. `agents[i]` is agent `i` (the world's order),
/// so there is no id on the wire (tag 1 was `id` before f32, never reuse it).
#[derive(Clone, PartialEq, Message)]
pub struct Agent {
    #[prost(message, optional, tag = "2")]
    pub q: Option<Vec2>,
    #[prost(message, optional, tag = "3")]
    pub v: Option<Vec2>,
    #[prost(message, optional, tag = "4")]
    pub q_r: Option<Vec2>,
    #[prost(message, optional, tag = "5")]
    pub v_r: Option<Vec2>,
    #[prost(message, optional, tag = "6")]
    pub q_tilde: Option<Vec2>,
    #[prost(message, optional, tag = "7")]
    pub sigma: Option<Vec2>,
    #[prost(message, optional, tag = "8")]
    pub force: Option<Vec2>,
    #[prost(message, optional, tag = "9")]
    pub theta: Option<Theta>,
    #[prost(float, optional, tag = "10")]
    pub clearance: Option<f32>,
    #[prost(uint32, optional, tag = "11")]
    pub obstacle: Option<u32>,
    #[prost(bool, tag = "12")]
    pub avoiding: bool,
    #[prost(bool, tag = "13")]
    pub saturated: bool,
    #[prost(message, optional, tag = "14")]
    pub desired: Option<Vec2>,
    #[prost(float, tag = "15")]
    pub position_error: f32,
    #[prost(bool, tag = "16")]
    pub failed: bool,
    #[prost(message, optional, tag = "17")]
    pub measured_q: Option<Vec2>,
    #[prost(message, optional, tag = "18")]
    pub measured_v: Option<Vec2>,
    #[prost(message, optional, tag = "19")]
    pub obstacle_velocity: Option<Vec2>,
    #[prost(float, tag = "20")]
    pub speed: f32,
}

#[derive(Clone, PartialEq, Message)]
pub struct Agents {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(message, repeated, tag = "2")]
    pub agents: Vec<Agent>,
}

#[derive(Clone, PartialEq, Message)]
pub struct Metrics {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub max_position_error: f64,
    #[prost(double, optional, tag = "3")]
    pub min_clearance: Option<f64>,
    #[prost(double, tag = "4")]
    pub max_force: f64,
    #[prost(double, tag = "5")]
    pub barycenter_error: f64,
    #[prost(double, tag = "6")]
    pub max_q_tilde: f64,
    #[prost(double, optional, tag = "7")]
    pub window_min_clearance: Option<f64>,
    #[prost(double, tag = "8")]
    pub window_max_force: f64,
    #[prost(double, tag = "9")]
    pub max_speed: f64,
}

#[derive(Clone, Copy, PartialEq, Message)]
pub struct ExtremeMsg {
    #[prost(double, tag = "1")]
    pub value: f64,
    #[prost(double, tag = "2")]
    pub t: f64,
    #[prost(uint32, optional, tag = "3")]
    pub other: Option<u32>,
}

#[derive(Clone, PartialEq, Message)]
pub struct AgentSummaryMsg {
    #[prost(uint32, tag = "1")]
    pub id: u32,
    #[prost(double, tag = "2")]
    pub final_position_error: f64,
    #[prost(double, optional, tag = "3")]
    pub settled_since: Option<f64>,
    #[prost(double, optional, tag = "4")]
    pub inner_settled_since: Option<f64>,
    #[prost(message, optional, tag = "5")]
    pub min_clearance: Option<ExtremeMsg>,
    #[prost(message, optional, tag = "6")]
    pub min_separation: Option<ExtremeMsg>,
    #[prost(message, optional, tag = "7")]
    pub peak_force: Option<ExtremeMsg>,
    #[prost(message, optional, tag = "8")]
    pub final_theta: Option<Theta64>,
    #[prost(uint64, tag = "9")]
    pub ticks_avoiding: u64,
    #[prost(uint64, tag = "10")]
    pub ticks_saturated: u64,
    #[prost(message, optional, tag = "11")]
    pub stall: Option<ExtremeMsg>,
    #[prost(message, optional, tag = "12")]
    pub longest_stall: Option<ExtremeMsg>,
    #[prost(double, optional, tag = "13")]
    pub failed_at: Option<f64>,
    #[prost(uint64, tag = "14")]
    pub ticks_live: u64,
    #[prost(uint64, tag = "15")]
    pub switches: u64,
    #[prost(bool, tag = "16")]
    pub avoiding: bool,
    #[prost(message, optional, tag = "17")]
    pub peak_speed: Option<ExtremeMsg>,
}

#[derive(Clone, PartialEq, Message)]
pub struct CollisionMsg {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(string, tag = "2")]
    pub first: String,
    #[prost(string, tag = "3")]
    pub second: String,
    #[prost(uint32, tag = "4")]
    pub agent: u32,
}

#[derive(Clone, PartialEq, Message)]
pub struct Summary {
    #[prost(string, tag = "1")]
    pub world: String,
    #[prost(string, tag = "2")]
    pub controller: String,
    #[prost(bool, tag = "3")]
    pub completed: bool,
    #[prost(string, optional, tag = "4")]
    pub stop_reason: Option<String>,
    #[prost(uint64, tag = "5")]
    pub ticks: u64,
    #[prost(double, tag = "6")]
    pub t_end: f64,
    #[prost(double, tag = "7")]
    pub formation_tolerance: f64,
    #[prost(double, tag = "8")]
    pub settle_window: f64,
    #[prost(message, repeated, tag = "9")]
    pub agents: Vec<AgentSummaryMsg>,
    #[prost(message, repeated, tag = "10")]
    pub collisions: Vec<CollisionMsg>,
    #[prost(message, repeated, tag = "11")]
    pub phases: Vec<PhaseMsg>,
    #[prost(double, optional, tag = "12")]
    pub max_stall: Option<f64>,
}

/// How fast the formation settled after one phase started.
#[derive(Clone, Copy, PartialEq, Message)]
pub struct PhaseMsg {
    #[prost(double, tag = "1")]
    pub start: f64,
    #[prost(double, optional, tag = "2")]
    pub settled_at: Option<f64>,
    #[prost(double, optional, tag = "3")]
    pub below_since: Option<f64>,
}

// ---- the schema, once more, as data -------------------------------------------------

/// A field's type in [`SCHEMA`]: a scalar or one of the package's messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ty {
    Double,
    Float,
    Uint32,
    Uint64,
    Bool,
    String,
    Msg(&'static str),
}

/// `plain` (proto3 implicit presence), `optional` (may be absent) or `repeated`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    Plain,
    Optional,
    Repeated,
}

use Rule::{Optional as Opt, Plain, Repeated as Rep};
use Ty::{Bool, Double, Float, Msg, Uint32, Uint64};

/// Every message of the package: name, then its fields (name, tag, type, rule).
/// Message-typed fields are always optional in proto3 (absent = not set).
pub type MessageSchema = (&'static str, &'static [(&'static str, u32, Ty, Rule)]);

pub const SCHEMA: &[MessageSchema] = &[
    ("Vec2", &[("x", 1, Float, Plain), ("y", 2, Float, Plain)]),
    (
        "Theta",
        &[
            ("mass", 1, Float, Plain),
            ("damping", 2, Float, Plain),
            ("g_x", 3, Float, Plain),
            ("g_y", 4, Float, Plain),
        ],
    ),
    (
        "Theta64",
        &[
            ("mass", 1, Double, Plain),
            ("damping", 2, Double, Plain),
            ("g_x", 3, Double, Plain),
            ("g_y", 4, Double, Plain),
        ],
    ),
    (
        "Agent",
        &[
            ("q", 2, Msg("Vec2"), Plain),
            ("v", 3, Msg("Vec2"), Plain),
            ("q_r", 4, Msg("Vec2"), Plain),
            ("v_r", 5, Msg("Vec2"), Plain),
            ("q_tilde", 6, Msg("Vec2"), Plain),
            ("sigma", 7, Msg("Vec2"), Plain),
            ("force", 8, Msg("Vec2"), Plain),
            ("theta", 9, Msg("Theta"), Plain),
            ("clearance", 10, Float, Opt),
            ("obstacle", 11, Uint32, Opt),
            ("avoiding", 12, Bool, Plain),
            ("saturated", 13, Bool, Plain),
            ("desired", 14, Msg("Vec2"), Plain),
            ("position_error", 15, Float, Plain),
            ("failed", 16, Bool, Plain),
            ("measured_q", 17, Msg("Vec2"), Plain),
            ("measured_v", 18, Msg("Vec2"), Plain),
            ("obstacle_velocity", 19, Msg("Vec2"), Plain),
            ("speed", 20, Float, Plain),
        ],
    ),
    (
        "Agents",
        &[("t", 1, Double, Plain), ("agents", 2, Msg("Agent"), Rep)],
    ),
    (
        "Metrics",
        &[
            ("t", 1, Double, Plain),
            ("max_position_error", 2, Double, Plain),
            ("min_clearance", 3, Double, Opt),
            ("max_force", 4, Double, Plain),
            ("barycenter_error", 5, Double, Plain),
            ("max_q_tilde", 6, Double, Plain),
            ("window_min_clearance", 7, Double, Opt),
            ("window_max_force", 8, Double, Plain),
            ("max_speed", 9, Double, Plain),
        ],
    ),
    (
        "Extreme",
        &[
            ("value", 1, Double, Plain),
            ("t", 2, Double, Plain),
            ("other", 3, Uint32, Opt),
        ],
    ),
    (
        "AgentSummary",
        &[
            ("id", 1, Uint32, Plain),
            ("final_position_error", 2, Double, Plain),
            ("settled_since", 3, Double, Opt),
            ("inner_settled_since", 4, Double, Opt),
            ("min_clearance", 5, Msg("Extreme"), Plain),
            ("min_separation", 6, Msg("Extreme"), Plain),
            ("peak_force", 7, Msg("Extreme"), Plain),
            ("final_theta", 8, Msg("Theta64"), Plain),
            ("ticks_avoiding", 9, Uint64, Plain),
            ("ticks_saturated", 10, Uint64, Plain),
            ("stall", 11, Msg("Extreme"), Plain),
            ("longest_stall", 12, Msg("Extreme"), Plain),
            ("failed_at", 13, Double, Opt),
            ("ticks_live", 14, Uint64, Plain),
            ("switches", 15, Uint64, Plain),
            ("avoiding", 16, Bool, Plain),
            ("peak_speed", 17, Msg("Extreme"), Plain),
        ],
    ),
    (
        "Collision",
        &[
            ("t", 1, Double, Plain),
            ("first", 2, Ty::String, Plain),
            ("second", 3, Ty::String, Plain),
            ("agent", 4, Uint32, Plain),
        ],
    ),
    (
        "Phase",
        &[
            ("start", 1, Double, Plain),
            ("settled_at", 2, Double, Opt),
            ("below_since", 3, Double, Opt),
        ],
    ),
    (
        "Summary",
        &[
            ("world", 1, Ty::String, Plain),
            ("controller", 2, Ty::String, Plain),
            ("completed", 3, Bool, Plain),
            ("stop_reason", 4, Ty::String, Opt),
            ("ticks", 5, Uint64, Plain),
            ("t_end", 6, Double, Plain),
            ("formation_tolerance", 7, Double, Plain),
            ("settle_window", 8, Double, Plain),
            ("agents", 9, Msg("AgentSummary"), Rep),
            ("collisions", 10, Msg("Collision"), Rep),
            ("phases", 11, Msg("Phase"), Rep),
            ("max_stall", 12, Double, Opt),
        ],
    ),
];

fn field(name: &str, tag: u32, ty: Ty, rule: Rule, oneof: Option<i32>) -> FieldDescriptorProto {
    let (t, type_name) = match ty {
        Ty::Double => (Type::Double, None),
        Ty::Float => (Type::Float, None),
        Ty::Uint32 => (Type::Uint32, None),
        Ty::Uint64 => (Type::Uint64, None),
        Ty::Bool => (Type::Bool, None),
        Ty::String => (Type::String, None),
        Ty::Msg(m) => (Type::Message, Some(format!(".{PACKAGE}.{m}"))),
    };
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(tag as i32),
        label: Some(if rule == Rep {
            Label::Repeated
        } else {
            Label::Optional
        } as i32),
        r#type: Some(t as i32),
        type_name,
        json_name: Some(name.into()),
        oneof_index: oneof,
        proto3_optional: oneof.map(|_| true),
        ..Default::default()
    }
}

/// The package as a `FileDescriptorProto` (proto3; `optional` fields carry the
/// synthetic one-of that `protoc` gives them).
pub fn file_descriptor() -> FileDescriptorProto {
    let message_type = SCHEMA
        .iter()
        .map(|&(name, fields)| {
            let mut oneof_decl = Vec::new();
            let field = fields
                .iter()
                .map(|&(f, tag, ty, rule)| {
                    let oneof = (rule == Opt).then(|| {
                        oneof_decl.push(OneofDescriptorProto {
                            name: Some(format!("_{f}")),
                            options: None,
                        });
                        oneof_decl.len() as i32 - 1
                    });
                    field(f, tag, ty, rule, oneof)
                })
                .collect();
            DescriptorProto {
                name: Some(name.into()),
                field,
                oneof_decl,
                ..Default::default()
            }
        })
        .collect();
    FileDescriptorProto {
        name: Some(FILE_NAME.into()),
        package: Some(PACKAGE.into()),
        message_type,
        syntax: Some("proto3".into()),
        ..Default::default()
    }
}

/// The encoded `FileDescriptorSet` that every nsbsim schema record carries.
pub fn descriptor_set() -> &'static [u8] {
    static SET: OnceLock<Vec<u8>> = OnceLock::new();
    SET.get_or_init(|| {
        FileDescriptorSet {
            file: vec![file_descriptor()],
        }
        .encode_to_vec()
    })
}

/// [`SCHEMA`] as `.proto` source (what the README shows).
pub fn proto_text() -> String {
    let mut s = format!("syntax = \"proto3\";\npackage {PACKAGE};\n");
    for &(name, fields) in SCHEMA {
        s += &format!("\nmessage {name} {{\n");
        for &(f, tag, ty, rule) in fields {
            let ty = match ty {
                Ty::Double => "double",
                Ty::Float => "float",
                Ty::Uint32 => "uint32",
                Ty::Uint64 => "uint64",
                Ty::Bool => "bool",
                Ty::String => "string",
                Ty::Msg(m) => m,
            };
            let rule = match rule {
                Plain => "",
                Opt => "optional ",
                Rep => "repeated ",
            };
            s += &format!("  {rule}{ty} {f} = {tag};\n");
        }
        s += "}\n";
    }
    s
}

// ---- conversions ----------------------------------------------------------------------

// The log's per-agent values are f32: rounding to nearest is the one loss.
fn v2(v: [f64; 2]) -> Option<Vec2> {
    Some(Vec2 {
        x: v[0] as f32,
        y: v[1] as f32,
    })
}

fn arr(v: Option<Vec2>) -> [f64; 2] {
    v.map_or([0.0; 2], |v| [v.x.into(), v.y.into()])
}

fn theta(t: [f64; 4]) -> Option<Theta> {
    Some(Theta {
        mass: t[0] as f32,
        damping: t[1] as f32,
        g_x: t[2] as f32,
        g_y: t[3] as f32,
    })
}

fn theta_arr(t: Option<Theta>) -> [f64; 4] {
    t.map_or([0.0; 4], |t| {
        [t.mass.into(), t.damping.into(), t.g_x.into(), t.g_y.into()]
    })
}

fn theta64(t: [f64; 4]) -> Option<Theta64> {
    Some(Theta64 {
        mass: t[0],
        damping: t[1],
        g_x: t[2],
        g_y: t[3],
    })
}

fn theta64_arr(t: Option<Theta64>) -> [f64; 4] {
    t.map_or([0.0; 4], |t| [t.mass, t.damping, t.g_x, t.g_y])
}

impl From<&AgentMsg> for Agent {
    fn from(a: &AgentMsg) -> Agent {
        Agent {
            q: v2(a.q),
            v: v2(a.v),
            q_r: v2(a.q_r),
            v_r: v2(a.v_r),
            q_tilde: v2(a.q_tilde),
            sigma: v2(a.sigma),
            force: v2(a.force),
            theta: theta(a.theta),
            clearance: a.clearance.map(|c| c as f32),
            obstacle: a.obstacle.map(|o| o as u32),
            avoiding: a.avoiding,
            saturated: a.saturated,
            desired: v2(a.desired),
            position_error: a.position_error as f32,
            failed: a.failed,
            measured_q: a.measured_q.and_then(v2),
            measured_v: a.measured_v.and_then(v2),
            obstacle_velocity: a.obstacle_velocity.and_then(v2),
            speed: a.speed as f32,
        }
    }
}

impl Agent {
    /// Agent `id` (its index in `agents`) back in memory, in f64.
    fn into_msg(self, id: usize) -> AgentMsg {
        AgentMsg {
            id,
            q: arr(self.q),
            v: arr(self.v),
            q_r: arr(self.q_r),
            v_r: arr(self.v_r),
            q_tilde: arr(self.q_tilde),
            sigma: arr(self.sigma),
            force: arr(self.force),
            theta: theta_arr(self.theta),
            clearance: self.clearance.map(f64::from),
            obstacle: self.obstacle.map(|o| o as usize),
            avoiding: self.avoiding,
            saturated: self.saturated,
            desired: arr(self.desired),
            position_error: self.position_error.into(),
            failed: self.failed,
            measured_q: self.measured_q.map(|m| arr(Some(m))),
            measured_v: self.measured_v.map(|m| arr(Some(m))),
            obstacle_velocity: self.obstacle_velocity.map(|m| arr(Some(m))),
            speed: self.speed.into(),
        }
    }
}

impl From<Agents> for AgentsMsg {
    fn from(m: Agents) -> AgentsMsg {
        AgentsMsg {
            t: m.t,
            agents: m
                .agents
                .into_iter()
                .enumerate()
                .map(|(i, a)| a.into_msg(i))
                .collect(),
        }
    }
}

/// An `/agents` payload: this version's f32 `nsbsim.Agents`, or the f64 one
/// that nsbsim wrote before (its doubles do not decode as floats, and the
/// reverse, so a payload is never taken for the other version).
pub fn decode_agents(payload: &[u8]) -> Result<AgentsMsg, prost::DecodeError> {
    match Agents::decode(payload) {
        Ok(m) => Ok(m.into()),
        Err(e) => legacy::Agents::decode(payload)
            .map(Into::into)
            .map_err(|_| e),
    }
}

/// `/agents` as nsbsim wrote it before f32 (every value f64, with `id`): read only.
mod legacy {
    use prost::Message;

    use super::super::{AgentMsg, AgentsMsg};

    #[derive(Clone, Copy, PartialEq, Message)]
    pub struct Vec2 {
        #[prost(double, tag = "1")]
        pub x: f64,
        #[prost(double, tag = "2")]
        pub y: f64,
    }

    #[derive(Clone, Copy, PartialEq, Message)]
    pub struct Theta {
        #[prost(double, tag = "1")]
        pub mass: f64,
        #[prost(double, tag = "2")]
        pub damping: f64,
        #[prost(double, tag = "3")]
        pub g_x: f64,
        #[prost(double, tag = "4")]
        pub g_y: f64,
    }

    #[derive(Clone, PartialEq, Message)]
    pub struct Agent {
        #[prost(uint32, tag = "1")]
        pub id: u32,
        #[prost(message, optional, tag = "2")]
        pub q: Option<Vec2>,
        #[prost(message, optional, tag = "3")]
        pub v: Option<Vec2>,
        #[prost(message, optional, tag = "4")]
        pub q_r: Option<Vec2>,
        #[prost(message, optional, tag = "5")]
        pub v_r: Option<Vec2>,
        #[prost(message, optional, tag = "6")]
        pub q_tilde: Option<Vec2>,
        #[prost(message, optional, tag = "7")]
        pub sigma: Option<Vec2>,
        #[prost(message, optional, tag = "8")]
        pub force: Option<Vec2>,
        #[prost(message, optional, tag = "9")]
        pub theta: Option<Theta>,
        #[prost(double, optional, tag = "10")]
        pub clearance: Option<f64>,
        #[prost(uint32, optional, tag = "11")]
        pub obstacle: Option<u32>,
        #[prost(bool, tag = "12")]
        pub avoiding: bool,
        #[prost(bool, tag = "13")]
        pub saturated: bool,
        #[prost(message, optional, tag = "14")]
        pub desired: Option<Vec2>,
        #[prost(double, tag = "15")]
        pub position_error: f64,
        #[prost(bool, tag = "16")]
        pub failed: bool,
        #[prost(message, optional, tag = "17")]
        pub measured_q: Option<Vec2>,
        #[prost(message, optional, tag = "18")]
        pub measured_v: Option<Vec2>,
    }

    #[derive(Clone, PartialEq, Message)]
    pub struct Agents {
        #[prost(double, tag = "1")]
        pub t: f64,
        #[prost(message, repeated, tag = "2")]
        pub agents: Vec<Agent>,
    }

    fn arr(v: Option<Vec2>) -> [f64; 2] {
        v.map_or([0.0; 2], |v| [v.x, v.y])
    }

    impl From<Agents> for AgentsMsg {
        fn from(m: Agents) -> AgentsMsg {
            AgentsMsg {
                t: m.t,
                agents: m
                    .agents
                    .into_iter()
                    .map(|a| AgentMsg {
                        id: a.id as usize,
                        q: arr(a.q),
                        v: arr(a.v),
                        q_r: arr(a.q_r),
                        v_r: arr(a.v_r),
                        q_tilde: arr(a.q_tilde),
                        sigma: arr(a.sigma),
                        force: arr(a.force),
                        theta: a
                            .theta
                            .map_or([0.0; 4], |t| [t.mass, t.damping, t.g_x, t.g_y]),
                        clearance: a.clearance,
                        obstacle: a.obstacle.map(|o| o as usize),
                        avoiding: a.avoiding,
                        saturated: a.saturated,
                        desired: arr(a.desired),
                        position_error: a.position_error,
                        failed: a.failed,
                        measured_q: a.measured_q.map(|m| [m.x, m.y]),
                        measured_v: a.measured_v.map(|m| [m.x, m.y]),
                        obstacle_velocity: None,
                        speed: a.v.map_or(0.0, |v| v.x.hypot(v.y)),
                    })
                    .collect(),
            }
        }
    }
}

impl From<&MetricsMsg> for Metrics {
    fn from(m: &MetricsMsg) -> Metrics {
        Metrics {
            t: m.t,
            max_position_error: m.max_position_error,
            min_clearance: m.min_clearance,
            max_force: m.max_force,
            barycenter_error: m.barycenter_error,
            max_q_tilde: m.max_q_tilde,
            window_min_clearance: m.window_min_clearance,
            window_max_force: m.window_max_force,
            max_speed: m.max_speed,
        }
    }
}

impl From<Metrics> for MetricsMsg {
    fn from(m: Metrics) -> MetricsMsg {
        MetricsMsg {
            t: m.t,
            max_position_error: m.max_position_error,
            min_clearance: m.min_clearance,
            max_force: m.max_force,
            barycenter_error: m.barycenter_error,
            max_q_tilde: m.max_q_tilde,
            window_min_clearance: m.window_min_clearance,
            window_max_force: m.window_max_force,
            max_speed: m.max_speed,
        }
    }
}

fn extreme(e: Option<Extreme>) -> Option<ExtremeMsg> {
    e.map(|e| ExtremeMsg {
        value: e.value,
        t: e.t,
        other: e.other.map(|o| o as u32),
    })
}

fn extreme_back(e: Option<ExtremeMsg>) -> Option<Extreme> {
    e.map(|e| Extreme {
        value: e.value,
        t: e.t,
        other: e.other.map(|o| o as usize),
    })
}

impl From<&RunSummary> for Summary {
    fn from(s: &RunSummary) -> Summary {
        Summary {
            world: s.world.clone(),
            controller: s.controller.clone(),
            completed: s.completed,
            stop_reason: s.stop_reason.clone(),
            ticks: s.ticks,
            t_end: s.t_end,
            formation_tolerance: s.formation_tolerance,
            settle_window: s.settle_window,
            agents: s
                .agents
                .iter()
                .map(|a| AgentSummaryMsg {
                    id: a.id as u32,
                    final_position_error: a.final_position_error,
                    settled_since: a.settled_since,
                    inner_settled_since: a.inner_settled_since,
                    min_clearance: extreme(a.min_clearance),
                    min_separation: extreme(a.min_separation),
                    peak_force: extreme(a.peak_force),
                    final_theta: theta64(a.final_theta),
                    ticks_avoiding: a.ticks_avoiding,
                    ticks_saturated: a.ticks_saturated,
                    stall: extreme(a.stall),
                    longest_stall: extreme(a.longest_stall),
                    failed_at: a.failed_at,
                    ticks_live: a.ticks_live,
                    switches: a.switches,
                    avoiding: a.avoiding,
                    peak_speed: extreme(a.peak_speed),
                })
                .collect(),
            collisions: s
                .collisions
                .iter()
                .map(|c| CollisionMsg {
                    t: c.t,
                    first: c.first.clone(),
                    second: c.second.clone(),
                    agent: c.agent as u32,
                })
                .collect(),
            phases: s
                .phases
                .iter()
                .map(|p| PhaseMsg {
                    start: p.start,
                    settled_at: p.settled_at,
                    below_since: p.below_since,
                })
                .collect(),
            max_stall: s.max_stall,
        }
    }
}

impl From<Summary> for RunSummary {
    fn from(s: Summary) -> RunSummary {
        RunSummary {
            world: s.world,
            controller: s.controller,
            completed: s.completed,
            stop_reason: s.stop_reason,
            ticks: s.ticks,
            t_end: s.t_end,
            formation_tolerance: s.formation_tolerance,
            settle_window: s.settle_window,
            agents: s
                .agents
                .into_iter()
                .map(|a| AgentSummary {
                    id: a.id as usize,
                    final_position_error: a.final_position_error,
                    settled_since: a.settled_since,
                    inner_settled_since: a.inner_settled_since,
                    min_clearance: extreme_back(a.min_clearance),
                    min_separation: extreme_back(a.min_separation),
                    peak_force: extreme_back(a.peak_force),
                    final_theta: theta64_arr(a.final_theta),
                    ticks_avoiding: a.ticks_avoiding,
                    ticks_saturated: a.ticks_saturated,
                    stall: extreme_back(a.stall),
                    longest_stall: extreme_back(a.longest_stall),
                    failed_at: a.failed_at,
                    ticks_live: a.ticks_live,
                    switches: a.switches,
                    avoiding: a.avoiding,
                    peak_speed: extreme_back(a.peak_speed),
                })
                .collect(),
            collisions: s
                .collisions
                .into_iter()
                .map(|c| Collision {
                    t: c.t,
                    first: c.first,
                    second: c.second,
                    agent: c.agent as usize,
                })
                .collect(),
            phases: s
                .phases
                .into_iter()
                .map(|p| PhaseSummary {
                    start: p.start,
                    settled_at: p.settled_at,
                    below_since: p.below_since,
                })
                .collect(),
            max_stall: s.max_stall,
            // Not in the log's summary message yet (branch `proto` owns it): the run's own checks have it.
            network: None,
        }
    }
}

/// `summary` as `/summary`'s payload.
pub fn encode_summary(summary: &RunSummary) -> Vec<u8> {
    Summary::from(summary).encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_struct_field_is_in_the_schema_with_its_tag() {
        // The derive and SCHEMA agree: a message with every field set, encoded by
        // prost, has exactly the tags SCHEMA lists (no more, no fewer).
        fn tags(bytes: &[u8]) -> Vec<u32> {
            let mut buf = bytes;
            let mut out = Vec::new();
            while !buf.is_empty() {
                let (tag, wire) = prost::encoding::decode_key(&mut buf).unwrap();
                out.push(tag);
                prost::encoding::skip_field(wire, tag, &mut buf, Default::default()).unwrap();
            }
            out
        }
        let schema = |name: &str| -> Vec<u32> {
            SCHEMA
                .iter()
                .find(|m| m.0 == name)
                .unwrap()
                .1
                .iter()
                .map(|f| f.1)
                .collect()
        };
        let v = v2([1.0, 2.0]);
        let agent = Agent {
            q: v,
            v,
            q_r: v,
            v_r: v,
            q_tilde: v,
            sigma: v,
            force: v,
            theta: theta([1.0; 4]),
            clearance: Some(1.0),
            obstacle: Some(1),
            avoiding: true,
            saturated: true,
            desired: v,
            position_error: 1.0,
            failed: true,
            measured_q: v,
            measured_v: v,
            obstacle_velocity: v,
            speed: 1.0,
        };
        assert_eq!(tags(&agent.encode_to_vec()), schema("Agent"));
        let metrics = Metrics {
            t: 1.0,
            max_position_error: 1.0,
            min_clearance: Some(1.0),
            max_force: 1.0,
            barycenter_error: 1.0,
            max_q_tilde: 1.0,
            window_min_clearance: Some(1.0),
            window_max_force: 1.0,
            max_speed: 1.0,
        };
        assert_eq!(tags(&metrics.encode_to_vec()), schema("Metrics"));
        let extreme = ExtremeMsg {
            value: 1.0,
            t: 1.0,
            other: Some(1),
        };
        assert_eq!(tags(&extreme.encode_to_vec()), schema("Extreme"));
        let e = Some(extreme);
        let a = AgentSummaryMsg {
            id: 1,
            final_position_error: 1.0,
            settled_since: Some(1.0),
            inner_settled_since: Some(1.0),
            min_clearance: e,
            min_separation: e,
            peak_force: e,
            final_theta: theta64([1.0; 4]),
            ticks_avoiding: 1,
            ticks_saturated: 1,
            stall: e,
            longest_stall: e,
            failed_at: Some(1.0),
            ticks_live: 1,
            switches: 1,
            avoiding: true,
            peak_speed: e,
        };
        assert_eq!(tags(&a.encode_to_vec()), schema("AgentSummary"));
        let c = CollisionMsg {
            t: 1.0,
            first: "a".into(),
            second: "b".into(),
            agent: 1,
        };
        assert_eq!(tags(&c.encode_to_vec()), schema("Collision"));
        let s = Summary {
            world: "w".into(),
            controller: "c".into(),
            completed: true,
            stop_reason: Some("r".into()),
            ticks: 1,
            t_end: 1.0,
            formation_tolerance: 1.0,
            settle_window: 1.0,
            agents: vec![a],
            collisions: vec![c],
            phases: vec![PhaseMsg {
                start: 1.0,
                settled_at: Some(1.0),
                below_since: Some(1.0),
            }],
            max_stall: Some(1.0),
        };
        assert_eq!(tags(&s.encode_to_vec()), schema("Summary"));
        let agents = Agents {
            t: 1.0,
            agents: vec![agent],
        };
        assert_eq!(tags(&agents.encode_to_vec()), schema("Agents"));
        assert_eq!(
            tags(&theta([1.0; 4]).unwrap().encode_to_vec()),
            schema("Theta")
        );
        assert_eq!(
            tags(&theta64([1.0; 4]).unwrap().encode_to_vec()),
            schema("Theta64")
        );
        assert_eq!(tags(&v.unwrap().encode_to_vec()), schema("Vec2"));
    }

    fn agent_msg(id: usize, x: f64) -> AgentMsg {
        AgentMsg {
            id,
            q: [x, -x],
            v: [0.1, 0.2],
            q_r: [x, 0.0],
            v_r: [1.0 / 3.0, 0.0],
            q_tilde: [0.0, -x],
            sigma: [1e-7, 0.0],
            force: [20.0, -20.0],
            theta: [1.0, 0.01, 0.0, -9.81],
            clearance: Some(x / 7.0),
            obstacle: Some(3),
            avoiding: true,
            saturated: false,
            desired: [x + 0.5, 1.0],
            position_error: x.abs() / 3.0,
            failed: false,
            measured_q: Some([x, 2.0]),
            measured_v: None,
            obstacle_velocity: Some([0.5, -0.25]),
            speed: 0.5,
        }
    }

    #[test]
    fn agents_read_back_as_the_nearest_f32_with_their_index_as_id() {
        let msg = AgentsMsg {
            t: 1.25,
            agents: (0..3)
                .map(|i| agent_msg(i, 12.345_678_9 * i as f64))
                .collect(),
        };
        let wire = Agents {
            t: msg.t,
            agents: msg.agents.iter().map(Agent::from).collect(),
        };
        let back = decode_agents(&wire.encode_to_vec()).unwrap();
        assert_eq!(back.t, 1.25);
        assert_eq!(back.agents.len(), 3);
        let f = |x: f64| f64::from(x as f32);
        for (a, b) in msg.agents.iter().zip(&back.agents) {
            assert_eq!(b.id, a.id);
            assert_eq!(b.q, a.q.map(f));
            assert_eq!(b.v_r, a.v_r.map(f));
            assert_eq!(b.theta, a.theta.map(f));
            assert_eq!(b.clearance, a.clearance.map(f));
            assert_eq!(b.position_error, f(a.position_error));
            assert_eq!(b.measured_q, a.measured_q.map(|m| m.map(f)));
            assert_eq!(b.measured_v, None);
            assert_eq!((b.obstacle, b.avoiding, b.failed), (Some(3), true, false));
            // f32 keeps 24 bits: the relative error is at most 2^-24.
            for (x, y) in a.q.iter().zip(&b.q) {
                assert!((x - y).abs() <= x.abs() * 2f64.powi(-24), "{x} {y}");
            }
        }
        assert_ne!(
            back.agents[1].q, msg.agents[1].q,
            "12.3456789 is not an f32"
        );
    }

    #[test]
    fn logs_of_the_f64_encoding_still_read_and_are_never_taken_for_f32() {
        // The f64 encoding predates obstacle velocities.
        let m = AgentMsg {
            obstacle_velocity: None,
            // Read from v: the f64 encoding has no speed.
            speed: 0.1f64.hypot(0.2),
            ..agent_msg(4, 2.0_f64.sqrt())
        };
        let v = |p: [f64; 2]| Some(legacy::Vec2 { x: p[0], y: p[1] });
        let old = legacy::Agents {
            t: 0.5,
            agents: vec![legacy::Agent {
                id: 4,
                q: v(m.q),
                v: v(m.v),
                q_r: v(m.q_r),
                v_r: v(m.v_r),
                q_tilde: v(m.q_tilde),
                sigma: v(m.sigma),
                force: v(m.force),
                theta: Some(legacy::Theta {
                    mass: m.theta[0],
                    damping: m.theta[1],
                    g_x: m.theta[2],
                    g_y: m.theta[3],
                }),
                clearance: m.clearance,
                obstacle: Some(3),
                avoiding: true,
                saturated: false,
                desired: v(m.desired),
                position_error: m.position_error,
                failed: false,
                measured_q: m.measured_q.and_then(v),
                measured_v: None,
            }],
        };
        let bytes = old.encode_to_vec();
        assert!(Agents::decode(&*bytes).is_err());
        let back = decode_agents(&bytes).unwrap();
        assert_eq!(back.agents, vec![m.clone()], "exact: f64 in, f64 out");
        let new = Agents {
            t: 0.5,
            agents: vec![Agent::from(&m)],
        }
        .encode_to_vec();
        assert!(legacy::Agents::decode(&*new).is_err());
        assert!(decode_agents(&bytes[..bytes.len() - 3]).is_err());
    }

    #[test]
    fn absent_values_stay_absent_and_present_zeros_stay_present() {
        let mut m = MetricsMsg {
            t: 0.0,
            max_position_error: 0.0,
            min_clearance: None,
            max_force: 0.0,
            barycenter_error: 0.0,
            max_q_tilde: 0.0,
            window_min_clearance: Some(0.0),
            window_max_force: 0.0,
            max_speed: 0.0,
        };
        let back = MetricsMsg::from(Metrics::decode(&*Metrics::from(&m).encode_to_vec()).unwrap());
        assert_eq!(back, m);
        m.min_clearance = Some(0.0);
        m.window_min_clearance = None;
        let back = MetricsMsg::from(Metrics::decode(&*Metrics::from(&m).encode_to_vec()).unwrap());
        assert_eq!(back, m);
    }
}
