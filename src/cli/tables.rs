//! The terminal's tables: the run summary and the check results.

use comfy_table::{presets::UTF8_FULL_CONDENSED, Table};

use crate::log::RunSummary;
use crate::run::checks::CheckResult;

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("—".into(), |v| format!("{v:.4}{unit}"))
}

/// One row per agent: the numbers a user looks at first.
pub(super) fn summary_table(summary: &RunSummary) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "agent",
        "final error [m]",
        &format!("settled (< {} m) from [s]", summary.formation_tolerance),
        "min clearance [m]",
        "peak |τ|∞ [N]",
        "Θ̂ = [m, d, gx, gy]",
    ]);
    for a in &summary.agents {
        let th = a.final_theta;
        t.add_row(vec![
            a.id.to_string(),
            format!("{:.3e}", a.final_position_error),
            opt(a.settled_since, ""),
            opt(a.min_clearance.map(|e| e.value), ""),
            opt(a.peak_force.map(|e| e.value), ""),
            format!("[{:.3}, {:.3}, {:.3}, {:.3}]", th[0], th[1], th[2], th[3]),
        ]);
    }
    t
}

/// One row per check: limit, worst value, agent, time, verdict.
pub(super) fn checks_table(results: &[CheckResult]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "check",
        "limit",
        "measured (worst)",
        "agent",
        "t [s]",
        "result",
    ]);
    for r in results {
        t.add_row(vec![
            r.name.to_string(),
            r.limit.clone(),
            r.measured.clone(),
            r.agent.map_or("—".into(), |a| a.to_string()),
            opt(r.t, ""),
            if r.pass {
                "pass".into()
            } else {
                format!("FAIL: {}", r.detail.clone().unwrap_or_default())
            },
        ]);
    }
    t
}
