//! The world's `[checks]`, evaluated from a run's summary: what CI gates on.

use serde::Serialize;

use crate::log::{AgentSummary, Collision, Extreme, RunSummary};
pub(crate) use crate::math::show_past;
use crate::world::World;

/// Slack for comparing a measured force with its bound (the clamp is exact).
const FORCE_SLACK: f64 = 1e-9;

/// One check's outcome. In JSON (`check --json`) `limit` and `measured` are
/// numbers in `unit`, and the check passes when `measured comparison limit`
/// holds (`comparison` is `">="`, `"<="`, `"<"` or `"=="`); `limit_text` and
/// `measured_text` are the human table's strings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    pub name: &'static str,
    /// How `measured` must compare with `limit` to pass: `">="`, `"<="`, `"<"` or `"=="`.
    pub comparison: &'static str,
    /// The limit as a number in `unit` (`null` when the check has none, e.g. no `settle_by`).
    #[serde(rename = "limit")]
    pub limit_value: Option<f64>,
    /// The worst measured value as a number in `unit` (`null`: nothing measured, or never settled).
    #[serde(rename = "measured")]
    pub measured_value: Option<f64>,
    /// `"m"`, `"N"`, `"s"`, `"contacts"`, `"ticks"`, `"share"` (0–1 of an
    /// agent's live ticks), `"1/s"` (per simulated second), `"m/s"` or `"λ₂"`
    /// (the dimensionless algebraic connectivity of the communication graph).
    pub unit: &'static str,
    /// The limit, as the world states it (the human table's text).
    #[serde(rename = "limit_text")]
    pub limit: String,
    /// The worst measured value, with its unit (the human table's text).
    #[serde(rename = "measured_text")]
    pub measured: String,
    /// The agent that did worst, when one did.
    pub agent: Option<usize>,
    /// When it happened, s: the tick's index times dt, rounded to dt's decimals.
    pub t: Option<f64>,
    pub pass: bool,
    /// Why, in words, when it fails.
    pub detail: Option<String>,
}

/// The time of the tick nearest `t`, computed from its index and rounded to
/// the decimals of `dt` (so 9999 ticks of 0.005 s are 49.995 s, not
/// 49.995000000000005).
pub(crate) fn tick_time(t: f64, dt: f64) -> f64 {
    if !(t.is_finite() && dt.is_finite() && dt > 0.0) {
        return t;
    }
    let k = (t / dt).round();
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = dt * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-9 * scaled.max(1.0)
        })
        .unwrap_or(9);
    let scale = 10f64.powi(decimals);
    (k * dt * scale).round() / scale
}

/// The worst agent by `key` (`smallest` picks the minimum) among those that have a value.
fn worst(
    summary: &RunSummary,
    key: impl Fn(&AgentSummary) -> Option<Extreme>,
    smallest: bool,
) -> Option<(usize, Extreme)> {
    summary
        .agents
        .iter()
        .filter_map(|a| key(a).map(|e| (a.index(), e)))
        .reduce(|a, b| {
            let b_worse = if smallest {
                b.1.value < a.1.value
            } else {
                b.1.value > a.1.value
            };
            if b_worse {
                b
            } else {
                a
            }
        })
}

pub fn evaluate(world: &World, summary: &RunSummary) -> Vec<CheckResult> {
    let c = &world.checks;
    let dt = world.simulation.dt;
    let mut out = Vec::new();
    if !world.obstacles.is_empty() {
        out.push(minimum_check(
            "min_clearance",
            c.min_clearance,
            worst(summary, |a| a.min_clearance, true),
            "obstacle",
            dt,
        ));
    }
    if let Some(limit) = c.min_separation {
        out.push(minimum_check(
            "min_separation",
            limit,
            worst(summary, |a| a.min_separation, true),
            "agent",
            dt,
        ));
    }
    let peak = worst(summary, |a| a.peak_force, false);
    let bound = c.max_force + FORCE_SLACK;
    out.push(CheckResult {
        name: "max_force",
        comparison: "<=",
        limit_value: Some(c.max_force),
        measured_value: peak.map(|(_, e)| e.value),
        unit: "N",
        limit: format!("|τ|∞ ≤ {} N", c.max_force),
        measured: peak.map_or("no ticks".into(), |(_, e)| {
            format!("{} N", show_past(e.value, bound, false, 4))
        }),
        agent: peak.map(|(i, _)| i),
        t: peak.map(|(_, e)| tick_time(e.t, dt)),
        pass: peak.is_some_and(|(_, e)| e.value <= bound),
        detail: match peak {
            None => Some("no force was measured: no tick ran".into()),
            Some((i, e)) => (e.value > bound).then(|| {
                format!(
                    "agent {i} needed {} N at t = {:.3} s",
                    show_past(e.value, bound, false, 4),
                    tick_time(e.t, dt)
                )
            }),
        },
    });
    out.push(settled_check(world, summary));
    if let Some(limit) = c.settle_within {
        out.push(phases_check(world, summary, limit));
    }
    if let Some(limit) = c.max_stall {
        let longest = worst(summary, |a| a.longest_stall, false);
        let fails = longest.filter(|(_, e)| e.value >= limit - super::summary::TIME_SLACK);
        out.push(CheckResult {
            name: "max_stall",
            comparison: "<",
            limit_value: Some(limit),
            measured_value: Some(longest.map_or(0.0, |(_, e)| tick_time(e.value, dt))),
            unit: "s",
            limit: format!("no progress for < {limit} s"),
            measured: longest.map_or("never above tolerance".into(), |(_, e)| {
                format!("{:.3} s", tick_time(e.value, dt))
            }),
            agent: longest.map(|(i, _)| i),
            t: longest.map(|(_, e)| tick_time(e.t, dt)),
            pass: fails.is_none(),
            detail: fails.map(|(i, e)| {
                format!(
                    "agent {i} stalled from t = {:.3} s: its position error stayed above {} m with no new minimum for {:.3} s",
                    tick_time(e.t, dt),
                    c.formation_tolerance,
                    tick_time(e.value, dt)
                )
            }),
        });
    }
    out.extend(rate_checks(world, summary));
    out.extend(network_checks(world, summary));
    if c.no_collisions {
        let counted: Vec<&Collision> = summary
            .collisions
            .iter()
            .filter(|c| counts(summary, c))
            .collect();
        let first = counted.first().copied();
        let uncounted = summary.collisions.len() - counted.len();
        out.push(CheckResult {
            name: "no_collisions",
            comparison: "==",
            limit_value: Some(0.0),
            measured_value: Some(counted.len() as f64),
            unit: "contacts",
            limit: "no contacts".into(),
            measured: match uncounted {
                0 => format!("{} contact(s)", counted.len()),
                n => format!(
                    "{} contact(s) (and {n} of failed agents only, not counted)",
                    counted.len()
                ),
            },
            agent: first.map(|c| c.agent as usize),
            t: first.map(|c| tick_time(c.t, dt)),
            pass: first.is_none(),
            detail: first.map(|c| {
                format!(
                    "{} touched {} at t = {:.3} s",
                    c.first,
                    c.second,
                    tick_time(c.t, dt)
                )
            }),
        });
    }
    out.push(CheckResult {
        name: "completed",
        comparison: ">=",
        limit_value: Some(world.ticks() as f64),
        measured_value: Some(summary.ticks as f64),
        unit: "ticks",
        limit: format!("runs to {} s", world.simulation.duration),
        measured: format!("{:.3} s", summary.t_end),
        agent: None,
        t: Some(tick_time(summary.t_end, dt)),
        pass: summary.completed,
        detail: (!summary.completed).then(|| {
            summary
                .stop_reason
                .clone()
                .unwrap_or_else(|| "the run stopped early".into())
        }),
    });
    out
}

fn minimum_check(
    name: &'static str,
    limit: f64,
    w: Option<(usize, Extreme)>,
    other: &str,
    dt: f64,
) -> CheckResult {
    let fails = w.filter(|(_, e)| e.value < limit);
    CheckResult {
        name,
        comparison: ">=",
        limit_value: Some(limit),
        measured_value: w.map(|(_, e)| e.value),
        unit: "m",
        limit: format!("≥ {limit} m"),
        measured: w.map_or("no ticks".into(), |(_, e)| {
            format!("{} m", show_past(e.value, limit, true, 4))
        }),
        agent: w.map(|(i, _)| i),
        t: w.map(|(_, e)| tick_time(e.t, dt)),
        pass: w.is_some() && fails.is_none(),
        detail: match (w, fails) {
            // Every check that fails says why, also with nothing measured.
            (None, _) => Some(format!(
                "no {name} was measured in any tick (every value was null: no {other} within reach of any agent, or no tick ran)"
            )),
            (_, Some((i, e))) => {
                let to = e
                    .other
                    .map_or(String::new(), |o| format!(" to {other} {o}"));
                Some(format!(
                    "agent {i} came within {} m{to} at t = {:.3} s",
                    show_past(e.value, limit, true, 4),
                    tick_time(e.t, dt)
                ))
            }
            _ => None,
        },
    }
}

fn settled_check(world: &World, summary: &RunSummary) -> CheckResult {
    let c = &world.checks;
    let by = c.settle_by.unwrap_or(summary.t_end);
    // An agent that never settles counts as settling at +∞; among those, the
    // furthest from its point at the end is the worst.
    let latest = summary
        .agents
        .iter()
        // A failed agent is no longer held to the formation.
        .filter(|a| a.failed_at.is_none())
        .map(|a| {
            (
                a.index(),
                a.settled_since.unwrap_or(f64::INFINITY),
                a.final_position_error,
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let dt = world.simulation.dt;
    let latest = latest.map(|(i, t, e)| (i, tick_time(t, dt), e));
    let ends_early = summary.t_end + world.simulation.dt < by - 1e-9;
    let pass = !ends_early && latest.is_some_and(|(_, t, _)| t <= by + 1e-9);
    CheckResult {
        name: "formation_settled",
        comparison: "<=",
        limit_value: c.settle_by,
        measured_value: latest.map(|(_, t, _)| t).filter(|t| t.is_finite()),
        unit: "s",
        limit: match c.settle_by {
            Some(t) => format!("error < {} m from {t} s", c.formation_tolerance),
            None => format!("error < {} m at the end", c.formation_tolerance),
        },
        measured: match latest {
            Some((_, t, _)) if t.is_finite() => {
                format!("settled from {t:.3} s{}", failed_note(summary))
            }
            Some(_) => format!("not settled{}", failed_note(summary)),
            None => no_agents(summary).into(),
        },
        agent: latest.map(|(i, _, _)| i),
        t: latest.map(|(_, t, _)| t).filter(|t| t.is_finite()),
        pass,
        detail: (!pass).then(|| match latest {
            _ if summary.ticks == 0 => format!(
                "no tick ran: {}",
                summary
                    .stop_reason
                    .as_deref()
                    .unwrap_or("the run stopped before its first tick")
            ),
            _ if ends_early => format!(
                "the run ends at t = {:.3} s, before settle_by = {by} s",
                summary.t_end
            ),
            Some((i, t, _)) if t.is_finite() => format!("agent {i} settled only from t = {t:.3} s"),
            Some((i, _, e)) => {
                // Why, when the stall check knows: where it stopped progressing.
                let stalled = summary
                    .agents
                    .iter()
                    .find(|a| a.index() == i)
                    .and_then(|a| summary.stalled(a))
                    .map_or(String::new(), |s| {
                        format!("; stalled from t = {:.3} s", tick_time(s.t, dt))
                    });
                format!(
                    "agent {i} is not within tolerance at the end (error {} m{stalled})",
                    show_past(e, c.formation_tolerance, false, 4)
                )
            }
            None => no_agents(summary).into(),
        }),
    }
}

/// What the formation checks say when no agent is held to the formation.
fn no_agents(summary: &RunSummary) -> &'static str {
    if summary.agents.is_empty() {
        "no agents"
    } else {
        "no live agents"
    }
}

/// `"; agent 3 failed at t = 5.000 s (not held)"` for every failed agent, or nothing.
fn failed_note(summary: &RunSummary) -> String {
    let failed: Vec<String> = summary
        .agents
        .iter()
        .filter_map(|a| {
            a.failed_at
                .map(|t| format!("agent {} failed at t = {t:.3} s", a.id))
        })
        .collect();
    if failed.is_empty() {
        String::new()
    } else {
        format!("; {} (not held)", failed.join(", "))
    }
}

/// Whether a contact counts against `no_collisions`: it does when a live agent
/// is in it. A failed agent is uncontrolled, so its contact with an obstacle
/// (fixed or moving) or with another failed agent is no control failure; a
/// live agent that touches a failed one failed to avoid an obstacle.
pub(crate) fn counts(summary: &RunSummary, c: &Collision) -> bool {
    [&c.first, &c.second]
        .into_iter()
        .any(|body| live_agent(summary, body, c.t))
}

/// `body` ("agent 3", "obstacle 0") is an agent still live at `t`. A contact
/// is stamped at the end of its step, so an agent that failed at the step's
/// start (`failed_at` < `t`) was already uncontrolled in it.
fn live_agent(summary: &RunSummary, body: &str, t: f64) -> bool {
    let Some(id) = body
        .strip_prefix("agent ")
        .and_then(|i| i.parse::<usize>().ok())
    else {
        return false;
    };
    summary
        .agents
        .iter()
        .find(|a| a.index() == id)
        .is_none_or(|a| {
            a.failed_at
                .is_none_or(|f| t <= f + super::summary::TIME_SLACK)
        })
}

/// The worst agent's value among live-measured agents, by `value`.
fn largest(
    summary: &RunSummary,
    value: impl Fn(&AgentSummary) -> Option<(f64, f64)>,
) -> Option<(usize, f64, f64)> {
    summary
        .agents
        .iter()
        .filter_map(|a| value(a).map(|(v, t)| (a.index(), v, t)))
        .reduce(|a, b| if b.1 > a.1 { b } else { a })
}

/// `max_saturated_share`, `max_switch_rate` and `max_speed`, when the world sets them.
fn rate_checks(world: &World, summary: &RunSummary) -> Vec<CheckResult> {
    let c = &world.checks;
    let dt = world.simulation.dt;
    let live = |a: &AgentSummary| a.ticks_live > 0;
    let mut out = Vec::new();
    if let Some(limit) = c.max_saturated_share {
        let w = largest(summary, |a| {
            live(a).then(|| (a.saturated_share(), f64::NAN))
        });
        out.push(upper_check(
            ("max_saturated_share", "share", limit),
            format!("≤ {:.1} % of ticks at the force bound", limit * 100.0),
            w,
            |v| format!("{:.1} % of ticks", v * 100.0),
            |i, v| {
                format!(
                    "agent {i} had its force at the bound on {:.1} % of its live ticks",
                    v * 100.0
                )
            },
        ));
    }
    if let Some(limit) = c.max_switch_rate {
        let w = largest(summary, |a| {
            live(a).then(|| (summary.switch_rate(a), f64::NAN))
        });
        out.push(upper_check(
            ("max_switch_rate", "1/s", limit),
            format!("≤ {limit} avoidance switches per s"),
            w,
            |v| format!("{v:.3} per s"),
            |i, v| {
                format!(
                    "agent {i} switched its avoidance on or off {v:.3} times per simulated second"
                )
            },
        ));
    }
    if let Some(limit) = c.max_speed {
        let w = largest(summary, |a| {
            a.peak_speed.map(|e| (e.value, tick_time(e.t, dt)))
        });
        out.push(upper_check(
            ("max_speed", "m/s", limit),
            format!("‖v‖ ≤ {limit} m/s"),
            w,
            |v| format!("{} m/s", show_past(v, limit, false, 3)),
            |i, v| format!("agent {i} reached {} m/s", show_past(v, limit, false, 3)),
        ));
    }
    out
}

/// A check that passes when the worst value `w` (agent, value, time or NaN)
/// is at most the limit; `(name, unit, limit)`.
fn upper_check(
    (name, unit, limit): (&'static str, &'static str, f64),
    limit_text: String,
    w: Option<(usize, f64, f64)>,
    shown: impl Fn(f64) -> String,
    why: impl Fn(usize, f64) -> String,
) -> CheckResult {
    let fails = w.filter(|&(_, v, _)| v > limit);
    CheckResult {
        name,
        comparison: "<=",
        limit_value: Some(limit),
        measured_value: Some(w.map_or(0.0, |(_, v, _)| v)),
        unit,
        limit: limit_text,
        measured: w.map_or("no live ticks".into(), |(_, v, _)| shown(v)),
        agent: w.map(|(i, _, _)| i),
        t: w.map(|(_, _, t)| t).filter(|t| t.is_finite()),
        pass: fails.is_none(),
        detail: fails.map(|(i, v, t)| {
            let at = if t.is_finite() {
                format!(" at t = {t:.3} s")
            } else {
                String::new()
            };
            format!("{}{at}", why(i, v))
        }),
    }
}

/// `settle_within`: every formation phase that started before the run ended
/// (the formation as written is phase 0, from t = 0) settled within `limit` s
/// of its start. The measured value is the slowest phase's delay.
fn phases_check(world: &World, summary: &RunSummary, limit: f64) -> CheckResult {
    let dt = world.simulation.dt;
    let tol = world.checks.formation_tolerance;
    // Per started phase: (index, start, delay or +∞ when it never settled).
    let delays: Vec<(usize, f64, f64)> = summary
        .phases
        .iter()
        .enumerate()
        .filter(|(_, p)| p.start <= summary.t_end + super::summary::TIME_SLACK)
        .map(|(k, p)| {
            let delay = p
                .settled_at
                .map_or(f64::INFINITY, |s| tick_time(s - p.start, dt));
            (k, p.start, delay)
        })
        .collect();
    let worst = delays.iter().copied().max_by(|a, b| a.2.total_cmp(&b.2));
    let fails = worst.filter(|&(_, _, d)| d > limit + super::summary::TIME_SLACK);
    CheckResult {
        name: "settle_within",
        comparison: "<=",
        limit_value: Some(limit),
        measured_value: worst.map(|(_, _, d)| d).filter(|d| d.is_finite()),
        unit: "s",
        limit: format!("error < {tol} m within {limit} s of each phase"),
        measured: match worst {
            Some((k, _, d)) if d.is_finite() => format!("phase {k}: {d:.3} s"),
            Some((k, _, _)) => format!("phase {k}: not settled"),
            None => "no phases".into(),
        },
        agent: None,
        t: worst.map(|(_, start, _)| tick_time(start, dt)),
        pass: worst.is_some() && fails.is_none(),
        detail: fails.map(|(k, start, d)| {
            if d.is_finite() {
                format!(
                    "phase {k} (from t = {:.3} s) settled only {d:.3} s after it started",
                    tick_time(start, dt)
                )
            } else {
                format!(
                    "phase {k} (from t = {:.3} s) never had every error below {tol} m for settle_window = {} s",
                    tick_time(start, dt),
                    world.checks.settle_window
                )
            }
        }),
    }
}

/// `min_connectivity` and `max_disconnected`, when the world sets them. A
/// summary without the graph (rebuilt from the ticks of a log cut off before
/// its `/summary`) fails them, saying so.
fn network_checks(world: &World, summary: &RunSummary) -> Vec<CheckResult> {
    let c = &world.checks;
    let dt = world.simulation.dt;
    let net = summary.network.as_ref();
    let unmeasured = "not measured: this summary has no communication graph (a log cut off before its /summary, and with no /network messages, is rebuilt from its ticks, which carry none)";
    let mut out = Vec::new();
    if let Some(limit) = c.min_connectivity {
        let e = net.and_then(|n| n.min_connectivity);
        let fails = e.filter(|e| e.value < limit);
        out.push(CheckResult {
            name: "min_connectivity",
            comparison: ">=",
            limit_value: Some(limit),
            measured_value: e.map(|e| e.value),
            unit: "λ₂",
            limit: format!("λ₂ ≥ {limit}"),
            measured: e.map_or("not measured".into(), |e| {
                show_past(e.value, limit, true, 4)
            }),
            agent: None,
            t: e.map(|e| tick_time(e.t, dt)),
            pass: e.is_some() && fails.is_none(),
            detail: match (e, fails) {
                (None, _) => Some(unmeasured.into()),
                (_, Some(e)) => Some(format!(
                    "the graph's algebraic connectivity fell to {} at t = {:.3} s",
                    show_past(e.value, limit, true, 4),
                    tick_time(e.t, dt)
                )),
                _ => None,
            },
        });
    }
    if let Some(limit) = c.max_disconnected {
        let longest = net.map(|n| n.longest_disconnected);
        let value = longest.map(|l| l.map_or(0.0, |e| e.value));
        let fails = longest
            .flatten()
            .filter(|e| e.value > limit + super::summary::TIME_SLACK);
        out.push(CheckResult {
            name: "max_disconnected",
            comparison: "<=",
            limit_value: Some(limit),
            measured_value: value,
            unit: "s",
            limit: format!("disconnected ≤ {limit} s at a stretch"),
            measured: value.map_or("not measured".into(), |v| format!("{v:.3} s")),
            agent: None,
            t: longest.flatten().map(|e| tick_time(e.t, dt)),
            pass: value.is_some() && fails.is_none(),
            detail: match (value, fails) {
                (None, _) => Some(unmeasured.into()),
                (_, Some(e)) => Some(format!(
                    "the communication graph stayed disconnected for {:.3} s from t = {:.3} s",
                    e.value,
                    tick_time(e.t, dt)
                )),
                _ => None,
            },
        });
    }
    out
}

/// True when every check passed.
pub fn all_pass(results: &[CheckResult]) -> bool {
    results.iter().all(|r| r.pass)
}

#[cfg(feature = "report")]
/// JUnit XML with one test case per check, so CI systems list them.
pub fn junit_xml(suite: &str, results: &[CheckResult]) -> String {
    use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
    let mut w = quick_xml::Writer::new_with_indent(Vec::new(), b' ', 2);
    let failures = results.iter().filter(|r| !r.pass).count().to_string();
    let tests = results.len().to_string();
    let write =
        |w: &mut quick_xml::Writer<Vec<u8>>, e: Event| w.write_event(e).expect("writing to a Vec");
    write(
        &mut w,
        Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)),
    );
    let mut suites = BytesStart::new("testsuites");
    suites.push_attribute(("tests", tests.as_str()));
    suites.push_attribute(("failures", failures.as_str()));
    write(&mut w, Event::Start(suites));
    let mut s = BytesStart::new("testsuite");
    s.push_attribute(("name", suite));
    s.push_attribute(("tests", tests.as_str()));
    s.push_attribute(("failures", failures.as_str()));
    write(&mut w, Event::Start(s));
    for r in results {
        let mut case = BytesStart::new("testcase");
        case.push_attribute(("name", r.name));
        case.push_attribute(("classname", format!("nsbsim.{suite}").as_str()));
        if r.pass {
            write(&mut w, Event::Empty(case));
            continue;
        }
        write(&mut w, Event::Start(case));
        let mut f = BytesStart::new("failure");
        let message = format!("{}: measured {}, limit {}", r.name, r.measured, r.limit);
        f.push_attribute(("message", message.as_str()));
        write(&mut w, Event::Start(f));
        write(
            &mut w,
            Event::Text(BytesText::new(r.detail.as_deref().unwrap_or(""))),
        );
        write(&mut w, Event::End(BytesEnd::new("failure")));
        write(&mut w, Event::End(BytesEnd::new("testcase")));
    }
    write(&mut w, Event::End(BytesEnd::new("testsuite")));
    write(&mut w, Event::End(BytesEnd::new("testsuites")));
    String::from_utf8(w.into_inner()).expect("XML is UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_times_are_rounded_to_the_decimals_of_dt() {
        assert_eq!(tick_time(9999.0 * 0.005, 0.005), 49.995);
        assert_eq!(tick_time(7.0 * 0.1, 0.1), 0.7);
        assert_eq!(tick_time(3.0 * 0.001, 0.001), 0.003);
        assert_eq!(tick_time(0.0, 0.005), 0.0);
    }

    #[test]
    fn violations_print_enough_digits_to_show_them() {
        assert_eq!(show_past(0.49996, 0.5, true, 3), "0.49996");
        assert_eq!(show_past(0.4, 0.5, true, 3), "0.400");
        assert_eq!(show_past(20.0000004, 20.0, false, 3), "20.0000004");
        // Not a violation: the usual digits.
        assert_eq!(show_past(0.6, 0.5, true, 3), "0.600");
    }
}
