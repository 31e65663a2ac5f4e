//! `nsbsim benchmark` through the library: the wall world under the NSB law
//! and the apf baseline, the table's numbers against the runs' own checks,
//! and what it writes.

use nsbsim::report::benchmark::{benchmark, BenchmarkPlan, Measured};
use nsbsim::world::ControllerKind;

fn measured<'a>(rows: &'a [nsbsim::report::benchmark::BenchmarkRow], kind: &str) -> &'a Measured {
    let row = rows
        .iter()
        .find(|r| r.kind == kind)
        .expect("a row per kind");
    row.result
        .as_ref()
        .unwrap_or_else(|why| panic!("{kind}: {why}"))
}

#[test]
fn the_benchmark_tells_the_law_that_goes_round_the_wall_from_the_one_that_stalls() {
    let dir = tempfile::tempdir().unwrap();
    let wall = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/wall.toml");
    let plan = BenchmarkPlan {
        worlds: vec![wall],
        kinds: vec![ControllerKind::Nftsm, ControllerKind::Apf],
        out: dir.path().to_path_buf(),
        agent_seconds: 1e9,
        threads: Some(1),
    };
    let mut heard = Vec::new();
    let done = benchmark(&plan, |w, k| heard.push(format!("{w}/{k}"))).unwrap();
    assert_eq!(heard, ["wall/nftsm", "wall/apf"]);

    let nsb = measured(&done.rows, "nftsm");
    let (passed, total) = nsb.checks;
    assert_eq!(passed, total, "{nsb:?}");
    assert!(nsb.settled_from.is_some_and(|t| t < 60.0), "{nsb:?}");
    assert!(
        nsb.final_error < 1e-3 && nsb.min_clearance.unwrap() > 2.0,
        "{nsb:?}"
    );
    assert!(nsb.inner_settled_from.is_some() && nsb.effort_per_agent > 0.0);

    // The potential's minimum in front of the wall: every agent stalls there.
    let apf = measured(&done.rows, "apf");
    assert_eq!(apf.settled_from, None);
    assert_eq!(apf.stalled, 3, "{apf:?}");
    assert!(apf.final_error > 10.0 && apf.checks.0 < apf.checks.1);
    assert_eq!(apf.inner_settled_from, None, "apf tracks no reference");
    assert_eq!(apf.contacts, 0);

    let md = std::fs::read_to_string(&done.table_files[0]).unwrap();
    assert_eq!(md.lines().count(), 2 + 2, "header, rule, two rows:\n{md}");
    assert!(md.contains("| wall | apf | not settled |"), "{md}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&done.table_files[1]).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), 2);

    let [compare] = &done.comparisons[..] else {
        panic!("one comparison")
    };
    let overlay = compare
        .figures
        .iter()
        .find(|f| f.name == "compare_trajectories");
    assert!(
        overlay.is_some_and(|f| f.png.is_file()),
        "{:?}",
        compare.figures
    );
    assert!(dir.path().join("logs/wall--apf.mcap").is_file());
}

#[test]
fn a_world_over_the_budget_is_shortened_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let wall = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/wall.toml");
    let plan = BenchmarkPlan {
        worlds: vec![wall],
        kinds: vec![ControllerKind::Nftsm],
        out: dir.path().to_path_buf(),
        // Three agents: 2 simulated seconds.
        agent_seconds: 6.0,
        threads: Some(1),
    };
    let done = benchmark(&plan, |_, _| {}).unwrap();
    let row = &done.rows[0];
    assert!(
        row.shortened_to.is_some_and(|d| (d - 2.0).abs() < 1e-9),
        "{row:?}"
    );
    let md = std::fs::read_to_string(&done.table_files[0]).unwrap();
    assert!(md.contains("wall (first 2 s)"), "{md}");
}
