//! `nsbsim report` / `nsbsim compare`: every shipped world's report writes
//! every file, PNGs of the stated size, SVGs that are XML, and an index.html
//! that links only files that exist.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use rayon::prelude::*;

use nsbsim::report::{write_compare, write_report, ReportFiles};
use nsbsim::run::{run, RunOptions};
use nsbsim::world::{ControllerKind, Overrides, World};

fn worlds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

fn shipped_worlds() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(worlds_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 4, "shipped worlds: {v:?}");
    v
}

fn run_world(world: World, dir: &Path, name: &str, overrides: Overrides) -> PathBuf {
    let output = dir.join(format!("{name}.mcap"));
    let world = world.with_overrides(&overrides).expect("valid overrides");
    let outcome = run(
        world,
        &RunOptions {
            output: output.clone(),
            ..RunOptions::default()
        },
    )
    .expect("the run writes its log");
    assert_eq!(outcome.output, output);
    output
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().expect("PNG header decodes");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame decodes");
    // Not a blank image.
    let bpp = info.color_type.samples();
    let colours: HashSet<&[u8]> = buf[..info.buffer_size()].chunks(bpp).collect();
    assert!(colours.len() > 10, "{} looks blank", path.display());
    (info.width, info.height)
}

/// The values of every `attr="…"` in the page.
fn attribute_values(page: &str, attr: &str) -> Vec<String> {
    let pat = format!(" {attr}=\"");
    page.match_indices(&pat)
        .map(|(i, _)| {
            let rest = &page[i + pat.len()..];
            rest[..rest.find('"').expect("attribute closes")].to_string()
        })
        .collect()
}

/// Checks every file and every link of a report; returns the page.
fn check_files(files: &ReportFiles) -> String {
    for f in files.files() {
        let len = std::fs::metadata(&f)
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()))
            .len();
        assert!(len > 0, "{} is empty", f.display());
    }
    for fig in &files.figures {
        assert_eq!(png_size(&fig.png), fig.size, "{}", fig.png.display());
        let svg = std::fs::read_to_string(&fig.svg).unwrap();
        let doc = roxmltree::Document::parse(&svg)
            .unwrap_or_else(|e| panic!("{} is not XML: {e}", fig.svg.display()));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(
            svg.contains("t [s]") || svg.contains("x [m]"),
            "axes labelled"
        );
    }
    let page = std::fs::read_to_string(&files.index).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(!page.contains("<script"), "no scripts");
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "offline"
    );
    let ids: HashSet<String> = attribute_values(&page, "id").into_iter().collect();
    let mut linked = HashSet::new();
    for attr in ["src", "href"] {
        for v in attribute_values(&page, attr) {
            if let Some(anchor) = v.strip_prefix('#') {
                assert!(ids.contains(anchor), "#{anchor} has no target");
                continue;
            }
            assert!(
                !v.contains('/') && !v.contains(':'),
                "relative file name: {v}"
            );
            let target = files.dir.join(&v);
            assert!(
                target.is_file(),
                "index.html links {v}, which does not exist"
            );
            linked.insert(v);
        }
    }
    for fig in &files.figures {
        for f in [&fig.png, &fig.svg] {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            assert!(linked.contains(&name), "index.html does not show {name}");
        }
    }
    page
}

fn names(files: &ReportFiles) -> Vec<&str> {
    files.figures.iter().map(|f| f.name.as_str()).collect()
}

/// Long enough for the small worlds to meet their obstacles, so the zoomed
/// trajectories are drawn; a second of a swarm (the CI gate runs each world
/// at full length, and every file of its report is drawn after one second).
fn report_duration(world: &World) -> f64 {
    if world.agents().len() > 100 {
        1.0
    } else {
        20.0
    }
}

#[test]
fn report_of_each_shipped_world_writes_every_file() {
    let tmp = tempfile::tempdir().unwrap();
    // The worlds on every core: this test is the suite's longest, and last.
    shipped_worlds().par_iter().for_each(|path| {
        let world = World::load(path).unwrap();
        let name = world.name().to_string();
        let has_obstacles = !world.obstacles().is_empty();
        let description = world.description().to_string();
        let duration = report_duration(&world);
        let log = run_world(
            world,
            tmp.path(),
            &name,
            Overrides {
                duration: Some(duration),
                ..Default::default()
            },
        );
        let out = tmp.path().join(format!("report-{name}"));
        let files = write_report(&log, &out).unwrap();
        let page = check_files(&files);
        let mut expected = vec![
            "trajectories",
            "force_x",
            "force_y",
            "position_error",
            "q_tilde",
            "position_error_log",
            "q_tilde_log",
            "theta_mass",
            "theta_damping",
            "theta_gx",
            "theta_gy",
        ];
        if has_obstacles {
            expected.extend(["trajectories_obstacles", "clearance"]);
        }
        let mut got = names(&files);
        got.sort_unstable();
        expected.sort_unstable();
        assert_eq!(got, expected, "{name}");
        assert!(page.contains(&name));
        assert!(page.contains(&description.replace('&', "&amp;")));
        assert!(page.contains("Summary per agent") && page.contains("Checks"));
        // Rings and bounds are drawn and named.
        let traj = std::fs::read_to_string(out.join("trajectories.svg")).unwrap();
        assert!(
            traj.contains("agent ") && traj.contains("desired"),
            "{name}"
        );
        if has_obstacles {
            assert!(traj.contains("safe_distance") && traj.contains("activation_distance"));
            let clr = std::fs::read_to_string(out.join("clearance.svg")).unwrap();
            assert!(clr.contains("safe_distance"));
        }
        let force = std::fs::read_to_string(out.join("force_x.svg")).unwrap();
        assert!(force.contains("max_force 20 N"), "{name}: ±max_force drawn");
        let theta = std::fs::read_to_string(out.join("theta_mass.svg")).unwrap();
        assert!(theta.contains("true mass"), "{name}: true Θ drawn");
    });
}

#[test]
fn compare_nftsm_against_asymptotic() {
    let tmp = tempfile::tempdir().unwrap();
    let world = World::load(&worlds_dir().join("paper-obstacles.toml")).unwrap();
    let mut logs = Vec::new();
    for kind in [ControllerKind::Nftsm, ControllerKind::Asymptotic] {
        logs.push(run_world(
            world.clone(),
            tmp.path(),
            &kind.to_string(),
            Overrides {
                controller: Some(kind),
                duration: Some(20.0),
            },
        ));
    }
    // The same controller twice, under one file name in two folders: labels stay distinct.
    let again = tmp.path().join("again");
    std::fs::create_dir_all(&again).unwrap();
    std::fs::copy(&logs[0], again.join("nftsm.mcap")).unwrap();
    logs.push(again.join("nftsm.mcap"));

    let out = tmp.path().join("compare");
    let files = write_compare(&logs, &out).unwrap();
    let page = check_files(&files);
    assert!(names(&files).contains(&"compare_position_error"));
    assert!(names(&files).contains(&"compare_q_tilde"));
    for label in [
        "nftsm (nftsm.mcap) #1",
        "nftsm (nftsm.mcap) #2",
        "asymptotic (asymptotic.mcap)",
    ] {
        assert!(page.contains(label), "{label} in the table");
    }
    let svg = std::fs::read_to_string(out.join("compare_position_error.svg")).unwrap();
    assert!(svg.contains("asymptotic (asymptotic.mcap)") && svg.contains("10⁻"));
    assert!(page.contains("settled") && page.contains("RMS error, last 10 s"));
}

/// Every obstacle shape, more agents than a figure shows, a world name that needs escaping.
#[test]
fn report_of_every_shape_and_many_agents() {
    let tmp = tempfile::tempdir().unwrap();
    let n = 14;
    let mut toml = String::from(
        "name = \"shapes<&>\"\ndescription = \"every <shape> & \\\"quotes\\\"\"\n\
         [simulation]\ndt = 0.01\nduration = 6.0\n\
         [missions]\npriority = [\"avoidance\", \"motion\"]\n\
         [missions.avoidance]\nsafe_distance = 1.0\nactivation_distance = 2.0\n\
         [formation]\nvelocity = [1.0, 0.0]\npoints = [",
    );
    for i in 0..n {
        toml.push_str(&format!("[{}.0, {}.0],", i % 7 * 3, i / 7 * 3));
    }
    toml.push_str("]\n[agent_defaults]\nradius = 0.3\nmax_force = 20.0\n");
    for i in 0..n {
        toml.push_str(&format!(
            "[[agents]]\nstart = [{}.0, {}.0]\n",
            i % 7 * 3 - 4,
            i / 7 * 3 - 1
        ));
    }
    toml.push_str(
        "[[obstacles]]\nshape = \"circle\"\nat = [30.0, 20.0]\nradius = 1.0\n\
         [[obstacles]]\nshape = \"rectangle\"\nat = [30.0, -10.0]\nsize = [2.0, 1.0]\nangle = 0.5\n\
         [[obstacles]]\nshape = \"polygon\"\npoints = [[40.0, 20.0], [42.0, 20.0], [41.0, 22.0]]\n\
         [[obstacles]]\nshape = \"polyline\"\npoints = [[40.0, -10.0], [44.0, -10.0], [44.0, -6.0]]\n\
         [[obstacles]]\nshape = \"point\"\nat = [50.0, 20.0]\n",
    );
    let world = World::parse(&toml, "shapes.toml").unwrap();
    let log = run_world(world, tmp.path(), "shapes", Overrides::default());
    let out = tmp.path().join("report");
    let files = write_report(&log, &out).unwrap();
    let page = check_files(&files);
    assert!(page.contains("shapes&lt;&amp;&gt;"), "world name escaped");
    assert!(!page.contains("shapes<&>"));
    assert!(page.contains("every &lt;shape&gt; &amp; &quot;quotes&quot;"));
    let traj = std::fs::read_to_string(out.join("trajectories.svg")).unwrap();
    assert!(
        traj.contains("showing 10 of 14 agents"),
        "subset said on the figure"
    );
    assert!(traj.contains("agent 13") && !traj.contains("agent 12<"));
    let err = std::fs::read_to_string(out.join("position_error.svg")).unwrap();
    assert!(err.contains("showing 10 of 14 agents"));
}

#[test]
fn cut_off_log_still_reports_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let world = World::load(&worlds_dir().join("paper-formation.toml")).unwrap();
    let log = run_world(
        world,
        tmp.path(),
        "full",
        Overrides {
            duration: Some(10.0),
            ..Default::default()
        },
    );
    let bytes = std::fs::read(&log).unwrap();
    let cut = tmp.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let files = write_report(&cut, &tmp.path().join("cut")).unwrap();
    assert!(
        files.warnings.iter().any(|w| w.contains("cut.mcap")),
        "{:?}",
        files.warnings
    );
    let page = check_files(&files);
    assert!(page.contains("class=\"warn\""));
}

fn nsbsim(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_report_defaults_and_unreadable_logs() {
    let tmp = tempfile::tempdir().unwrap();
    let world = World::load(&worlds_dir().join("paper-formation.toml")).unwrap();
    let log = run_world(
        world,
        tmp.path(),
        "pf",
        Overrides {
            duration: Some(3.0),
            ..Default::default()
        },
    );
    let (code, stdout, stderr) = nsbsim(&["report", log.to_str().unwrap()], tmp.path());
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(tmp.path().join("reports/pf/index.html").is_file());
    assert!(tmp.path().join("reports/pf/trajectories.png").is_file());
    let (code, _, stderr) = nsbsim(&["compare", "pf.mcap", "pf.mcap"], tmp.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(tmp
        .path()
        .join("reports/compare-paper-formation/index.html")
        .is_file());

    std::fs::write(tmp.path().join("junk.mcap"), b"not a log").unwrap();
    for args in [
        vec!["report", "missing.mcap"],
        vec!["report", "junk.mcap"],
        vec!["compare", "pf.mcap", "junk.mcap"],
        vec!["compare", "missing.mcap"],
    ] {
        let (code, _, stderr) = nsbsim(&args, tmp.path());
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

/// A measurement, not an assertion: how long `write_report` takes for the full
/// 90 s paper-obstacles log. Run with
/// `cargo test --release --test report -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement; run on a quiet machine"]
fn bench_report_of_full_paper_obstacles_run() {
    let tmp = tempfile::tempdir().unwrap();
    let world = World::load(&worlds_dir().join("paper-obstacles.toml")).unwrap();
    let log = run_world(world, tmp.path(), "paper-obstacles", Overrides::default());
    let mut times = Vec::new();
    for k in 0..5 {
        let start = std::time::Instant::now();
        let files = write_report(&log, &tmp.path().join(format!("r{k}"))).unwrap();
        times.push(start.elapsed().as_secs_f64());
        if k == 0 {
            check_files(&files);
        }
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "write_report, 90 s paper-obstacles log (18000 ticks, 5 agents): median {:.3} s, min {:.3} s, max {:.3} s",
        times[2], times[0], times[4]
    );
}

/// The text of every `<text>` element of an SVG file, trimmed.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

fn shows(texts: &[String], label: &str) -> bool {
    texts.iter().any(|t| t == label)
}

/// 48 agents resting on their desired points but one, far off and too weak
/// to get there: the stuck one appears in every per-agent figure.
fn crowd_with_a_stuck_agent(dir: &Path) -> PathBuf {
    let mut toml = String::from(
        "name = \"crowd\"\n[simulation]\ndt = 0.01\nduration = 2.0\nseed = 0\n[controller]\nkind = \"nftsm\"\n[formation]\nvelocity = [0.0, 0.0]\npoints = [",
    );
    let points: Vec<String> = (0..48).map(|i| format!("[{}.0, 0.0]", 3 * i)).collect();
    toml.push_str(&points.join(", "));
    toml.push_str("]\n[agent_defaults]\nradius = 0.5\nmass = 1.0\nmax_force = 20.0\n");
    toml.push_str("[[obstacles]]\nshape = \"circle\"\nat = [60.0, -40.0]\nradius = 1.0\n");
    for i in 0..48 {
        if i == 17 {
            toml.push_str("[[agents]]\nstart = [51.0, 30.0]\nmass = 50.0\nmax_force = 0.01\n");
        } else {
            toml.push_str(&format!("[[agents]]\nstart = [{}.0, 0.0]\n", 3 * i));
        }
    }
    let path = dir.join("crowd.toml");
    std::fs::write(&path, toml).unwrap();
    let world = World::load(&path).unwrap_or_else(|e| panic!("{e}"));
    run_world(world, dir, "crowd", Overrides::default())
}

#[test]
fn the_stuck_agent_of_48_is_in_every_per_agent_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let log = crowd_with_a_stuck_agent(tmp.path());
    let files = write_report(&log, &tmp.path().join("report")).unwrap();
    let mut checked = 0;
    for fig in &files.figures {
        let texts = svg_texts(&fig.svg);
        if !texts.iter().any(|t| t.starts_with("agent ")) {
            continue;
        }
        checked += 1;
        assert!(
            shows(&texts, "agent 17"),
            "{}: agent 17 is not shown",
            fig.name
        );
    }
    assert!(checked >= 9, "only {checked} per-agent figures");
}

#[test]
fn report_agents_picks_the_agents_and_names_an_unknown_one() {
    let tmp = tempfile::tempdir().unwrap();
    let log = crowd_with_a_stuck_agent(tmp.path());
    let out = tmp.path().join("picked");
    let status = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(["report", log.to_str().unwrap(), "--agents", "3,24", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let texts = svg_texts(&out.join("force_x.svg"));
    assert!(
        shows(&texts, "agent 3") && shows(&texts, "agent 24"),
        "{texts:?}"
    );
    assert!(!shows(&texts, "agent 17") && !shows(&texts, "agent 0"));
    let bad = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(["report", log.to_str().unwrap(), "--agents", "3,99", "-o"])
        .arg(tmp.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("no agent 99") && err.contains("agents 0–47"),
        "{err}"
    );
}

#[test]
fn desired_points_are_labelled_with_their_time_and_the_zoom_follows_avoidance() {
    let tmp = tempfile::tempdir().unwrap();
    let log = run_world(
        World::load(&worlds_dir().join("paper-obstacles.toml")).unwrap(),
        tmp.path(),
        "obstacles",
        Overrides {
            duration: Some(20.0),
            ..Default::default()
        },
    );
    let files = write_report(&log, &tmp.path().join("r")).unwrap();
    let texts = svg_texts(&files.dir.join("trajectories.svg"));
    assert!(
        shows(&texts, "t = 0 s"),
        "the first instant is labelled: {texts:?}"
    );
    assert!(shows(&texts, "t = 20 s"), "the last instant is labelled");
    let zoom = svg_texts(&files.dir.join("trajectories_obstacles.svg"));
    assert!(
        zoom.iter().any(|t| t.contains("distance + agent radius")),
        "rings are agent-centre loci"
    );
}

#[test]
fn compare_prints_its_table_in_the_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    let world = World::load(&worlds_dir().join("paper-formation.toml")).unwrap();
    let short = |controller| Overrides {
        duration: Some(2.0),
        controller,
    };
    let a = run_world(world.clone(), tmp.path(), "a", short(None));
    let b = run_world(
        world,
        tmp.path(),
        "b",
        short(Some(ControllerKind::Asymptotic)),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(["compare", a.to_str().unwrap(), b.to_str().unwrap(), "-o"])
        .arg(tmp.path().join("cmp"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for want in [
        "final max error [m]",
        "RMS error, last",
        "(a.mcap)",
        "(b.mcap)",
    ] {
        assert!(text.contains(want), "no {want:?} in:\n{text}");
    }
}

/// One agent, another that fails at 2 s, a row of circles along their way
/// (only the first few near it) and one circle moving across it.
fn field_world(dir: &Path) -> PathBuf {
    let mut toml = String::from(
        "name = \"field\"\n[simulation]\ndt = 0.01\nduration = 20.0\nseed = 0\n\
         [missions]\npriority = [\"avoidance\", \"motion\"]\n\
         [missions.avoidance]\nsafe_distance = 1.0\nactivation_distance = 3.0\n\
         [formation]\nvelocity = [2.0, 0.0]\npoints = [[0.0, 0.0], [0.0, 6.0]]\n\
         [agent_defaults]\nradius = 0.5\n\
         [[agents]]\nstart = [0.0, 0.0]\n[[agents]]\nstart = [0.0, 6.0]\nfail_at = 2.0\n\
         [[obstacles]]\nshape = \"circle\"\nat = [30.0, -40.0]\nradius = 1.0\nvelocity = [0.0, 2.0]\n",
    );
    for i in 0..30 {
        let (x, y) = (
            10.0 + 5.0 * i as f64,
            if i < 3 {
                2.5
            } else {
                30.0 + (i % 3) as f64 * 8.0
            },
        );
        toml.push_str(&format!(
            "[[obstacles]]\nshape = \"circle\"\nat = [{x:.1}, {y:.1}]\nradius = 1.0\n"
        ));
    }
    let path = dir.join("field.toml");
    std::fs::write(&path, toml).unwrap();
    let world = World::load(&path).unwrap_or_else(|e| panic!("{e}"));
    run_world(world, dir, "field", Overrides::default())
}

fn svg_points(node: roxmltree::Node) -> Vec<(f64, f64)> {
    node.attribute("points")
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|xy| {
            let (x, y) = xy.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// For each obstacle disc (grey filled polygon) whose activation ring lies
/// inside the plotting area: how many of 12 sectors around it the ring's
/// dashes reach. `ring_over_disc` is (ring radius) / (disc radius).
fn ring_coverage(svg: &Path, ring_over_disc: f64) -> Vec<usize> {
    let text = std::fs::read_to_string(svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let nodes: Vec<_> = doc.descendants().collect();
    // The plotting area: the extent of the mesh lines.
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for n in nodes.iter().filter(|n| n.has_tag_name("line")) {
        let v = |a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap();
        (x0, x1) = (x0.min(v("x1")).min(v("x2")), x1.max(v("x1")).max(v("x2")));
        (y0, y1) = (y0.min(v("y1")).min(v("y2")), y1.max(v("y1")).max(v("y2")));
    }
    let ring_points: Vec<(f64, f64)> = nodes
        .iter()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#8C8C8C"))
        .flat_map(|n| svg_points(*n))
        .collect();
    let mut out = Vec::new();
    for disc in nodes
        .iter()
        .filter(|n| n.has_tag_name("polygon") && n.attribute("fill") == Some("#555555"))
    {
        let pts = svg_points(*disc);
        let c = (
            pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64,
            pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64,
        );
        let r = pts
            .iter()
            .map(|p| (p.0 - c.0).hypot(p.1 - c.1))
            .sum::<f64>()
            / pts.len() as f64;
        let big = r * ring_over_disc;
        if c.0 - big < x0 + 2.0
            || c.0 + big > x1 - 2.0
            || c.1 - big < y0 + 2.0
            || c.1 + big > y1 - 2.0
        {
            continue;
        }
        let mut sectors = [false; 12];
        for p in &ring_points {
            let d = (p.0 - c.0).hypot(p.1 - c.1);
            if (d - big).abs() <= 1.5 {
                let a = (p.1 - c.1).atan2(p.0 - c.0) + std::f64::consts::PI;
                sectors[((a / std::f64::consts::TAU * 12.0) as usize).min(11)] = true;
            }
        }
        out.push(sectors.iter().filter(|&&s| s).count());
    }
    out
}

#[test]
fn every_ring_of_a_field_is_drawn_whole_in_both_trajectory_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let log = field_world(tmp.path());
    let files = write_report(&log, &tmp.path().join("r")).unwrap();
    // Ring radius: disc 1 m + activation 3 m + agent 0.5 m.
    let full = ring_coverage(&files.dir.join("trajectories.svg"), 4.5);
    assert!(
        full.len() >= 30,
        "{} discs with their ring inside",
        full.len()
    );
    assert!(
        full.iter().all(|&s| s >= 11),
        "sectors reached per ring: {full:?}"
    );
    let zoom = ring_coverage(&files.dir.join("trajectories_obstacles.svg"), 4.5);
    assert!(zoom.len() >= 3, "{zoom:?}");
    assert!(
        zoom.iter().all(|&s| s >= 11),
        "sectors reached per ring: {zoom:?}"
    );
}

#[test]
fn moving_obstacles_and_failed_agents_are_drawn_at_the_time_marks() {
    let tmp = tempfile::tempdir().unwrap();
    let log = field_world(tmp.path());
    let files = write_report(&log, &tmp.path().join("r")).unwrap();
    let texts = svg_texts(&files.dir.join("trajectories.svg"));
    // Marks every 5 s: each labels where agent 0 was and, separately, the
    // moving circle's outline at that time (it never rests).
    for t in [0, 5, 10, 15, 20] {
        let label = format!("t = {t} s");
        let n = texts.iter().filter(|x| **x == label).count();
        assert_eq!(n, 2, "{label:?} is drawn {n} times in {texts:?}");
    }
    assert!(shows(&texts, "agent 1 (failed at 2 s)"), "{texts:?}");
    assert!(
        shows(&texts, "failed"),
        "the failure cross is in the legend"
    );
    let errors = svg_texts(&files.dir.join("position_error.svg"));
    assert!(shows(&errors, "agent 1 (failed at 2 s)"), "{errors:?}");
}
