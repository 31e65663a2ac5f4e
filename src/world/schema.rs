//! The world file's TOML schema: what a person writes, with the spec's defaults.
//!
//! Every struct denies unknown keys so a typo is an error, not a silent default.

use serde::{Deserialize, Serialize};

use crate::geometry::{Motion, Obstacle};

/// One world file as written. [`super::World`] is the resolved form a run uses.
///
/// Built by the loader (`load.rs`), section by section, and serialised back by
/// [`super::World::to_toml`]; never deserialised as a whole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct WorldFile {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) description: String,
    pub(crate) simulation: Simulation,
    #[serde(default)]
    pub(crate) controller: ControllerParams,
    #[serde(default)]
    pub(crate) missions: Missions,
    pub(crate) formation: Formation,
    #[serde(default, skip_serializing_if = "AgentSpec::is_empty")]
    pub(crate) agent_defaults: AgentSpec,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) agents: Vec<AgentSpec>,
    /// Generated agents, after the `[[agents]]` entries, in file order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) agent_groups: Vec<AgentGroup>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) disturbance: Option<Disturbance>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) noise: Option<Noise>,
    #[serde(default, skip_serializing_if = "Network::is_default")]
    pub(crate) network: Network,
    #[serde(default)]
    pub(crate) checks: ChecksSpec,
    pub(crate) obstacles: Vec<ObstacleEntry>,
    /// Generated obstacles, after the `[[obstacles]]` entries, in file order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) obstacle_fields: Vec<ObstacleField>,
}

/// One `[[obstacles]]` entry: its shape and, for a moving obstacle, its motion keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct ObstacleEntry {
    #[serde(flatten)]
    pub(crate) shape: Obstacle,
    #[serde(flatten)]
    pub(crate) motion: Motion,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
/// `[simulation]`: the step, the length and the rates of a run.
pub struct Simulation {
    /// Physics and control step, s.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Seeds every random number of the run.
    #[serde(default)]
    pub seed: u64,
    /// Rate of the `/agents` and `/metrics` channels, Hz; every tick when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_rate: Option<f64>,
    /// Rate of the `/scene` channel, Hz.
    #[serde(default = "default_scene_rate")]
    pub scene_rate: f64,
    /// Rate of perception and the controller, Hz (it must divide `1/dt`):
    /// between control ticks the force is held (zero-order hold). Every
    /// tick when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control_rate: Option<f64>,
}

fn default_dt() -> f64 {
    0.005
}
fn default_scene_rate() -> f64 {
    20.0
}

/// `[controller] kind`: the control law a world runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// The paper's nonsingular fast terminal sliding mode.
    Nftsm,
    /// The baseline of Figures 4(b) and 7(b): `c2 = 0`, `c_s = 0`.
    Asymptotic,
    /// Baseline: artificial potential fields (Khatib 1986), `[controller.apf]`.
    Apf,
    /// ORCA velocities (van den Berg et al. 2011) tracked by the NFTSM inner loop, `[controller.orca]`.
    Orca,
    /// Baseline: a PD tracker filtered by control barrier functions
    /// (Wang, Ames, Egerstedt 2017), `[controller.cbf]`.
    Cbf,
}

impl ControllerKind {
    /// Every kind, in the order `--help` lists them.
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::Nftsm,
        ControllerKind::Asymptotic,
        ControllerKind::Apf,
        ControllerKind::Orca,
        ControllerKind::Cbf,
    ];

    /// The name a world file, a log's metadata and `--controller` use.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Nftsm => "nftsm",
            ControllerKind::Asymptotic => "asymptotic",
            ControllerKind::Apf => "apf",
            ControllerKind::Orca => "orca",
            ControllerKind::Cbf => "cbf",
        }
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a [`ControllerKind`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller kind `{0}`: expected nftsm, asymptotic, apf, orca or cbf")]
pub struct UnknownControllerKind(pub String);

/// Parses a kind's [`ControllerKind::name`], in any case (a log's metadata
/// was written by `Display`, older ones by other spellings of it).
///
/// ```
/// use nsbsim::world::ControllerKind;
/// assert_eq!("Asymptotic".parse(), Ok(ControllerKind::Asymptotic));
/// assert!("pid".parse::<ControllerKind>().is_err());
/// ```
impl std::str::FromStr for ControllerKind {
    type Err = UnknownControllerKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ControllerKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownControllerKind(s.to_string()))
    }
}

/// `[controller]`; defaults from the spec's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct ControllerParams {
    /// The control law.
    pub kind: ControllerKind,
    /// 1/s: linear gain of the sliding surface.
    pub c1: f64,
    /// Gain of the surface's fractional term.
    pub c2: f64,
    /// `r = r1/r2`, odd integers, 1/2 < r < 1.
    pub r: [i64; 2],
    /// m: ε, below which the surface's fractional term is its C¹ continuation.
    pub eps: f64,
    /// N·s/m: c_σ, the law's linear gain on σ.
    pub c_sigma: f64,
    /// Gain of the law's fractional term.
    pub c_s: f64,
    /// `s = s1/s2`, odd integers, 0 < s < 1.
    pub s: [i64; 2],
    /// Γ⁻¹ of the adaptive law.
    pub adapt_gain: f64,
    /// 1/s: γ, the adaptive law's leakage.
    pub leakage: f64,
    /// Lower bounds of the estimate Θ̂, `[mass, damping, g_x, g_y]`.
    pub theta_min: [f64; 4],
    /// Upper bounds of the estimate Θ̂, `[mass, damping, g_x, g_y]`.
    pub theta_max: [f64; 4],
    /// Skip the adaptive update on a tick whose force was clamped.
    pub freeze_on_saturation: bool,
    /// m/s²; `inf` turns reference shaping off.
    pub accel_limit: f64,
    /// m/s; `inf` turns task-velocity saturation off.
    pub speed_limit: f64,
    /// The `apf` baseline's gains; written out only when not the defaults, so
    /// the NSB worlds' resolved files (and logs) stay as they were.
    #[serde(skip_serializing_if = "ApfParams::is_default")]
    pub apf: ApfParams,
    /// The `orca` kind's parameters; written out only when not the defaults.
    #[serde(skip_serializing_if = "OrcaParams::is_default")]
    pub orca: OrcaParams,
    /// The `cbf` baseline's parameters; written out only when not the defaults.
    #[serde(skip_serializing_if = "CbfParams::is_default")]
    pub cbf: CbfParams,
}

/// `[controller.apf]`: artificial potential fields (Khatib 1986).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct ApfParams {
    /// N/m: attraction to the formation point `P_i(t)`.
    pub kp: f64,
    /// N·s/m: damping of the velocity error to the formation velocity `V(t)`.
    pub kd: f64,
    /// N·m²: repulsion gain η of the obstacles.
    pub eta: f64,
    /// m: influence distance d0 of an obstacle (clearance beyond it: no push).
    pub d0: f64,
    /// N·m²: repulsion gain of the nearest other agent (0: off; needs the
    /// separation mission in `missions.priority` for agents to be perceived).
    pub eta_agent: f64,
    /// m: influence distance of the nearest other agent.
    pub d0_agent: f64,
}

impl Default for ApfParams {
    fn default() -> Self {
        Self {
            kp: 1.0,
            kd: 3.0,
            eta: 200.0,
            d0: 5.0,
            eta_agent: 0.0,
            d0_agent: 2.0,
        }
    }
}

impl ApfParams {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `[controller.orca]`: ORCA (van den Berg, Guy, Lin, Manocha 2011) gives the
/// reference velocity that the NFTSM inner loop tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct OrcaParams {
    /// s: how far ahead collisions with other agents are avoided.
    pub time_horizon: f64,
    /// s: how far ahead collisions with obstacles are avoided.
    pub obstacle_time_horizon: f64,
    /// m: other agents (and moving obstacles) whose surface is nearer than this are neighbours.
    pub neighbour_distance: f64,
    /// At most this many nearest other live agents constrain an agent.
    pub max_neighbours: usize,
    /// m/s: the largest ORCA velocity.
    pub max_speed: f64,
    /// 1/s: preferred velocity `V(t) + gain·(P_i(t) − q_i)`.
    pub gain: f64,
    /// m: kept between agents beyond the sum of their radii.
    pub agent_margin: f64,
    /// m: kept from obstacles beyond the agent's radius.
    pub obstacle_margin: f64,
}

impl Default for OrcaParams {
    fn default() -> Self {
        Self {
            time_horizon: 2.0,
            obstacle_time_horizon: 1.0,
            neighbour_distance: 10.0,
            max_neighbours: 10,
            max_speed: 5.0,
            gain: 1.0,
            agent_margin: 0.2,
            obstacle_margin: 0.5,
        }
    }
}

impl OrcaParams {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `[controller.cbf]`: a nominal PD tracker filtered by the double-integrator
/// barrier certificates of Wang, Ames and Egerstedt (IEEE T-RO 2017).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct CbfParams {
    /// 1/s²: the nominal acceleration's gain on the error to `P_i(t)`.
    pub kp: f64,
    /// 1/s: its gain on the velocity error to `V(t)`.
    pub kd: f64,
    /// m: the clearance to an obstacle the barrier keeps (`D_s`).
    pub safe_distance: f64,
    /// m: the clearance to another agent the barrier keeps (0: no agent barrier).
    pub safe_distance_agent: f64,
    /// s/m²: γ of the class-K function in `ḣ ≥ −γ h³`.
    pub gamma: f64,
    /// m: obstacles and agents within this clearance get a constraint.
    pub reach: f64,
}

impl Default for CbfParams {
    fn default() -> Self {
        Self {
            kp: 1.0,
            kd: 2.0,
            safe_distance: 1.5,
            safe_distance_agent: 1.0,
            gamma: 1.0,
            reach: 10.0,
        }
    }
}

impl CbfParams {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Nftsm,
            c1: 1.0,
            c2: 0.5,
            r: [5, 7],
            eps: 0.01,
            c_sigma: 4.0,
            c_s: 2.0,
            s: [3, 5],
            adapt_gain: 0.5,
            leakage: 0.001,
            theta_min: [0.2, 0.0, -5.0, -5.0],
            theta_max: [5.0, 5.0, 5.0, 5.0],
            freeze_on_saturation: true,
            accel_limit: 10.0,
            speed_limit: 8.0,
            apf: ApfParams::default(),
            orca: OrcaParams::default(),
            cbf: CbfParams::default(),
        }
    }
}

impl ControllerParams {
    /// The surface's exponent `r1/r2`.
    pub fn r(&self) -> f64 {
        self.r[0] as f64 / self.r[1] as f64
    }
    /// The law's exponent `s1/s2`.
    pub fn s(&self) -> f64 {
        self.s[0] as f64 / self.s[1] as f64
    }
}

/// A mission of `[missions] priority`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MissionKind {
    /// Agents avoid the obstacles (`[missions.avoidance]`).
    Avoidance,
    /// Agents avoid each other (`[missions.separation]`).
    Separation,
    /// The formation and its barycenter (`[missions.formation]`, `[missions.barycenter]`).
    Motion,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
/// `[missions]`: what the NSB law composes, by priority.
pub struct Missions {
    /// Highest priority first.
    pub priority: Vec<MissionKind>,
    /// Δ_ς: the gain on the formation's shape.
    pub formation: GainMission,
    /// λ_b: the gain on the barycenter.
    pub barycenter: GainMission,
    /// Obstacles.
    pub avoidance: AvoidanceMission,
    /// Used when `priority` names `"separation"`.
    pub separation: SeparationMission,
}

impl Default for Missions {
    fn default() -> Self {
        Self {
            priority: vec![MissionKind::Avoidance, MissionKind::Motion],
            formation: GainMission { gain: 0.5 },
            barycenter: GainMission { gain: 0.5 },
            avoidance: AvoidanceMission::default(),
            separation: SeparationMission::default(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
/// A mission with one gain (`[missions.formation]`, `[missions.barycenter]`).
pub struct GainMission {
    /// 1/s.
    pub gain: f64,
}

/// The defaults that tell `[missions.avoidance]` and `[missions.separation]` apart.
pub trait RepulsionDefaults {
    /// m: the default `safe_distance`.
    const SAFE_DISTANCE: f64;
    /// m: the default `activation_distance`.
    const ACTIVATION_DISTANCE: f64;
    /// `Some` for the mission that stacks rows (`max_active`), `None` where the key is not allowed.
    const MAX_ACTIVE: Option<usize>;
}

/// The defaults of `[missions.avoidance]`: obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObstacleDefaults;

impl RepulsionDefaults for ObstacleDefaults {
    const SAFE_DISTANCE: f64 = 5.0;
    const ACTIVATION_DISTANCE: f64 = 8.0;
    const MAX_ACTIVE: Option<usize> = Some(1);
}

/// The defaults of `[missions.separation]`: other agents, surface to surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentDefaults;

impl RepulsionDefaults for AgentDefaults {
    const SAFE_DISTANCE: f64 = 1.0;
    const ACTIVATION_DISTANCE: f64 = 2.5;
    const MAX_ACTIVE: Option<usize> = None;
}

/// One avoidance-like mission (step 4 and "Missions beyond the paper"):
/// obstacles (`[missions.avoidance]`) or other agents as moving obstacles
/// (`[missions.separation]`), told apart only by their defaults `D`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, bound = "")]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct RepulsionParams<D: RepulsionDefaults> {
    /// `d_i`, m: the clearance the mission keeps.
    pub safe_distance: f64,
    /// m: the mission turns on when the clearance falls below this.
    pub activation_distance: f64,
    /// m: …and off when it rises above this (hysteresis); default
    /// `activation_distance + 1`, filled in when the world is resolved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release_distance: Option<f64>,
    /// `ϱ_i`.
    pub robustness: f64,
    /// Raise both thresholds by the distance needed to stop the approach.
    pub braking: bool,
    /// κ: the smallest tangential share of the motion velocity kept while
    /// the motion velocity points into the obstacle (0 = off).
    pub sidestep: f64,
    /// Avoidance only: up to this many obstacles at once give the task's rows
    /// (default 1, filled in when the world is resolved).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_active: Option<usize>,
    #[serde(skip)]
    defaults: std::marker::PhantomData<D>,
}

impl<D: RepulsionDefaults> Default for RepulsionParams<D> {
    fn default() -> Self {
        Self {
            safe_distance: D::SAFE_DISTANCE,
            activation_distance: D::ACTIVATION_DISTANCE,
            release_distance: None,
            robustness: 0.5,
            braking: true,
            sidestep: 0.2,
            max_active: None,
            defaults: std::marker::PhantomData,
        }
    }
}

impl<D: RepulsionDefaults> RepulsionParams<D> {
    /// `d_rel`, m.
    pub(crate) fn release(&self) -> f64 {
        self.release_distance
            .unwrap_or(self.activation_distance + 1.0)
    }

    /// How many rows at once (1 for separation, which has one nearest agent).
    pub(crate) fn max_active(&self) -> usize {
        self.max_active.or(D::MAX_ACTIVE).unwrap_or(1)
    }

    /// Every default filled in: what a resolved world holds.
    pub(crate) fn resolved(mut self) -> Self {
        self.release_distance = Some(self.release());
        self.max_active = self.max_active.or(D::MAX_ACTIVE);
        self
    }
}

/// `[missions.avoidance]`.
pub(crate) type AvoidanceMission = RepulsionParams<ObstacleDefaults>;

/// `[missions.separation]`: agents as moving obstacles to each other, with
/// distances between agents' surfaces.
pub(crate) type SeparationMission = RepulsionParams<AgentDefaults>;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
/// `[formation]`: the desired points, how they move, and their phases.
pub struct Formation {
    /// Desired positions at t = 0, one per agent (or generated from `shape`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<[f64; 2]>,
    /// Instead of `points`: a generated shape, one point per agent (`None`
    /// once resolved: the points are generated then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) shape: Option<FormationShape>,
    /// The formation's constant velocity, m/s.
    #[serde(default)]
    pub velocity: [f64; 2],
    /// A polyline the desired barycenter follows at `speed` from its first
    /// point, stopping at its last (then `velocity` must be zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<[f64; 2]>>,
    /// m/s along `waypoints`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Turn the formation with the heading of the waypoints' segment.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub rotate: bool,
    /// Formation changes, in increasing `at`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<Phase>,
}

/// `[[formation.phases]]`: from `at` on, a new shape and/or velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct Phase {
    /// s: when the phase starts.
    pub at: f64,
    /// The new shape, one point per agent (only their offsets from their mean count).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
    /// The new constant velocity, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 2]>,
}

/// `[agent_defaults]` and each `[[agents]]` entry; an agent's keys override the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AgentSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) start: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) mass: Option<f64>,
    /// Linear damping force coefficient, N·s/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) damping: Option<f64>,
    /// Constant force on the body, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) bias: Option<[f64; 2]>,
    /// Per-component force bound, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_force: Option<f64>,
    /// The controller's initial `[mass, damping, g_x, g_y]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) estimate: Option<[f64; 4]>,
    /// s: from this time the agent is uncontrolled (τ = 0), an obstacle to the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) fail_at: Option<f64>,
}

impl AgentSpec {
    pub(crate) fn is_empty(&self) -> bool {
        self == &AgentSpec::default()
    }
}

/// `[noise]`: Gaussian sensor noise on what the controller reads (step 1),
/// standard deviations per component, from one generator seeded by
/// `[simulation] seed`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct Noise {
    /// σ_q, m.
    pub position: f64,
    /// σ_v, m/s.
    pub velocity: f64,
}

/// Unknown to the controller: agent i gets `[ax sin(wx t + i), ay cos(wy t + 2i)]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct Disturbance {
    /// N: `[ax, ay]`.
    pub amplitude: [f64; 2],
    /// rad/s: `[wx, wy]`.
    pub frequency: [f64; 2],
}

impl Disturbance {
    pub(crate) fn force(&self, agent: usize, t: f64) -> [f64; 2] {
        let i = agent as f64;
        [
            self.amplitude[0] * libm::sin(self.frequency[0] * t + i),
            self.amplitude[1] * libm::cos(self.frequency[1] * t + 2.0 * i),
        ]
    }
}

/// `[checks]` as written; resolved into [`super::Checks`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ChecksSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) min_clearance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) min_separation: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_force: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) formation_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) settle_by: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) no_collisions: Option<bool>,
    /// s: a settle time counts only if the error then stays below the tolerance this long.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) settle_window: Option<f64>,
    /// s: longest an agent may stay above the tolerance without a new minimum of its error
    /// (default `DEFAULT_MAX_STALL`; 0 turns the check off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_stall: Option<f64>,
    /// Largest share (0–1) of an agent's live ticks with its force at the bound (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_saturated_share: Option<f64>,
    /// Most avoidance switches (on or off) per simulated second of an agent (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_switch_rate: Option<f64>,
    /// m/s: the largest speed `‖v‖` of a live agent (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_speed: Option<f64>,
    /// s after each formation phase starts: by then every error is below the tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) settle_within: Option<f64>,
    /// The smallest algebraic connectivity λ₂ of the communication graph at a logged tick (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) min_connectivity: Option<f64>,
    /// s: the longest the communication graph may stay disconnected at a stretch (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_disconnected: Option<f64>,
}

/// `[formation] shape = {kind, spacing, origin}`: the formation's points generated
/// for however many agents the world has (see `src/world/generate.rs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FormationShape {
    pub(crate) kind: ShapeKind,
    /// m: between neighbouring points.
    pub(crate) spacing: f64,
    /// The shape's centre (the mean of its points); default the agents' mean start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) origin: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum ShapeKind {
    /// Rows along x, `ceil(sqrt(n))` points per row.
    Grid,
    /// Evenly on a circle whose neighbouring points are `spacing` apart.
    Circle,
    /// A V with its apex ahead (+x), arms at 45°.
    Wedge,
    /// A line abreast, along y.
    Line,
}

/// `grid = {rows, cols, spacing, origin}`: point (r, c) at `origin + spacing·[c, r]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GridSpec {
    pub(crate) rows: u64,
    pub(crate) cols: u64,
    /// m, between neighbouring centres.
    pub(crate) spacing: f64,
    /// The first point (row 0, column 0).
    #[serde(default)]
    pub(crate) origin: [f64; 2],
}

/// `random = {count, region, min_gap, seed}`: `count` centres drawn uniformly in
/// `region = [[x0, y0], [x1, y1]]`, each pair of surfaces at least `min_gap` apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RandomSpec {
    pub(crate) count: u64,
    pub(crate) region: [[f64; 2]; 2],
    /// m between the surfaces of any two generated entities (their bounding discs).
    #[serde(default)]
    pub(crate) min_gap: f64,
    /// Default: `[simulation] seed` plus the entry's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) seed: Option<u64>,
}

/// `[[agent_groups]]`: agents placed by `grid` or `random`, every other key a
/// default for the group (over `[agent_defaults]`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AgentGroup {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) grid: Option<GridSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) random: Option<RandomSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) mass: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) bias: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) max_force: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) estimate: Option<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) fail_at: Option<f64>,
}

impl AgentGroup {
    /// A group with an agent entry's keys (its start ignored) and no placement.
    pub(crate) fn from_spec(a: &AgentSpec) -> AgentGroup {
        AgentGroup {
            grid: None,
            random: None,
            radius: a.radius,
            mass: a.mass,
            damping: a.damping,
            bias: a.bias,
            max_force: a.max_force,
            estimate: a.estimate,
            fail_at: a.fail_at,
        }
    }

    /// The group's keys as an agent entry without a start.
    pub(crate) fn spec(&self) -> AgentSpec {
        AgentSpec {
            start: None,
            radius: self.radius,
            mass: self.mass,
            damping: self.damping,
            bias: self.bias,
            max_force: self.max_force,
            estimate: self.estimate,
            fail_at: self.fail_at,
        }
    }
}

/// The shape every obstacle of an `[[obstacle_fields]]` entry has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum FieldShape {
    Point,
    Circle,
    Rectangle,
}

/// `[[obstacle_fields]]`: obstacles of one `shape` placed by `random` (or `grid`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ObstacleField {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) grid: Option<GridSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) random: Option<RandomSpec>,
    pub(crate) shape: FieldShape,
    /// m, a circle's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) radius: Option<f64>,
    /// `[width, height]`, a rectangle's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) size: Option<[f64; 2]>,
    /// rad, a rectangle's (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) angle: Option<f64>,
}

/// How the communication graph is built (`[network] kind`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraphKind {
    /// Everyone hears everyone: today's centralised motion mission, bit for bit.
    #[default]
    Complete,
    /// Agents within `range` m of each other, recomputed every tick as they move.
    Range,
    /// The explicit `edges`, directed when `directed = true`.
    Edges,
    /// Each agent hears its `k` nearest others (directed: i hears j need not mean j hears i).
    KNearest,
}

/// One `[[network.phases]]` entry: from `at` s on, this graph replaces the one before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct NetworkPhase {
    /// s, > 0, increasing from phase to phase.
    pub at: f64,
    /// How the phase's graph is built.
    #[serde(default)]
    pub kind: GraphKind,
    /// m, for `kind = "range"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    /// `[from, to]` pairs (agent indices), for `kind = "edges"`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub edges: Vec<[usize; 2]>,
    /// Whether `edges` are one-way (`[j, i]`: i hears j); both ways when false.
    #[serde(default)]
    pub directed: bool,
    /// For `kind = "k_nearest"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<usize>,
}

/// `[network]`: who hears whom, what the leaders know, and how far agents sense.
/// The default (`kind = "complete"`, nothing else) is the centralised controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive] // read through `World`; changed only by a validated path
pub struct Network {
    /// How the graph is built.
    pub kind: GraphKind,
    /// m, for `kind = "range"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    /// `[from, to]` pairs (agent indices), for `kind = "edges"`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub edges: Vec<[usize; 2]>,
    /// Whether `edges` are one-way (`[j, i]`: i hears j); both ways when false.
    pub directed: bool,
    /// For `kind = "k_nearest"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<usize>,
    /// Later graphs, each from its `at` on.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<NetworkPhase>,
    /// 1/s: rate at which each working link drops out (0: never).
    pub drop_rate: f64,
    /// s: mean duration of an outage (exponentially distributed).
    pub outage: f64,
    /// The agents that know the formation's velocity and barycenter.
    pub leaders: Vec<usize>,
    /// 1/s: gain κ of the distributed estimator of velocity and barycenter.
    pub estimator_gain: f64,
    /// s: age of every message, a whole number of ticks.
    pub delay: f64,
    /// m: obstacles and other agents farther than this are not perceived (`inf`: all are).
    pub sensing_range: f64,
}

impl Default for Network {
    fn default() -> Network {
        Network {
            kind: GraphKind::Complete,
            range: None,
            edges: Vec::new(),
            directed: false,
            k: None,
            phases: Vec::new(),
            drop_rate: 0.0,
            outage: 1.0,
            leaders: vec![0],
            estimator_gain: 2.0,
            delay: 0.0,
            sensing_range: f64::INFINITY,
        }
    }
}

impl Network {
    /// The default: no `[network]` table is written back for it.
    pub(crate) fn is_default(&self) -> bool {
        self == &Network::default()
    }

    /// Whether the motion mission is the distributed one (any graph but the complete
    /// one, anywhere in the run, or drop-outs).
    pub(crate) fn is_distributed(&self) -> bool {
        self.kind != GraphKind::Complete
            || self.phases.iter().any(|p| p.kind != GraphKind::Complete)
            || self.drop_rate > 0.0
    }
}
