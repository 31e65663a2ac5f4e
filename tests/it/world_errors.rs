//! Every kind of bad world file gets one exact `error: FILE:LINE:COL: …` line
//! (or several, for independent problems), never a panic.
//!
//! Each test takes `tests/fixtures/base.toml` (valid), replaces one snippet,
//! and compares the whole error text `World::parse` returns.

use crate::common::shown;

use std::process::Command;

use nsbsim::world::World;

const BASE: &str = include_str!("../fixtures/base.toml");

fn mutate(find: &str, replace: &str) -> String {
    assert_eq!(
        BASE.matches(find).count(),
        1,
        "`{find}` must occur once in base.toml"
    );
    BASE.replacen(find, replace, 1)
}

#[track_caller]
fn assert_errors(find: &str, replace: &str, expected: &[&str]) {
    let text = mutate(find, replace);
    let errors = World::parse(&text, "w.toml").expect_err("the mutated world must be rejected");
    assert_eq!(shown(&errors), expected.join("\n"));
}

#[test]
fn base_world_is_valid() {
    World::parse(BASE, "w.toml").expect("base.toml is valid");
}

#[test]
fn syntax_unquoted() {
    assert_errors(
        "name = \"base\"",
        "name = base",
        &[
        "error: w.toml:2:8: invalid TOML: string values must be quoted, expected literal string",
        ],
    );
}

#[test]
fn syntax_unclosed() {
    assert_errors(
        "[missions.avoidance]",
        "[missions.avoidance",
        &["error: w.toml:19:20: invalid TOML: unclosed table, expected `]`"],
    );
}

#[test]
fn syntax_duplicate() {
    assert_errors(
        "dt = 0.01",
        "dt = 0.01\ndt = 0.02",
        &[
        "error: w.toml:6:1: invalid TOML: duplicate key `dt`; expected each key at most once per table",
        ],
    );
}

#[test]
fn unknown_key() {
    assert_errors(
        "eps = 0.01",
        "epss = 0.01",
        &[
        "error: w.toml:9:1: `controller.epss`: unknown key `epss`, expected one of `kind`, `c1`, `c2`, `r`, `eps`, `c_sigma`, `c_s`, `s`, `adapt_gain`, `leakage`, `theta_min`, `theta_max`, `freeze_on_saturation`, `accel_limit`, `speed_limit`, `apf`, `orca`, `cbf`; did you mean `eps`?",
        ],
    );
}

#[test]
fn unknown_top() {
    assert_errors(
        "[checks]",
        "[chekcs]",
        &[
        "error: w.toml:50:2: `chekcs`: unknown key `chekcs`, expected `name`, `description`, `simulation`, `controller`, `missions`, `formation`, `agent_defaults`, `agents`, `agent_groups`, `disturbance`, `noise`, `network`, `checks`, `obstacles` or `obstacle_fields`; did you mean `checks`?",
        ],
    );
}

#[test]
fn wrong_type() {
    assert_errors(
        "eps = 0.01",
        "eps = \"small\"",
        &[
        "error: w.toml:9:7: `controller.eps`: invalid type: string \"small\", expected a number",
        ],
    );
}

#[test]
fn wrong_type_array() {
    assert_errors(
        "r = [5, 7]",
        "r = 0.714",
        &[
        "error: w.toml:11:5: `controller.r`: invalid type: floating point `0.714`, expected an array of length 2; write `r = [p, q]`, two positive odd integers with r = p/q",
        ],
    );
}

#[test]
fn missing_duration() {
    assert_errors(
        "duration = 1.0",
        "seed = 1",
        &["error: w.toml:4:1: `simulation`: is missing the required key `duration`"],
    );
}

#[test]
fn missing_name() {
    assert_errors(
        "name = \"base\"",
        "description = \"x\"",
        &["error: w.toml:1:1: `name`: is missing; expected `name = \"…\"`, the world's name"],
    );
}

#[test]
fn missing_start() {
    assert_errors(
        "start = [3.0, 0.0]",
        "radius = 0.5",
        &[
        "error: w.toml:34:1: `agents[1]`: missing `start`; expected `start = [x, y]` for every agent",
        ],
    );
}

#[test]
fn dt_zero() {
    assert_errors(
        "dt = 0.01",
        "dt = 0.0",
        &["error: w.toml:5:6: `simulation.dt`: is 0, expected a number > 0"],
    );
}

#[test]
fn dt_nan() {
    assert_errors(
        "dt = 0.01",
        "dt = nan",
        &["error: w.toml:5:6: `simulation.dt`: is NaN, expected a finite number > 0"],
    );
}

#[test]
fn duration_neg() {
    assert_errors(
        "duration = 1.0",
        "duration = -1.0",
        &["error: w.toml:6:12: `simulation.duration`: is -1, expected a number > 0"],
    );
}

#[test]
fn dt_gt_duration() {
    assert_errors(
        "dt = 0.01",
        "dt = 2.0",
        &[
        "error: w.toml:5:6: `simulation.dt`: is 2 s, longer than `simulation.duration` = 1 s; expected dt ≤ duration",
        ],
    );
}

#[test]
fn control_rate_not_dividing_the_physics_rate() {
    // dt = 0.01: 100 Hz physics; 30 Hz is 3.33 ticks per control tick.
    assert_errors(
        "duration = 1.0",
        "duration = 1.0\ncontrol_rate = 30.0",
        &[
        "error: w.toml:7:16: `simulation.control_rate`: is 30 Hz, which does not divide the physics rate 1/dt = 100 Hz into whole ticks; expected 1/dt divided by a whole number (100, 50, 33.333, 25, … Hz)",
        ],
    );
}

#[test]
fn control_rate_above_the_physics_rate() {
    assert_errors(
        "duration = 1.0",
        "duration = 1.0\ncontrol_rate = 200.0",
        &[
        "error: w.toml:7:16: `simulation.control_rate`: is 200 Hz, which does not divide the physics rate 1/dt = 100 Hz into whole ticks; expected 1/dt divided by a whole number (100, 50, 33.333, 25, … Hz)",
        ],
    );
}

#[test]
fn control_rates_that_divide_the_physics_rate_are_valid() {
    for rate in ["100.0", "50.0", "25", "20.0", "1.0"] {
        let text = mutate(
            "duration = 1.0",
            &format!("duration = 1.0\ncontrol_rate = {rate}"),
        );
        let w = World::parse(&text, "w.toml").expect("a dividing control rate is valid");
        let every = (100.0 / w.simulation().control_rate.unwrap()).round() as u64;
        assert_eq!(w.control_every(), every, "control_rate = {rate}");
    }
}

#[test]
fn eps_zero() {
    assert_errors(
        "eps = 0.01",
        "eps = 0.0",
        &["error: w.toml:9:7: `controller.eps`: is 0, expected a number > 0"],
    );
}

#[test]
fn radius_neg() {
    assert_errors(
        "radius = 0.5",
        "radius = -0.5",
        &["error: w.toml:28:10: `agents[0].radius`: is -0.5, expected a number ≥ 0"],
    );
}

#[test]
fn mass_neg() {
    assert_errors(
        "mass = 1.0",
        "mass = -1.0",
        &["error: w.toml:29:8: `agents[0].mass`: is -1, expected a number > 0"],
    );
}

#[test]
fn damping_neg() {
    assert_errors(
        "damping = 0.0",
        "damping = -0.1",
        &["error: w.toml:30:11: `agents[0].damping`: is -0.1, expected a number ≥ 0"],
    );
}

#[test]
fn max_force_zero() {
    assert_errors(
        "max_force = 20.0",
        "max_force = 0.0",
        &["error: w.toml:31:13: `agents[0].max_force`: is 0, expected a number > 0"],
    );
}

#[test]
fn gain_zero() {
    assert_errors(
        "c_sigma = 4.0",
        "c_sigma = 0.0",
        &["error: w.toml:10:11: `controller.c_sigma`: is 0, expected a number > 0"],
    );
}

#[test]
fn gain_inf() {
    assert_errors(
        "c_sigma = 4.0",
        "c_sigma = inf",
        &["error: w.toml:10:11: `controller.c_sigma`: is inf, expected a finite number > 0"],
    );
}

#[test]
fn r_even() {
    assert_errors(
        "r = [5, 7]",
        "r = [4, 7]",
        &[
        "error: w.toml:11:5: `controller.r`: is [4, 7], expected two positive odd integers [p, q] with 1/2 < r < 1",
        ],
    );
}

#[test]
fn r_range() {
    assert_errors(
        "r = [5, 7]",
        "r = [1, 3]",
        &["error: w.toml:11:5: `controller.r`: is 1/3 = 0.3333, expected 1/2 < r < 1"],
    );
}

#[test]
fn s_range() {
    assert_errors(
        "s = [3, 5]",
        "s = [5, 3]",
        &["error: w.toml:12:5: `controller.s`: is 5/3 = 1.6667, expected 0 < s < 1"],
    );
}

#[test]
fn s_neg() {
    assert_errors(
        "s = [3, 5]",
        "s = [-3, 5]",
        &[
        "error: w.toml:12:5: `controller.s`: is [-3, 5], expected two positive odd integers [p, q] with 0 < s < 1",
        ],
    );
}

#[test]
fn theta_order() {
    assert_errors(
        "theta_min = [0.2, 0.0, -5.0, -5.0]",
        "theta_min = [0.2, 6.0, -5.0, -5.0]",
        &[
        "error: w.toml:13:13: `controller.theta_min`: component 1 is 6 > `theta_max[1]` = 5; expected theta_min ≤ theta_max",
        ],
    );
}

#[test]
fn estimate_out() {
    assert_errors(
        "estimate = [1.0, 0.0, 0.0, 0.0]",
        "estimate = [9.0, 0.0, 0.0, 0.0]",
        &[
        "error: w.toml:32:12: `agents[0].estimate`: component 0 is 9, outside [theta_min, theta_max] = [0.2, 5]; expected an estimate within the bounds",
        ],
    );
}

#[test]
fn activation() {
    assert_errors(
        "activation_distance = 3.0",
        "activation_distance = 1.0",
        &[
        "error: w.toml:21:23: `missions.avoidance.activation_distance`: is 1 m, below `safe_distance` = 2 m; expected activation_distance ≥ safe_distance",
        ],
    );
}

#[test]
fn points_count() {
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "points = [[0.0, 0.0]]",
        &[
        "error: w.toml:24:10: `formation.points`: has 1 points for 2 agents; expected one point per agent, in agent order",
        ],
    );
}

#[test]
fn overlap() {
    assert_errors(
        "start = [3.0, 0.0]",
        "start = [0.5, 0.0]",
        &[
        "error: w.toml:35:9: `agents[1].start`: overlaps agent 0: centres 0.500 m apart, expected at least the sum of radii 1.000 m",
        ],
    );
}

#[test]
fn clearance() {
    assert_errors(
        "at = [20.0, 0.0]",
        "at = [5.0, 0.0]",
        &[
        "error: w.toml:35:9: `agents[1].start`: is 0.500 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
        ],
    );
}

#[test]
fn polygon_zero() {
    assert_errors(
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 12.0]]",
        "[[20.0, 10.0], [22.0, 10.0], [24.0, 10.0]]",
        &[
        "error: w.toml:44:10: `obstacles[1].points`: encloses zero area, expected the vertices of a convex polygon with area > 0",
        ],
    );
}

#[test]
fn polygon_nonconvex() {
    assert_errors(
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 12.0]]",
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 10.5], [21.0, 12.0]]",
        &[
        "error: w.toml:44:10: `obstacles[1].points`: is not convex (it turns the other way at vertex 2), expected a convex polygon with vertices in order",
        ],
    );
}

#[test]
fn polygon_dup() {
    assert_errors(
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 12.0]]",
        "[[20.0, 10.0], [22.0, 10.0], [22.0, 10.0], [21.0, 12.0]]",
        &[
        "error: w.toml:44:10: `obstacles[1].points`: repeats vertex 1 as vertex 2, expected distinct vertices of a convex polygon",
        ],
    );
}

#[test]
fn polyline_one() {
    assert_errors(
        "[[-20.0, 0.0], [-20.0, 10.0]]",
        "[[-20.0, 0.0]]",
        &["error: w.toml:48:10: `obstacles[2].points`: has 1 point(s), expected at least 2"],
    );
}

#[test]
fn shape_unknown() {
    assert_errors(
        "shape = \"circle\"",
        "shape = \"circel\"",
        &[
        "error: w.toml:38:9: `obstacles[0].shape`: unknown shape \"circel\", expected `point`, `circle`, `rectangle`, `polygon` or `polyline`; did you mean `circle`?",
        ],
    );
}

#[test]
fn obstacle_key() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radus = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        &[
        "error: w.toml:37:1: `obstacles[0].radius`: is missing; a circle obstacle needs `radius = 1.0`",
        "error: w.toml:40:1: `obstacles[0].radus`: unknown key `radus` for a circle obstacle, expected `shape`, `at`, `radius`, `velocity`, `path`, `speed` or `loop`; did you mean `radius`?",
        ],
    );
}

#[test]
fn obstacle_type() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = \"big\"\n\n[[obstacles]]\nshape = \"polygon\"",
        &[
        "error: w.toml:40:10: `obstacles[0].radius`: invalid type: string \"big\", expected a number",
        ],
    );
}

#[test]
fn priority_unknown() {
    assert_errors(
        "priority = [\"avoidance\", \"motion\"]",
        "priority = [\"avoidance\", \"motoin\"]",
        &[
        "error: w.toml:17:26: `missions.priority[1]`: unknown value `motoin`, expected one of `avoidance`, `separation`, `motion`; did you mean `motion`?",
        ],
    );
}

#[test]
fn priority_dup() {
    assert_errors(
        "priority = [\"avoidance\", \"motion\"]",
        "priority = [\"motion\", \"motion\"]",
        &[
        "error: w.toml:17:12: `missions.priority`: names motion twice; expected each mission at most once",
        ],
    );
}

#[test]
fn several_values() {
    assert_errors(
        "eps = 0.01",
        "eps = -0.01\nc1 = -1.0",
        &[
            "error: w.toml:9:7: `controller.eps`: is -0.01, expected a number > 0",
            "error: w.toml:10:6: `controller.c1`: is -1, expected a number > 0",
        ],
    );
}

#[test]
fn inside2() {
    assert_errors(
        "at = [20.0, 0.0]",
        "at = [3.2, 0.0]",
        &[
        "error: w.toml:27:9: `agents[0].start`: is 1.700 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
        "error: w.toml:35:9: `agents[1].start`: is inside obstacle 0 (circle); expected a start outside every obstacle",
        ],
    );
}

#[test]
fn at_centre() {
    assert_errors(
        "at = [20.0, 0.0]",
        "at = [0.0, 0.0]",
        &[
        "error: w.toml:27:9: `agents[0].start`: is inside obstacle 0 (circle); expected a start outside every obstacle",
        "error: w.toml:35:9: `agents[1].start`: is 1.500 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
        ],
    );
}

#[test]
fn a_bad_polygon_does_not_hide_where_the_agents_start() {
    // A non-convex polygon (obstacle 1) used to stop placement being checked at all.
    let text = mutate("at = [20.0, 0.0]", "at = [3.2, 0.0]").replacen(
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 12.0]]",
        "[[20.0, 10.0], [22.0, 10.0], [21.0, 10.5], [21.0, 12.0]]",
        1,
    );
    let errors = World::parse(&text, "w.toml").expect_err("rejected");
    assert_eq!(
        shown(&errors),
        [
            "error: w.toml:27:9: `agents[0].start`: is 1.700 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
            "error: w.toml:35:9: `agents[1].start`: is inside obstacle 0 (circle); expected a start outside every obstacle",
            "error: w.toml:44:10: `obstacles[1].points`: is not convex (it turns the other way at vertex 2), expected a convex polygon with vertices in order",
        ]
        .join("\n")
    );
}

#[test]
fn every_obstacle_too_near_an_agent_is_named() {
    let text = mutate("at = [20.0, 0.0]", "at = [3.0, 2.5]").replacen(
        "[[-20.0, 0.0], [-20.0, 10.0]]",
        "[[5.0, -5.0], [5.0, 5.0]]",
        1,
    );
    let errors = World::parse(&text, "w.toml").expect_err("rejected");
    assert_eq!(
        shown(&errors),
        [
            "error: w.toml:35:9: `agents[1].start`: is 1.000 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
            "error: w.toml:35:9: `agents[1].start`: is 1.500 m from obstacle 2, expected at least `checks.min_clearance` = 2 m",
        ]
        .join("\n")
    );
}

#[test]
fn a_start_just_short_of_the_limit_shows_the_digits_that_make_it_short() {
    // Agent 1 (radius 0.5) 3.4996 m from the circle's centre (radius 1): clearance
    // 1.9996 m, which three decimals would print as the limit itself, 2.000 m.
    assert_errors(
        "at = [20.0, 0.0]",
        "at = [6.4996, 0.0]",
        &[
        "error: w.toml:35:9: `agents[1].start`: is 1.9996 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
        ],
    );
}

fn nsbsim(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("nsbsim runs")
}

#[track_caller]
fn assert_clean_usage_error(out: &std::process::Output, expected_stderr: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("backtrace"), "{stderr}");
    assert_eq!(stderr.trim_end(), expected_stderr);
}

#[test]
fn binary_reports_several_errors_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let text = mutate("eps = 0.01", "eps = -0.01\nc1 = -1.0");
    std::fs::write(dir.path().join("w.toml"), text).unwrap();
    for cmd in ["validate", "run"] {
        let out = nsbsim(&[cmd, "w.toml"], dir.path());
        assert_clean_usage_error(
            &out,
            "error: w.toml:9:7: `controller.eps`: is -0.01, expected a number > 0\n\
             error: w.toml:10:6: `controller.c1`: is -1, expected a number > 0",
        );
        assert!(!dir.path().join("logs").exists(), "nothing ran");
    }
}

#[test]
fn binary_reports_an_obstacle_typo_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = mutate("shape = \"circle\"", "shape = \"circel\"");
    std::fs::write(dir.path().join("w.toml"), text).unwrap();
    let out = nsbsim(&["run", "w.toml"], dir.path());
    assert_clean_usage_error(
        &out,
        "error: w.toml:38:9: `obstacles[0].shape`: unknown shape \"circel\", expected `point`, `circle`, `rectangle`, `polygon` or `polyline`; did you mean `circle`?",
    );
}

#[test]
fn missing_world_file_is_a_clean_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = nsbsim(&["validate", "nope.toml"], dir.path());
    assert_clean_usage_error(
        &out,
        "error: nope.toml:0:0: cannot read the world file: No such file or directory (os error 2)",
    );
}

#[test]
fn unwritable_output_fails_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("w.toml"), BASE).unwrap();
    let start = std::time::Instant::now();
    // A long run: if the path were checked only at the end this would take minutes.
    let out = nsbsim(
        &[
            "run",
            "w.toml",
            "--duration",
            "100000",
            "-o",
            "/proc/forbidden/x.mcap",
        ],
        dir.path(),
    );
    assert!(
        start.elapsed().as_secs() < 20,
        "it failed before simulating"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.starts_with("error: cannot write the log /proc/forbidden/x.mcap: "),
        "{stderr}"
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).is_empty(),
        "no summary printed"
    );
}

#[test]
fn several_schema_errors_in_different_sections() {
    let text = mutate("duration = 1.0", "seed = -1")
        .replacen("eps = 0.01", "epss = 0.01", 1)
        .replacen("mass = 1.0", "mass = \"heavy\"", 1)
        .replacen("radius = 1.0", "radius = [1.0]", 1);
    let errors = shown(&World::parse(&text, "w.toml").unwrap_err());
    let lines: Vec<&str> = errors.lines().collect();
    assert_eq!(
        lines,
        [
            // serde stops at the first problem inside one table, so `duration` is not reported.
            "error: w.toml:6:8: `simulation.seed`: invalid value: integer `-1`, expected a whole number ≥ 0",
            "error: w.toml:9:1: `controller.epss`: unknown key `epss`, expected one of `kind`, `c1`, `c2`, `r`, `eps`, `c_sigma`, `c_s`, `s`, `adapt_gain`, `leakage`, `theta_min`, `theta_max`, `freeze_on_saturation`, `accel_limit`, `speed_limit`, `apf`, `orca`, `cbf`; did you mean `eps`?",
            "error: w.toml:29:8: `agents[0].mass`: invalid type: string \"heavy\", expected a number",
            "error: w.toml:40:10: `obstacles[0].radius`: invalid type: array, expected a number",
        ]
    );
}

#[test]
fn dt_too_small_for_the_duration() {
    assert_errors(
        "dt = 0.01",
        "dt = 1e-12",
        &["error: w.toml:5:6: `simulation.dt`: is 1e-12 s, which makes 1.000e12 ticks of `simulation.duration` = 1 s; expected at most 1e9 ticks (a larger dt or a shorter duration)"],
    );
}

#[test]
fn phases_out_of_order_and_with_the_wrong_point_count() {
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n\n[[agents]]",
        "points = [[0.0, 0.0], [3.0, 0.0]]\n[[formation.phases]]\nat = 20.0\nvelocity = [1.0, 0.0]\n\
         [[formation.phases]]\nat = 10.0\npoints = [[0.0, 0.0], [3.0, 0.0], [6.0, 0.0]]\n\
         [[formation.phases]]\nat = 30.0\n\n[[agents]]",
        &[
            "error: w.toml:29:6: `formation.phases[1].at`: is 10 s, not after `formation.phases[0].at` = 20 s; expected phases in increasing `at`",
            "error: w.toml:30:10: `formation.phases[1].points`: has 3 points for 2 agents; expected one point per agent, in agent order",
            "error: w.toml:31:1: `formation.phases[2]`: changes nothing; expected new `points` and/or `velocity`",
        ],
    );
}

#[test]
fn waypoints_too_few_repeated_with_a_bad_speed_and_a_velocity() {
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nvelocity = [2.0, 0.0]\n\
         waypoints = [[0.0, 0.0], [5.0, 0.0], [5.0, 0.0]]\nspeed = 0.0\n",
        &[
            "error: w.toml:25:12: `formation.velocity`: is [2.0, 0.0] with `formation.waypoints`; expected no velocity (or [0.0, 0.0]): the waypoints and `speed` move the formation",
            "error: w.toml:26:38: `formation.waypoints[2]`: repeats waypoint 1 [5.0, 0.0]; expected consecutive waypoints to differ",
            "error: w.toml:27:9: `formation.speed`: is 0, expected a number > 0",
        ],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nwaypoints = [[1.0, 2.0]]\n",
        &[
            "error: w.toml:25:13: `formation.waypoints`: has no `speed`; expected `speed = …` (m/s) in [formation]",
            "error: w.toml:25:13: `formation.waypoints`: has 1 point(s), expected at least 2",
        ],
    );
}

#[test]
fn speed_and_rotate_need_waypoints_and_settle_within_must_be_positive() {
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nspeed = 2.0\nrotate = true\n",
        &[
            "error: w.toml:25:9: `formation.speed`: is 2 m/s without `formation.waypoints`; expected waypoints to follow, or `velocity` instead",
            "error: w.toml:26:10: `formation.rotate`: is true without `formation.waypoints`; expected waypoints whose heading to turn with",
        ],
    );
    assert_errors(
        "min_clearance = 2.0",
        "min_clearance = 2.0\nsettle_within = -1.0",
        &["error: w.toml:52:17: `checks.settle_within`: is -1, expected a number > 0"],
    );
}

#[test]
fn a_phase_velocity_with_waypoints_and_a_phase_at_zero() {
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n\n[[agents]]",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nwaypoints = [[0.0, 0.0], [5.0, 0.0]]\nspeed = 1.0\n\
         [[formation.phases]]\nat = 0.0\nvelocity = [1.0, 0.0]\n\n[[agents]]",
        &[
            "error: w.toml:28:6: `formation.phases[0].at`: is 0, expected a number > 0",
            "error: w.toml:29:12: `formation.phases[0].velocity`: is [1.0, 0.0] with `formation.waypoints`; expected no velocity: the waypoints and `speed` move the formation",
        ],
    );
}

#[test]
fn generators_with_impossible_requests() {
    assert_errors(
        "[[agents]]\nstart = [3.0, 0.0]\n",
        "[[agents]]\nstart = [3.0, 0.0]\n\
         [[agent_groups]]\nrandom = {count = 500, region = [[-100.0, 50.0], [-90.0, 60.0]], min_gap = 1.0}\n\
         [[agent_groups]]\ngrid = {rows = 0, cols = 3, spacing = 2.0}\n\
         [[agent_groups]]\ngrid = {rows = 1, cols = 3, spacing = 0.5}\n\
         [[agent_groups]]\ngrid = {rows = 1, cols = 3, spacing = 2.0}\nrandom = {count = 1, region = [[0.0, 0.0], [1.0, 1.0]]}\n\
         [[agent_groups]]\nmass = 2.0\n",
        &[
            "error: w.toml:37:19: `agent_groups[0].random.count`: is 500, more than the 16 that fit at random in a 10 m × 10 m region with centres 2 m apart (min_gap 1 m + twice the radius 0.5 m); expected a larger region, a smaller count or min_gap, or a grid",
            "error: w.toml:39:16: `agent_groups[1].grid.rows`: is 0, expected at least 1",
            "error: w.toml:41:39: `agent_groups[2].grid.spacing`: is 0.5 m, less than twice the radius 0.5 m: neighbours would overlap; expected spacing ≥ 1",
            "error: w.toml:44:10: `agent_groups[3].random`: is given with `grid`; expected one of `grid = {…}` or `random = {…}`",
            "error: w.toml:45:1: `agent_groups[4]`: places nothing; expected `grid = {rows, cols, spacing, origin}` or `random = {count, region, min_gap, seed}`",
        ],
    );
}

#[test]
fn obstacle_fields_and_formation_shapes_with_bad_keys() {
    assert_errors(
        "[checks]",
        "[[obstacle_fields]]\nshape = \"circle\"\nrandom = {count = 3, region = [[50.0, 0.0], [40.0, 10.0]]}\n\
         [[obstacle_fields]]\nshape = \"rectangle\"\nradius = 1.0\nrandom = {count = 3, region = [[50.0, 0.0], [60.0, 10.0]], min_gap = -1.0}\n\
         [checks]",
        &[
            "error: w.toml:50:1: `obstacle_fields[0]`: has no `radius`; a circle field needs `radius = 1.0`",
            "error: w.toml:52:31: `obstacle_fields[0].random.region`: is [[50.0, 0.0], [40.0, 10.0]], expected [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1",
            "error: w.toml:53:1: `obstacle_fields[1]`: has no `size`; a rectangle field needs `size = [width, height]`",
            "error: w.toml:55:10: `obstacle_fields[1].radius`: is given for a rectangle field, which has none",
            "error: w.toml:56:70: `obstacle_fields[1].random.min_gap`: is -1, expected a finite number ≥ 0",
        ],
    );
    // A key that does not load hides the value checks of every generator (as elsewhere).
    assert_errors(
        "[checks]",
        "[[obstacle_fields]]\nshape = \"circel\"\nrandom = {count = 3, region = [[50.0, 0.0], [60.0, 10.0]]}\n[checks]",
        &["error: w.toml:51:9: `obstacle_fields[0].shape`: unknown value `circel`, expected one of `point`, `circle`, `rectangle`; did you mean `circle`?"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nshape = {kind = \"wedge\", spacing = 2.0}",
        &["error: w.toml:25:9: `formation.shape`: is given with `points`; expected one of `points = [[x, y], …]` or `shape = {kind, spacing}`"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "shape = {kind = \"star\", spacing = 0.0}",
        &["error: w.toml:24:17: `formation.shape.kind`: unknown value `star`, expected one of `grid`, `circle`, `wedge`, `line`"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "shape = {kind = \"line\", spacing = 0.0}",
        &["error: w.toml:24:35: `formation.shape.spacing`: is 0, expected a finite number > 0"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "velocity = [1.0, 0.0]",
        &["error: w.toml:23:1: `formation`: has no `points`; expected `points = [[x, y], …]`, one per agent, or `shape = {kind = \"grid\", spacing = …}`"],
    );
}

#[test]
fn generated_entities_that_collide_name_their_generator() {
    assert_errors(
        "[checks]",
        "[[agent_groups]]\ngrid = {rows = 1, cols = 2, spacing = 2.0, origin = [20.0, 0.0]}\nmass = -1.0\n[checks]",
        &[
            "error: w.toml:24:10: `formation.points`: has 2 points for 4 agents; expected one point per agent, in agent order",
            "error: w.toml:51:8: `agent_groups[0].grid`: generated agent 2: is inside obstacle 0 (circle); expected a start outside every obstacle",
            "error: w.toml:51:8: `agent_groups[0].grid`: generated agent 3: is 0.500 m from obstacle 0, expected at least `checks.min_clearance` = 2 m",
            "error: w.toml:52:8: `agent_groups[0].mass`: is -1, expected a number > 0",
        ],
    );
}

#[test]
fn moving_obstacle_keys_all_at_once() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\nvelocity = [1.0, 0.0]\npath = [[20.0, 0.0]]\nspeed = 0.0\n\n[[obstacles]]\nshape = \"polygon\"",
        &[
            "error: w.toml:42:8: `obstacles[0].path`: is given with `velocity`; expected one of `velocity = [vx, vy]` or `path = [[x, y], …]` with `speed`",
            "error: w.toml:42:8: `obstacles[0].path`: has 1 point(s), expected at least 2",
            "error: w.toml:43:9: `obstacles[0].speed`: is 0, expected a number > 0",
        ],
    );
}

#[test]
fn moving_obstacle_path_repeats_a_point() {
    assert_errors(
        "points = [[-20.0, 0.0], [-20.0, 10.0]]",
        "points = [[-20.0, 0.0], [-20.0, 10.0]]\npath = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]\nspeed = -2.0",
        &[
            "error: w.toml:49:8: `obstacles[2].path`: repeats point 2 ([1.0, 0.0]) right after point 1; expected consecutive points to differ",
            "error: w.toml:50:9: `obstacles[2].speed`: is -2, expected a number > 0",
        ],
    );
}

#[test]
fn moving_obstacle_speed_and_loop_need_a_path() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\nspeed = 1.0\nloop = true\n\n[[obstacles]]\nshape = \"polygon\"",
        &[
            "error: w.toml:41:9: `obstacles[0].speed`: is given without `path`; expected `speed` only with `path = [[x, y], …]`",
            "error: w.toml:42:8: `obstacles[0].loop`: is given without `path`; expected `loop` only with `path = [[x, y], …]`",
        ],
    );
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\npath = [[20.0, 0.0], [30.0, 0.0]]\n\n[[obstacles]]\nshape = \"polygon\"",
        &["error: w.toml:41:8: `obstacles[0].path`: has no `speed`; expected `speed = …` (m/s, > 0) with a path"],
    );
}

#[test]
fn moving_obstacle_keys_of_the_wrong_type() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\nvelocity = 2.0\nloop = \"yes\"\nspeeed = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        &[
            "error: w.toml:41:12: `obstacles[0].velocity`: invalid type: floating point `2.0`, expected an array of length 2",
            "error: w.toml:42:8: `obstacles[0].loop`: invalid type: string \"yes\", expected a boolean",
            "error: w.toml:43:1: `obstacles[0].speeed`: unknown key `speeed` for a circle obstacle, expected `shape`, `at`, `radius`, `velocity`, `path`, `speed` or `loop`; did you mean `speed`?",
        ],
    );
}

#[test]
fn vectors_of_the_wrong_length_are_located_errors_whatever_they_hold() {
    // Each in its own table: serde reports the first problem of a table only.
    let text = mutate("start = [0.0, 0.0]", "start = [0.0, 0.0, \"x\", true]")
        .replacen("start = [3.0, 0.0]", "start = [3.0, 0.0]\nbias = [1.0]", 1)
        .replacen("r = [5, 7]", "r = [5, 7, 9]", 1)
        .replacen(
            "points = [[0.0, 0.0], [3.0, 0.0]]",
            "points = [[0.0, 0.0], [3.0, 0.0, 1.0]]",
            1,
        )
        .replacen("at = [20.0, 0.0]", "at = [20.0, 0.0, 0.0, 0.0]", 1);
    let errors = shown(&World::parse(&text, "w.toml").unwrap_err());
    assert_eq!(
        errors.lines().collect::<Vec<_>>(),
        [
            "error: w.toml:11:5: `controller.r`: expected 2 whole numbers [p, q], found 3 entries; write `r = [p, q]`, two positive odd integers with r = p/q",
            "error: w.toml:24:23: `formation.points[1]`: expected 2 numbers [x, y], found 3 entries",
            "error: w.toml:27:9: `agents[0].start`: expected 2 numbers [x, y], found 4 entries",
            "error: w.toml:36:8: `agents[1].bias`: expected 2 numbers [x, y], found 1 entry",
            "error: w.toml:40:6: `obstacles[0].at`: expected 2 numbers [x, y], found 4 entries",
        ]
    );
    assert_errors(
        "estimate = [1.0, 0.0, 0.0, 0.0]",
        "estimate = [1.0, 0.0, 0.0, 0.0, 9.0]",
        &["error: w.toml:32:12: `agents[0].estimate`: expected 4 numbers [mass, damping, g_x, g_y], found 5 entries"],
    );
    assert_errors(
        "theta_min = [0.2, 0.0, -5.0, -5.0]",
        "theta_min = [0.2, 0.0, -5.0, -5.0, [1]]",
        &["error: w.toml:13:13: `controller.theta_min`: expected 4 numbers [mass, damping, g_x, g_y], found 5 entries"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "shape = {kind = \"line\", spacing = 3.0, origin = [1.0, 2.0, 3.0]}",
        &["error: w.toml:24:49: `formation.shape.origin`: expected 2 numbers [x, y], found 3 entries"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "points = [[0.0, 0.0], [3.0, 0.0]]\nvelocity = [1.0, 0.0, 0.0]",
        &["error: w.toml:25:12: `formation.velocity`: expected 2 numbers [x, y], found 3 entries"],
    );
    assert_errors(
        "[checks]",
        "[[agent_groups]]\nrandom = {count = 2, region = [[50.0, 50.0], [60.0, 60.0], [70.0, 70.0]]}\n[checks]",
        &["error: w.toml:51:31: `agent_groups[0].random.region`: expected 2 points [[x0, y0], [x1, y1]], found 3 entries"],
    );
}

#[test]
fn a_dotted_override_of_the_wrong_length_names_its_override() {
    let overrides = vec![(
        "agents[0].start".to_string(),
        toml::Value::Array(vec![1.into(), 2.into(), 3.into()]),
    )];
    let problems = World::with_dotted(BASE, "w.toml", &overrides).unwrap_err();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].override_index, Some(0));
    assert_eq!(problems[0].key.as_deref(), Some("agents[0].start"));
    assert_eq!(
        problems[0].message,
        "expected 2 numbers [x, y], found 3 entries"
    );
}

#[test]
fn values_that_would_blow_up_in_the_run_are_out_of_range() {
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\npath = [[20.0, 0.0], [30.0, 0.0]]\nspeed = 1e300\nloop = true\n\n[[obstacles]]\nshape = \"polygon\"",
        &["error: w.toml:42:9: `obstacles[0].speed`: is 1e300, outside the range nsbsim simulates: expected |value| in [1e-9, 1e6] m/s"],
    );
    assert_errors(
        "radius = 1.0\n\n[[obstacles]]\nshape = \"polygon\"",
        "radius = 1.0\nvelocity = [1e300, 0.0]\n\n[[obstacles]]\nshape = \"polygon\"",
        &["error: w.toml:41:12: `obstacles[0].velocity`: is 1e300, outside the range nsbsim simulates: expected |value| in [1e-9, 1e6] m/s"],
    );
    assert_errors(
        "[checks]",
        "[noise]\nposition = 1e300\nvelocity = 1e-300\n[checks]",
        &["error: w.toml:51:12: `noise.position`: is 1e300, outside the range nsbsim simulates: expected |value| in [0e0, 1e6] m"],
    );
    assert_errors(
        "points = [[0.0, 0.0], [3.0, 0.0]]",
        "shape = {kind = \"line\", spacing = 1e-300}",
        &["error: w.toml:24:35: `formation.shape.spacing`: is 1e-300, outside the range nsbsim simulates: expected |value| in [1e-6, 1e6] m"],
    );
    assert_errors(
        "[checks]",
        "[[agent_groups]]\nrandom = {count = 2, region = [[50.0, 50.0], [60.0, 60.0]], min_gap = 1e300}\n[checks]",
        &["error: w.toml:51:71: `agent_groups[0].random.min_gap`: is 1e300, outside the range nsbsim simulates: expected |value| in [0e0, 1e6] m"],
    );
}

#[test]
fn flags_out_of_range_are_refused_and_print_their_value_as_written() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("w.toml"), BASE).unwrap();
    let out = nsbsim(&["run", "w.toml", "--realtime", "1e-300"], dir.path());
    assert_clean_usage_error(
        &out,
        "error: --realtime 1e-300: expected 0 (as fast as possible) or a factor in [1e-3, 1e6]",
    );
    let out = nsbsim(&["run", "w.toml", "--chunk-wall", "1e300"], dir.path());
    assert_clean_usage_error(
        &out,
        "error: --chunk-wall 1e300: expected a number of seconds > 0 and ≤ 86400 (one day)",
    );
}

#[test]
fn a_mission_below_motion_and_a_polyline_that_repeats_a_vertex() {
    assert_errors(
        "priority = [\"avoidance\", \"motion\"]",
        "priority = [\"motion\", \"separation\"]",
        &["error: w.toml:17:12: `missions.priority`: ranks separation below \"motion\", where it can never act (the motion task uses both dimensions of every agent); expected \"motion\" last"],
    );
    assert_errors(
        "points = [[-20.0, 0.0], [-20.0, 10.0]]",
        "points = [[-20.0, 0.0], [-20.0, 10.0], [-20.0, 10.0]]",
        &["error: w.toml:48:40: `obstacles[2].points[2]`: repeats point 1 [-20.0, 10.0]; expected consecutive points to differ"],
    );
}

#[test]
fn an_obstacle_typo_hides_no_other_value_error() {
    let text = mutate("shape = \"circle\"", "shape = \"circel\"")
        .replacen("safe_distance = 2.0", "safe_distance = -2.0", 1)
        .replacen("mass = 1.0", "mass = 0.0", 1);
    let errors = shown(&World::parse(&text, "w.toml").unwrap_err());
    assert_eq!(
        errors.lines().collect::<Vec<_>>(),
        [
            "error: w.toml:20:17: `missions.avoidance.safe_distance`: is -2, expected a number ≥ 0",
            "error: w.toml:29:8: `agents[0].mass`: is 0, expected a number > 0",
            "error: w.toml:38:9: `obstacles[0].shape`: unknown shape \"circel\", expected `point`, `circle`, `rectangle`, `polygon` or `polyline`; did you mean `circle`?",
        ]
    );
}

/// The world's warnings, as `validate` prints them.
fn warnings_of(text: &str) -> Vec<String> {
    let world = World::parse(text, "w.toml").expect("a world with warnings is valid");
    world
        .warnings()
        .iter()
        .map(|w| format!("warning: {w}"))
        .collect()
}

#[test]
fn times_at_or_after_the_end_of_the_run_are_warned_about() {
    let text = mutate(
        "points = [[0.0, 0.0], [3.0, 0.0]]\n",
        "points = [[0.0, 0.0], [3.0, 0.0]]\n[[formation.phases]]\nat = 0.5\nvelocity = [1.0, 0.0]\n[[formation.phases]]\nat = 1.0\nvelocity = [0.0, 0.0]\n",
    )
    .replacen("max_force = 20.0", "max_force = 20.0\nfail_at = 2.0", 1)
    .replacen("min_clearance = 2.0", "min_clearance = 2.0\nsettle_by = 1.0\nsettle_within = 0.6", 1);
    assert_eq!(
        warnings_of(&text),
        [
            "warning: w.toml:29:6: `formation.phases[1].at`: is 1 s, at or after the end of the run (`simulation.duration` = 1 s): the phase never starts",
            "warning: w.toml:38:11: `agents[0].fail_at`: is 2 s, at or after the end of the run (`simulation.duration` = 1 s): the agent never fails",
            "warning: w.toml:59:13: `checks.settle_by`: is 1 s, at or after the end of the run (`simulation.duration` = 1 s): it only asks that the agents settle before the run ends",
            "warning: w.toml:60:17: `checks.settle_within`: is 0.6 s, but the run ends 0.5 s after the last phase starts (at 0.5 s): that phase is judged on less than its window",
        ]
    );
    // A longer run (`--duration`) has none of them.
    let world = World::parse(&text, "w.toml").unwrap();
    let longer = world
        .with_overrides(&nsbsim::world::Overrides {
            controller: None,
            duration: Some(10.0),
        })
        .unwrap();
    assert_eq!(longer.warnings(), []);
    assert_eq!(warnings_of(BASE), Vec::<String>::new());
}

#[test]
fn a_resting_formation_point_inside_an_obstacle_is_warned_about() {
    // At rest (velocity 0): agent 1's point is the circle's centre.
    assert_eq!(
        warnings_of(&mutate(
            "points = [[0.0, 0.0], [3.0, 0.0]]",
            "points = [[0.0, 0.0], [20.0, 0.5]]"
        )),
        ["warning: w.toml:24:23: `formation.points[1]`: puts agent 1 at rest at [20, 0.5], inside obstacle 0 (circle) with its radius 0.5 m: the agent can never reach it"]
    );
    // Moving on at the end, it is only passed through.
    assert_eq!(
        warnings_of(&mutate(
            "points = [[0.0, 0.0], [3.0, 0.0]]",
            "points = [[0.0, 0.0], [20.0, 0.5]]\nvelocity = [1.0, 0.0]"
        )),
        Vec::<String>::new()
    );
    // The end of the waypoints is where it rests.
    assert_eq!(
        warnings_of(&mutate(
            "points = [[0.0, 0.0], [3.0, 0.0]]",
            "points = [[0.0, 0.0], [3.0, 0.0]]\nwaypoints = [[1.5, 0.0], [-18.5, 5.0]]\nspeed = 100.0"
        )),
        [
            "warning: w.toml:24:11: `formation.points[0]`: puts agent 0 at rest at [-20, 5], inside obstacle 2 (polyline) with its radius 0.5 m: the agent can never reach it",
        ]
    );
}

#[test]
fn a_step_too_coarse_for_the_gains_is_warned_about() {
    // Bound 2m/(c_sigma + d + m(c1 + c2·ζ1 + k)) = 2/(4 + 1 + 0.5·4.7926 + 0.5) = 0.2533 s.
    assert_eq!(
        warnings_of(&mutate("dt = 0.01", "dt = 0.15")),
        ["warning: w.toml:5:6: `simulation.dt`: is 0.15 s, above 0.4 × the step bound 0.2533 s of agent 0 (2m/(c_sigma + d + m·(c1 + c2·ζ1 + k)) with m = 1 kg, d = 0 N·s/m): the discrete law may oscillate or not settle; expected dt ≤ 0.1013"]
    );
    assert_eq!(
        warnings_of(&mutate("dt = 0.01", "dt = 0.1")),
        Vec::<String>::new()
    );
}

#[test]
fn a_control_period_too_coarse_for_the_gains_is_warned_about() {
    // At dt = 0.01 the law steps every 15 ticks at 100/15 Hz: 0.15 s, as above.
    assert_eq!(
        warnings_of(&mutate("duration = 1.0", "duration = 1.0\ncontrol_rate = 6.666666666666667")),
        ["warning: w.toml:7:16: `simulation.control_rate`: is 6.666666666666667 Hz, a control period of 0.15 s, above 0.4 × the step bound 0.2533 s of agent 0 (2m/(c_sigma + d + m·(c1 + c2·ζ1 + k)) with m = 1 kg, d = 0 N·s/m): the discrete law may oscillate or not settle; expected dt ≤ 0.1013"]
    );
    assert_eq!(
        warnings_of(&mutate(
            "duration = 1.0",
            "duration = 1.0\ncontrol_rate = 10.0"
        )),
        Vec::<String>::new()
    );
}

#[test]
fn validate_and_run_print_warnings_and_the_run_logs_them() {
    let dir = tempfile::tempdir().unwrap();
    let text = mutate("max_force = 20.0", "max_force = 20.0\nfail_at = 5.0");
    std::fs::write(dir.path().join("w.toml"), text).unwrap();
    let warning = "warning: w.toml:32:11: `agents[0].fail_at`: is 5 s, at or after the end of the run (`simulation.duration` = 1 s): the agent never fails";
    let out = nsbsim(&["validate", "w.toml"], dir.path());
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&out.stderr).trim_end(), warning);
    let out = nsbsim(&["run", "w.toml", "-o", "w.mcap"], dir.path());
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains(warning));
    let log = nsbsim::log::read_log(&dir.path().join("w.mcap")).unwrap();
    let events: Vec<String> = log
        .events
        .iter()
        .map(|m| String::from_utf8_lossy(&m.data).into_owned())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e.contains("`agents[0].fail_at`: is 5 s, at or after the end of the run")),
        "{events:?}"
    );
}

/// Every key of the schema's structs (and of an obstacle entry), under the
/// sections that struct is read at.
fn schema_keys() -> Vec<String> {
    let schema = include_str!("../../src/world/schema.rs");
    let sections: &[(&str, &[&str])] = &[
        ("WorldFile", &[""]),
        ("Simulation", &["simulation."]),
        ("ControllerParams", &["controller."]),
        ("ApfParams", &["controller.apf."]),
        ("OrcaParams", &["controller.orca."]),
        ("CbfParams", &["controller.cbf."]),
        ("Missions", &["missions."]),
        (
            "GainMission",
            &["missions.formation.", "missions.barycenter."],
        ),
        (
            "RepulsionParams",
            &["missions.avoidance.", "missions.separation."],
        ),
        ("Formation", &["formation."]),
        ("Phase", &["formation.phases[]."]),
        ("AgentSpec", &["agent_defaults.", "agents[]."]),
        ("Noise", &["noise."]),
        ("Disturbance", &["disturbance."]),
        ("ChecksSpec", &["checks."]),
        ("FormationShape", &["formation.shape."]),
        (
            "GridSpec",
            &["agent_groups[].grid.", "obstacle_fields[].grid."],
        ),
        (
            "RandomSpec",
            &["agent_groups[].random.", "obstacle_fields[].random."],
        ),
        ("AgentGroup", &["agent_groups[]."]),
        ("ObstacleField", &["obstacle_fields[]."]),
        ("ObstacleEntry", &[]),
        ("Network", &["network."]),
        ("NetworkPhase", &["network.phases[]."]),
    ];
    let mut keys = Vec::new();
    let mut current: Option<&[&str]> = None;
    let mut skip_next = false;
    for line in schema.lines() {
        let line = line.trim();
        if let Some(rest) = line
            .strip_prefix("pub struct ")
            .filter(|r| !r.ends_with(';'))
        {
            let name = rest.split(['<', ' ', '{']).next().unwrap();
            let found = sections.iter().find(|(n, _)| *n == name);
            current = Some(
                found
                    .unwrap_or_else(|| panic!("struct {name} has no section here"))
                    .1,
            );
        } else if line == "}" {
            current = None;
        } else if line.starts_with("#[serde(skip)]") || line.starts_with("#[serde(flatten)]") {
            skip_next = true;
        } else if let (Some(prefixes), Some(field)) = (current, line.strip_prefix("pub ")) {
            let name = field.split(':').next().unwrap();
            if !std::mem::take(&mut skip_next) {
                keys.extend(prefixes.iter().map(|p| format!("{p}{name}")));
            }
        }
    }
    for key in [
        "shape", "at", "radius", "size", "angle", "points", "velocity", "path", "speed", "loop",
    ] {
        keys.push(format!("obstacles[].{key}"));
    }
    keys
}

#[test]
fn every_key_of_the_world_format_is_documented() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/world-format.md"))
        .expect("docs/world-format.md exists");
    let keys = schema_keys();
    assert!(keys.len() > 100, "{keys:?}");
    let missing: Vec<&String> = keys
        .iter()
        .filter(|k| !doc.contains(&format!("| `{k}` |")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/world-format.md has no row for {missing:?}"
    );
}

/// One agent driven 11 m to rest, with the default gains, at step `dt`:
/// its final error.
fn final_error_at(dt: f64, dir: &std::path::Path) -> (usize, f64) {
    let text = format!(
        "name = \"dt\"\n[simulation]\ndt = {dt}\nduration = 40.0\n[formation]\npoints = [[10.0, 5.0]]\n[[agents]]\nstart = [0.0, 0.0]\n"
    );
    let world = World::parse(&text, "dt.toml").unwrap();
    let warned = world.warnings().len();
    let (outcome, _) = crate::common::run_and_read(world, None, None, dir);
    (warned, outcome.summary.agents[0].final_position_error)
}

#[test]
fn the_step_warning_comes_before_the_law_stops_settling() {
    // Measured: settles at dt = 0.1 s (no warning, bound 0.2533 s), warned
    // from 0.1013 s, and no longer settles at 0.2 s.
    let dir = tempfile::tempdir().unwrap();
    let (warned, error) = final_error_at(0.1, dir.path());
    assert_eq!(warned, 0);
    assert!(error < 1e-3, "{error}");
    let (warned, error) = final_error_at(0.2, dir.path());
    assert_eq!(warned, 1);
    assert!(error > 0.05, "{error}");
}
