//! World generators: `[[agent_groups]]`, `[[obstacle_fields]]` and
//! `[formation] shape` expand into ordinary agents, obstacles and points;
//! `nsbsim validate --expand` prints them plain, and without `--expand` the
//! resolved world keeps the generators (seeds and defaults filled in).

use std::process::Command;

use nsbsim::world::{Obstacle, World};

const WORLD: &str = r#"name = "gen"
[simulation]
duration = 1.0
seed = 3
[formation]
shape = {kind = "grid", spacing = 6.0}
velocity = [2.0, 0.0]
[agent_defaults]
mass = 2.0
[[agents]]
start = [-40.0, -40.0]
[[agent_groups]]
grid = {rows = 2, cols = 3, spacing = 3.0, origin = [1.0, 2.0]}
radius = 0.4
[[agent_groups]]
random = {count = 50, region = [[-30.0, 20.0], [-10.0, 40.0]], min_gap = 1.0}
[[obstacles]]
shape = "point"
at = [80.0, 0.0]
[[obstacle_fields]]
random = {count = 40, region = [[100.0, -50.0], [200.0, 50.0]], min_gap = 5.0, seed = 9}
shape = "circle"
radius = 1.0
[[obstacle_fields]]
grid = {rows = 2, cols = 2, spacing = 10.0, origin = [-100.0, 0.0]}
shape = "rectangle"
size = [2.0, 4.0]
[checks]
min_clearance = 0.0
"#;

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
fn groups_and_fields_expand_into_ordinary_agents_and_obstacles() {
    let w = World::parse(WORLD, "gen.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.agents().len(), 1 + 6 + 50);
    assert_eq!(w.obstacles().len(), 1 + 40 + 4);
    assert_eq!(w.formation().points.len(), w.agents().len());
    // Explicit entries first, then each generator in file order.
    assert_eq!(w.agents()[0].start, [-40.0, -40.0]);
    assert_eq!(w.agents()[1].start, [1.0, 2.0]);
    assert_eq!(w.agents()[3].start, [7.0, 2.0]);
    assert_eq!(w.agents()[4].start, [1.0, 5.0]);
    // Group keys over [agent_defaults] over the built-in defaults.
    assert_eq!((w.agents()[1].radius, w.agents()[1].mass), (0.4, 2.0));
    assert_eq!((w.agents()[7].radius, w.agents()[7].mass), (0.5, 2.0));
    let random = &w.agents()[7..];
    for (i, a) in random.iter().enumerate() {
        assert!((-30.0..-10.0).contains(&a.start[0]) && (20.0..40.0).contains(&a.start[1]));
        for b in &random[i + 1..] {
            assert!(distance(a.start, b.start) >= 1.0 + 2.0 * 0.5);
        }
    }
    for (i, o) in w.obstacles()[1..41].iter().enumerate() {
        let Obstacle::Circle { at, radius } = o else {
            panic!("{o:?}")
        };
        assert_eq!(*radius, 1.0);
        for p in &w.obstacles()[i + 2..41] {
            let Obstacle::Circle { at: q, .. } = p else {
                unreachable!()
            };
            assert!(distance(*at, *q) >= 5.0 + 2.0);
        }
    }
    assert_eq!(
        w.obstacles()[44],
        Obstacle::Rectangle {
            at: [-90.0, 10.0],
            size: [2.0, 4.0],
            angle: 0.0
        }
    );
    // The shape is centred on the agents' mean start.
    let mean = |p: &[[f64; 2]]| {
        let s = p.iter().fold([0.0, 0.0], |a, q| [a[0] + q[0], a[1] + q[1]]);
        [s[0] / p.len() as f64, s[1] / p.len() as f64]
    };
    let starts: Vec<[f64; 2]> = w.agents().iter().map(|a| a.start).collect();
    assert!(distance(mean(&w.formation().points), mean(&starts)) < 1e-9);
}

#[test]
fn the_same_seed_places_the_same_points_and_another_seed_others() {
    let a = World::parse(WORLD, "gen.toml").unwrap();
    let b = World::parse(WORLD, "gen.toml").unwrap();
    assert_eq!(a.agents(), b.agents());
    assert_eq!(a.obstacles(), b.obstacles());
    // The group's seed defaults to [simulation] seed + its index.
    let c = World::parse(&WORLD.replace("seed = 3", "seed = 4"), "gen.toml").unwrap();
    assert_ne!(a.agents()[7..], c.agents()[7..]);
    assert_eq!(a.obstacles(), c.obstacles(), "the field's seed is given");
    let d = World::parse(
        &WORLD.replace("min_gap = 1.0}", "min_gap = 1.0, seed = 4}"),
        "gen.toml",
    )
    .unwrap();
    assert_eq!(a.agents(), d.agents());
}

#[test]
fn resolved_worlds_keep_generators_and_expanded_ones_are_plain() {
    let w = World::parse(WORLD, "gen.toml").unwrap();
    let compact = w.to_toml();
    assert!(compact.contains("[[agent_groups]]"), "{compact}");
    assert!(compact.contains("seed = 4\n"), "{compact}");
    assert_eq!(compact.matches("[[agents]]").count(), 1);
    let again = World::parse(&compact, "resolved.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.to_toml(), compact);
    assert_eq!(
        (again.agents(), again.obstacles(), again.formation()),
        (w.agents(), w.obstacles(), w.formation())
    );
    let expanded = w.to_toml_expanded();
    assert!(!expanded.contains("agent_groups"), "{expanded}");
    assert!(!expanded.contains("obstacle_fields"));
    assert!(!expanded.contains("shape = {"));
    assert_eq!(expanded.matches("[[agents]]").count(), 57);
    assert_eq!(expanded.matches("[[obstacles]]").count(), 45);
    let plain = World::parse(&expanded, "expanded.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (plain.agents(), plain.obstacles(), plain.formation()),
        (w.agents(), w.obstacles(), w.formation())
    );
    assert_eq!(plain.to_toml(), expanded);
}

#[test]
fn validate_expand_prints_plain_entries() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gen.toml");
    std::fs::write(&path, WORLD).unwrap();
    let out = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
            .args(args)
            .arg(&path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let w = World::parse(WORLD, "gen.toml").unwrap();
    assert_eq!(out(&["validate"]), w.to_toml());
    assert_eq!(out(&["validate", "--expand"]), w.to_toml_expanded());
}

#[test]
fn every_formation_shape_gives_one_point_per_agent_spaced_as_asked() {
    for kind in ["grid", "circle", "wedge", "line"] {
        let text = WORLD.replace("kind = \"grid\"", &format!("kind = \"{kind}\""));
        let w = World::parse(&text, "gen.toml").unwrap_or_else(|e| panic!("{kind}: {e}"));
        let p = &w.formation().points;
        assert_eq!(p.len(), 57);
        let nearest = p[1..]
            .iter()
            .map(|q| distance(p[0], *q))
            .fold(f64::INFINITY, f64::min);
        assert!((nearest - 6.0).abs() < 1e-9, "{kind}: {nearest}");
    }
}

#[test]
fn big_random_worlds_generate_in_linear_time() {
    // 100,000 agents among 10,000 obstacles: quadratic placement or
    // validation would take minutes here (no timing asserted).
    let text = r#"name = "big"
[simulation]
duration = 1.0
[formation]
shape = {kind = "grid", spacing = 3.0}
[[agent_groups]]
random = {count = 100000, region = [[0.0, 0.0], [1000.0, 1000.0]], min_gap = 0.5}
[[obstacle_fields]]
random = {count = 10000, region = [[1100.0, 0.0], [2100.0, 1000.0]], min_gap = 1.0}
shape = "point"
[checks]
min_clearance = 0.0
"#;
    let w = World::parse(text, "big.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((w.agents().len(), w.obstacles().len()), (100_000, 10_000));
}

/// A world whose generators each stay under the per-generator cap (10⁷) but
/// whose total does not: six groups of 10⁷ (about 9 GB of agents) in 1 KB.
fn over_the_total(groups: &str, fields: &str) -> String {
    format!(
        "name = \"big\"\n[simulation]\nduration = 1.0\n[formation]\nshape = {{kind = \"grid\", spacing = 1.0}}\n\
         [[agents]]\nstart = [0.0, 0.0]\n{groups}[[obstacles]]\nshape = \"point\"\nat = [-50.0, 0.0]\n{fields}"
    )
}

#[test]
fn the_total_of_every_generated_kind_is_capped_before_anything_is_made() {
    let group = "[[agent_groups]]\ngrid = {rows = 2500, cols = 4000, spacing = 1.0, origin = [10.0, 10.0]}\n";
    let text = over_the_total(&group.repeat(6), "");
    let start = std::time::Instant::now();
    let e = World::parse(&text, "big.toml").unwrap_err().to_string();
    assert_eq!(
        e,
        "big.toml:9:8: `agent_groups[0].grid`: brings the agents to 10000001 in all, expected at most 10000000 agents in one world (written and generated together)"
    );
    // Refused from the counts: nothing was generated.
    assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    let field = "[[obstacle_fields]]\nshape = \"point\"\nrandom = {count = 6000000, region = [[100.0, 0.0], [1e6, 1e6]]}\n";
    let text = over_the_total("", &field.repeat(2));
    let e = World::parse(&text, "big.toml").unwrap_err().to_string();
    assert_eq!(
        e,
        "big.toml:16:19: `obstacle_fields[1].random.count`: brings the obstacles to 12000001 in all, expected at most 10000000 obstacles in one world (written and generated together)"
    );
}
