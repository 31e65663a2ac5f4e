//! `nsbsim layout`: a Foxglove layout that fits one world. The shipped
//! `foxglove/nsbsim-layout.json` plots agents 0–4 by index, which is empty
//! series in a world of four and misses most of a swarm; this one plots the
//! world's own agents (up to [`LAYOUT_AGENTS_MAX`]), the worst first when a
//! log says which are worst, beside the `/metrics` aggregates, and the law's
//! own values from `/controller` (the NSB law's θ̂, σ and q̃; every value of
//! another law). The 3D view and the events panel are the shipped layout's.

use std::io::Read;
use std::path::Path;

use serde_json::{json, Value};

use super::{read_log, world_of, AgentMsg, LogData, LogReadError, CONTROLLER_TOPIC};
use crate::world::{World, WorldErrors};

#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    #[error(transparent)]
    World(#[from] WorldErrors),
    #[error(transparent)]
    Log(#[from] LogReadError),
    #[error("{path}: {message}")]
    NoWorld { path: String, message: String },
}

/// Whether `path` starts like an MCAP file (else it is read as a world).
fn is_log(path: &Path) -> bool {
    let mut head = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| head.as_slice() == mcap::MAGIC)
}

/// The plan for a world file, or for a log (ranked by its results).
pub fn plan_for(path: &Path, limit: usize) -> Result<LayoutPlan, LayoutError> {
    if !is_log(path) {
        return Ok(LayoutPlan::for_world(&World::load(path)?, limit));
    }
    let data = read_log(path)?;
    let (world, _) = world_of(&data, path).map_err(|message| LayoutError::NoWorld {
        path: path.display().to_string(),
        message,
    })?;
    Ok(LayoutPlan::for_log(&data, &world, limit))
}

/// Agents plotted at most: more series than this are unreadable in one plot.
pub const LAYOUT_AGENTS_MAX: usize = 8;

/// The shipped layout, whose 3D and events panels every generated one keeps.
const SHIPPED: &str = include_str!("../../foxglove/nsbsim-layout.json");

/// One series colour per plotted agent (the shipped layout's first five, then three more).
const COLORS: [&str; LAYOUT_AGENTS_MAX] = [
    "#4e98e2", "#f5774d", "#f7df71", "#5cd6a9", "#a395e2", "#e05f5f", "#8dc63f", "#d07bd0",
];

/// Which agents a layout plots, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutPlan {
    /// The world's name, for the panel titles.
    pub world: String,
    /// How many agents the world has.
    pub agent_count: usize,
    /// The agents plotted (indices into the world's agents), first shown first.
    pub agents: Vec<usize>,
    /// Whether `agents` are the worst by final position error (from a log's
    /// summary), or the first by index.
    pub worst_first: bool,
    /// The world has a communication graph (`[network]`): λ₂ gets a plot.
    pub network: bool,
    /// The values the law logs per agent (`/controller`'s fields).
    pub values: Vec<String>,
}

impl LayoutPlan {
    /// The world's first `limit` agents by index (a world has no results yet).
    pub fn for_world(world: &World, limit: usize) -> LayoutPlan {
        let n = world.agents.len();
        LayoutPlan {
            world: world.name.clone(),
            agent_count: n,
            agents: (0..n.min(limit)).collect(),
            worst_first: false,
            network: world.network.is_distributed(),
            values: crate::control::logged_names(world.controller.kind)
                .into_iter()
                .map(String::from)
                .collect(),
        }
    }

    /// The `limit` agents with the largest final position error in the log's
    /// summary (ties and non-numbers by index); a log without a summary (a
    /// killed run) ranks by its last `/agents` message, and one without either
    /// by index.
    pub fn for_log(data: &LogData, world: &World, limit: usize) -> LayoutPlan {
        let n = world.agents.len();
        let errors: Option<Vec<f64>> = match (&data.summary, data.agents.last()) {
            (Some(s), _) if s.agents.len() == n => {
                Some(s.agents.iter().map(|a| a.final_position_error).collect())
            }
            (_, Some(last)) if last.agents.len() == n => {
                Some(last.agents.iter().map(AgentMsg::position_error).collect())
            }
            _ => None,
        };
        // The log's own law (a user's law too); a log from before `/controller`: the world's.
        let values = data.controller.as_ref().map(|c| c.names.clone());
        let Some(errors) = errors else {
            let plan = LayoutPlan::for_world(world, limit);
            return LayoutPlan {
                values: values.unwrap_or(plan.values.clone()),
                ..plan
            };
        };
        let mut order: Vec<usize> = (0..n).collect();
        // Largest first; a NaN error sorts as the worst (it is).
        let key = |i: usize| {
            let e = errors[i];
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        };
        order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
        order.truncate(limit);
        LayoutPlan {
            world: world.name.clone(),
            agent_count: n,
            agents: order,
            worst_first: true,
            network: world.network.is_distributed(),
            values: values.unwrap_or_else(|| LayoutPlan::for_world(world, limit).values),
        }
    }
}

/// One plotted series.
fn series(id: String, value: String, label: String, color: &str) -> Value {
    json!({
        "id": id,
        "value": value,
        "enabled": true,
        "timestampMethod": "receiveTime",
        "label": label,
        "color": color,
    })
}

/// A plot panel of `paths`, with the shipped layout's settings.
fn plot(title: &str, paths: Vec<Value>, min_zero: bool) -> Value {
    let mut p = json!({
        "foxglovePanelTitle": title,
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "left",
        "showPlotValuesInLegend": false,
        "isSynced": true,
        "xAxisVal": "timestamp",
        "sidebarDimension": 200,
    });
    if min_zero {
        p["minYValue"] = json!(0);
    }
    p
}

/// What one plot shows of each agent: (id, path under `agents[i]`, label suffix).
type Fields = &'static [(&'static str, &'static str, &'static str)];

/// A plot of `fields` of each planned agent, then `aggregates` of `/metrics`.
fn agents_plot(
    plan: &LayoutPlan,
    title: &str,
    fields: Fields,
    aggregates: &[(&str, &str)],
    min_zero: bool,
) -> Value {
    let mut paths = Vec::new();
    for (k, &i) in plan.agents.iter().enumerate() {
        for (id, field, what) in fields {
            paths.push(series(
                format!("{id}-agent-{i}"),
                format!("/agents.agents[{i}].{field}"),
                format!("agent {i} {what}"),
                COLORS[k % COLORS.len()],
            ));
        }
    }
    for (field, label) in aggregates {
        paths.push(series(
            format!("metrics-{field}"),
            format!("/metrics.{field}"),
            (*label).to_string(),
            "#ffffff",
        ));
    }
    plot(title, paths, min_zero)
}

/// The layout (Foxglove's JSON: `configById`, `layout`, …) for `plan`.
pub fn layout(plan: &LayoutPlan) -> Value {
    let mut shipped: Value = serde_json::from_str(SHIPPED).expect("the shipped layout is JSON");
    let configs = shipped["configById"]
        .as_object_mut()
        .expect("the shipped layout has panels");
    let three_d = configs["3D!nsbscene"].take();
    let events = configs["RosOut!nsbevents"].take();
    let which = if plan.worst_first {
        "worst first"
    } else {
        "by index"
    };
    let shown = format!(
        "{} of {} agents, {which}",
        plan.agents.len(),
        plan.agent_count
    );
    let errors = agents_plot(
        plan,
        &format!("Position errors [m] ({shown})"),
        &[("err", "position_error", "error")],
        &[
            ("max_position_error", "max error (all agents)"),
            ("barycenter_error", "barycenter error"),
        ],
        true,
    );
    let forces = agents_plot(
        plan,
        "Control forces [N]",
        &[("fx", "force.x", "fx"), ("fy", "force.y", "fy")],
        &[("max_force", "max |τ| (all agents)")],
        false,
    );
    let clearance = agents_plot(
        plan,
        "Obstacle clearance [m]",
        &[("clear", "clearance", "clearance")],
        &[("min_clearance", "min clearance (all agents)")],
        true,
    );
    let mut out = json!({
        "configById": {
            "3D!nsbscene": three_d,
            "Plot!nsberr": errors,
            "Plot!nsbforce": forces,
            "Plot!nsbclear": clearance,
            "RosOut!nsbevents": events,
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": shipped["layout"].take(),
    });
    // The law's plots take the shipped layout's θ̂, σ and q̃ places, in that
    // order; the places of plots a law has not are closed.
    let law = law_plots(plan);
    // Placeholders first, so that a plot whose id is another place's name
    // is never taken for that place.
    for (k, place) in LAW_PLACES.iter().enumerate() {
        rename_leaf(&mut out["layout"], place, &format!("law#{k}"));
    }
    let mut below = "Plot!nsbclear".to_string();
    for k in 0..LAW_PLACES.len() {
        let place = format!("law#{k}");
        match law.get(k) {
            Some((id, config)) => {
                out["configById"][id.as_str()] = config.clone();
                rename_leaf(&mut out["layout"], &place, id);
                below.clone_from(id);
            }
            None => {
                remove_leaf(&mut out["layout"], &place);
            }
        }
    }
    if plan.network {
        add_connectivity_plot(&mut out, &below);
    }
    out
}

/// The shipped layout's panels of the NSB law's values, in order.
const LAW_PLACES: [&str; 3] = ["Plot!nsbtheta", "Plot!nsbsigma", "Plot!nsbqtilde"];

/// The plots of the law's own values (`/controller`): for the NSB law (and
/// `orca`) its estimates θ̂ (mass, damping), σ and q̃; for any other law one
/// plot of every value it logs; none for a law that logs nothing.
fn law_plots(plan: &LayoutPlan) -> Vec<(String, Value)> {
    let logs = |n: &str| plan.values.iter().any(|v| v == n);
    let nsb: [(&str, &str, &[&str]); 3] = [
        (
            "Plot!nsbtheta",
            "Parameter estimates θ̂ (mass, damping)",
            &["theta.mass", "theta.damping"],
        ),
        (
            "Plot!nsbsigma",
            "Sliding variable σ",
            &["sigma.x", "sigma.y"],
        ),
        (
            "Plot!nsbqtilde",
            "Inner-loop error q̃ = q − q_r [m]",
            &["q_tilde.x", "q_tilde.y"],
        ),
    ];
    let mut plots: Vec<(String, Value)> = nsb
        .iter()
        .filter(|(_, _, names)| names.iter().all(|n| logs(n)))
        .map(|(id, title, names)| (id.to_string(), controller_plot(plan, title, names)))
        .collect();
    if plots.is_empty() && !plan.values.is_empty() {
        let names: Vec<&str> = plan.values.iter().map(String::as_str).collect();
        plots.push((
            "Plot!nsblaw".into(),
            controller_plot(plan, "The law's logged values", &names),
        ));
    }
    plots
}

/// A plot of the `/controller` values `names` of each planned agent.
fn controller_plot(plan: &LayoutPlan, title: &str, names: &[&str]) -> Value {
    let mut paths = Vec::new();
    for (k, &i) in plan.agents.iter().enumerate() {
        for name in names {
            paths.push(series(
                format!("{}-agent-{i}", name.replace('.', "-")),
                format!("{CONTROLLER_TOPIC}.agents[{i}].{name}"),
                format!("agent {i} {name}"),
                COLORS[k % COLORS.len()],
            ));
        }
    }
    plot(title, paths, false)
}

/// Renames the leaf `panel` of a mosaic tree.
fn rename_leaf(tree: &mut Value, panel: &str, to: &str) -> bool {
    if tree.as_str() == Some(panel) {
        *tree = json!(to);
        return true;
    }
    ["first", "second"].iter().any(|side| {
        tree.get_mut(*side)
            .is_some_and(|t| rename_leaf(t, panel, to))
    })
}

/// Removes the leaf `panel` of a mosaic tree: its sibling takes its parent's place.
fn remove_leaf(tree: &mut Value, panel: &str) -> bool {
    for (side, other) in [("first", "second"), ("second", "first")] {
        if tree.get(side).and_then(Value::as_str) == Some(panel) {
            *tree = tree[other].take();
            return true;
        }
    }
    ["first", "second"].iter().any(|side| {
        tree.get_mut(*side)
            .is_some_and(|t| t.is_object() && remove_leaf(t, panel))
    })
}

/// λ₂ of the communication graph (`/metrics.connectivity`) in a plot of its
/// own, under the panel `above`.
fn add_connectivity_plot(layout: &mut Value, above: &str) {
    let lambda2 = series(
        "lambda2".into(),
        "/metrics.connectivity".into(),
        "λ₂ (0: disconnected)".into(),
        "#1f77b4",
    );
    layout["configById"]["Plot!nsbnet"] = plot(
        "Algebraic connectivity λ₂ of the graph",
        vec![lambda2],
        true,
    );
    split_leaf(&mut layout["layout"], above, "Plot!nsbnet");
}

/// Replaces the leaf `panel` of a mosaic tree by a column of it and `below`.
fn split_leaf(tree: &mut Value, panel: &str, below: &str) -> bool {
    if tree.as_str() == Some(panel) {
        *tree = json!({
            "first": panel,
            "second": below,
            "direction": "column",
            "splitPercentage": 50,
        });
        return true;
    }
    ["first", "second"].iter().any(|side| {
        tree.get_mut(*side)
            .is_some_and(|t| split_leaf(t, panel, below))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(n: usize, agents: Vec<usize>) -> LayoutPlan {
        LayoutPlan {
            world: "w".into(),
            agent_count: n,
            agents,
            worst_first: false,
            network: false,
            values: crate::control::logged_names(crate::world::ControllerKind::Nftsm)
                .into_iter()
                .map(String::from)
                .collect(),
        }
    }

    /// The panels of a mosaic tree, in order.
    fn leaves(tree: &Value, out: &mut Vec<String>) {
        match tree.as_str() {
            Some(s) => out.push(s.to_string()),
            None => {
                for side in ["first", "second"] {
                    if let Some(t) = tree.get(side) {
                        leaves(t, out);
                    }
                }
            }
        }
    }

    #[test]
    fn the_nsb_laws_estimates_sigma_and_q_tilde_are_plotted_from_controller() {
        let l = layout(&plan(2, vec![0, 1]));
        let text = l.to_string();
        for p in [
            "/controller.agents[1].theta.mass",
            "/controller.agents[0].sigma.y",
            "/controller.agents[1].q_tilde.x",
        ] {
            assert!(text.contains(p), "{p}");
        }
        let mut panels = Vec::new();
        leaves(&l["layout"], &mut panels);
        for id in LAW_PLACES {
            assert_eq!(panels.iter().filter(|p| *p == id).count(), 1, "{id}");
            assert!(l["configById"][id].is_object(), "{id}");
        }
    }

    #[test]
    fn another_law_gets_one_plot_of_its_values_and_none_without_values() {
        let apf = LayoutPlan {
            values: vec!["repulsion".into()],
            ..plan(2, vec![0, 1])
        };
        let l = layout(&apf);
        let mut panels = Vec::new();
        leaves(&l["layout"], &mut panels);
        assert!(panels.contains(&"Plot!nsblaw".to_string()), "{panels:?}");
        for id in LAW_PLACES {
            assert!(!panels.contains(&id.to_string()), "{id} in {panels:?}");
        }
        let paths = &l["configById"]["Plot!nsblaw"]["paths"];
        assert_eq!(paths[1]["value"], "/controller.agents[1].repulsion");
        let none = layout(&LayoutPlan {
            values: Vec::new(),
            network: true,
            ..plan(2, vec![0, 1])
        });
        let mut panels = Vec::new();
        leaves(&none["layout"], &mut panels);
        assert!(!none.to_string().contains("/controller"));
        // Every panel of the tree is configured, λ₂'s under the clearance.
        for p in &panels {
            assert!(none["configById"][p.as_str()].is_object(), "{p}");
        }
        let tree = none["layout"].to_string();
        assert!(
            tree.contains(r#""first":"Plot!nsbclear","second":"Plot!nsbnet""#),
            "{tree}"
        );
    }

    #[test]
    fn the_layout_plots_exactly_the_planned_agents() {
        let l = layout(&plan(4, vec![0, 1, 2, 3]));
        let text = l.to_string();
        for i in 0..4 {
            assert!(text.contains(&format!("/agents.agents[{i}].position_error")));
        }
        assert!(!text.contains("agents[4]"), "{text}");
        assert!(l["configById"]["3D!nsbscene"]["topics"].is_object());
        assert!(l["layout"]["first"].is_string() || l["layout"]["first"].is_object());
    }

    #[test]
    fn a_world_with_a_graph_gets_a_connectivity_plot_under_the_estimates() {
        let plain = layout(&plan(2, vec![0, 1]));
        assert!(!plain.to_string().contains("connectivity"));
        let with_graph = layout(&LayoutPlan {
            network: true,
            ..plan(2, vec![0, 1])
        });
        let net = &with_graph["configById"]["Plot!nsbnet"];
        assert_eq!(net["paths"][0]["value"], "/metrics.connectivity");
        // The mosaic holds the new panel once, under the law's last plot.
        let tree = with_graph["layout"].to_string();
        assert_eq!(tree.matches("Plot!nsbnet").count(), 1, "{tree}");
        assert_eq!(tree.matches("Plot!nsbtheta").count(), 1, "{tree}");
        assert!(
            tree.contains(r#""first":"Plot!nsbqtilde","second":"Plot!nsbnet""#),
            "{tree}"
        );
    }
}
