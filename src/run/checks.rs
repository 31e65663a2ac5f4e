//! The world's `[checks]`, evaluated from a run's summary: what CI gates on.

use serde::Serialize;

use crate::log::{AgentSummary, Extreme, RunSummary};
use crate::world::World;

/// Slack for comparing a measured force with its bound (the clamp is exact).
const FORCE_SLACK: f64 = 1e-9;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    pub name: &'static str,
    /// The limit, as the world states it.
    pub limit: String,
    /// The worst measured value.
    pub measured: String,
    /// The agent that did worst, when one did.
    pub agent: Option<usize>,
    /// When it happened, s.
    pub t: Option<f64>,
    pub pass: bool,
    /// Why, in words, when it fails.
    pub detail: Option<String>,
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
        .filter_map(|a| key(a).map(|e| (a.id, e)))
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
    let mut out = Vec::new();
    if !world.obstacles.is_empty() {
        out.push(minimum_check(
            "min_clearance",
            c.min_clearance,
            worst(summary, |a| a.min_clearance, true),
            "obstacle",
        ));
    }
    if let Some(limit) = c.min_separation {
        out.push(minimum_check(
            "min_separation",
            limit,
            worst(summary, |a| a.min_separation, true),
            "agent",
        ));
    }
    let peak = worst(summary, |a| a.peak_force, false);
    out.push(CheckResult {
        name: "max_force",
        limit: format!("|τ|∞ ≤ {} N", c.max_force),
        measured: peak.map_or("no ticks".into(), |(_, e)| format!("{:.4} N", e.value)),
        agent: peak.map(|(i, _)| i),
        t: peak.map(|(_, e)| e.t),
        pass: peak.is_some_and(|(_, e)| e.value <= c.max_force + FORCE_SLACK),
        detail: peak
            .filter(|(_, e)| e.value > c.max_force + FORCE_SLACK)
            .map(|(i, e)| format!("agent {i} needed {:.4} N at t = {:.3} s", e.value, e.t)),
    });
    out.push(settled_check(world, summary));
    if c.no_collisions {
        let first = summary.collisions.first();
        out.push(CheckResult {
            name: "no_collisions",
            limit: "no contacts".into(),
            measured: format!("{} contact(s)", summary.collisions.len()),
            agent: first.map(|c| c.agent),
            t: first.map(|c| c.t),
            pass: first.is_none(),
            detail: first.map(|c| format!("{} touched {} at t = {:.3} s", c.first, c.second, c.t)),
        });
    }
    out.push(CheckResult {
        name: "completed",
        limit: format!("runs to {} s", world.simulation.duration),
        measured: format!("{:.3} s", summary.t_end),
        agent: None,
        t: Some(summary.t_end),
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
) -> CheckResult {
    let fails = w.filter(|(_, e)| e.value < limit);
    CheckResult {
        name,
        limit: format!("≥ {limit} m"),
        measured: w.map_or("no ticks".into(), |(_, e)| format!("{:.4} m", e.value)),
        agent: w.map(|(i, _)| i),
        t: w.map(|(_, e)| e.t),
        pass: w.is_some() && fails.is_none(),
        detail: fails.map(|(i, e)| {
            let to = e
                .other
                .map_or(String::new(), |o| format!(" to {other} {o}"));
            format!(
                "agent {i} came within {:.4} m{to} at t = {:.3} s",
                e.value, e.t
            )
        }),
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
        .map(|a| {
            (
                a.id,
                a.settled_since.unwrap_or(f64::INFINITY),
                a.final_position_error,
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let ends_early = summary.t_end + world.simulation.dt < by - 1e-9;
    let pass = !ends_early && latest.is_some_and(|(_, t, _)| t <= by + 1e-9);
    CheckResult {
        name: "formation_settled",
        limit: match c.settle_by {
            Some(t) => format!("error < {} m from {t} s", c.formation_tolerance),
            None => format!("error < {} m at the end", c.formation_tolerance),
        },
        measured: match latest {
            Some((_, t, _)) if t.is_finite() => format!("settled from {t:.3} s"),
            Some(_) => "not settled".into(),
            None => "no agents".into(),
        },
        agent: latest.map(|(i, _, _)| i),
        t: latest.map(|(_, t, _)| t).filter(|t| t.is_finite()),
        pass,
        detail: (!pass).then(|| match latest {
            _ if ends_early => format!(
                "the run ends at t = {:.3} s, before settle_by = {by} s",
                summary.t_end
            ),
            Some((i, t, _)) if t.is_finite() => format!("agent {i} settled only from t = {t:.3} s"),
            Some((i, _, e)) => {
                format!("agent {i} is not within tolerance at the end (error {e:.4} m)")
            }
            None => "no agents".into(),
        }),
    }
}

/// True when every check passed.
pub fn all_pass(results: &[CheckResult]) -> bool {
    results.iter().all(|r| r.pass)
}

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
