//! The core pipeline (`crrt_core::pipeline`) and the CLI on top of it: stage limits
//! follow the robot, the smoother's default is `auto` everywhere, `crrt run` is the
//! pipeline's result written out, and a run's folder never mixes two runs.

use crrt_core::map::{GridMap, load_map};
use crrt_core::pipeline::{Hooks, Pipeline, PlanOptions, RobotOptions, RunOptions};
use crrt_core::planner::PlanResult;
use crrt_core::smooth::{SmoothMethod, SmoothResult};
use crrt_core::track::TrackResult;
use crrt_suite::{cli, fillet_arcs_clear, shipped_map};

const FAST: [&str; 6] = [
    "--feed-step",
    "40",
    "--particles",
    "12",
    "--pso-iterations",
    "25",
];

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `crrt run` with `extra` flags into a fresh folder; returns the folder and stdout.
fn run(extra: &[&str]) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut args = vec!["run", "--out-dir", out.to_str().unwrap(), "--no-timings"];
    args.extend(FAST);
    args.extend(extra);
    let (code, stdout, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    (dir, stdout)
}

#[test]
fn run_plans_and_smooths_with_the_tracked_robots_bending_limit() {
    // A 250 mm section bends to θmax over 250 mm: κ ≤ θmax/250 and R_min = 250/θmax.
    let (dir, _) = run(&["--arc-length", "250"]);
    let out = dir.path().join("out");
    let plan = PlanResult::from_json(&read(&out.join("plan.json"))).unwrap();
    let smooth = SmoothResult::from_json(&read(&out.join("smooth.json"))).unwrap();
    let track = TrackResult::from_json(&read(&out.join("track.json"))).unwrap();
    let theta_max = track.robot.max_bend;
    assert_eq!(track.robot.arc_length, 250.0);
    assert!((plan.params.min_turn_radius - 250.0 / theta_max).abs() < 1e-9);
    assert!((smooth.curvature_limit - theta_max / 250.0).abs() < 1e-12);
    // The curve keeps the limit (auto chose a curve within it).
    assert!(smooth.peak_curvature <= smooth.curvature_limit * (1.0 + 1e-9));
}

#[test]
fn the_fillet_radius_follows_min_turn_radius() {
    let (dir, _) = run(&["--min-turn-radius", "200", "--method", "fillet"]);
    let out = dir.path().join("out");
    let plan = PlanResult::from_json(&read(&out.join("plan.json"))).unwrap();
    let smooth = SmoothResult::from_json(&read(&out.join("smooth.json"))).unwrap();
    assert_eq!(plan.params.min_turn_radius, 200.0);
    assert_eq!(smooth.method, SmoothMethod::Fillet);
    assert!(!smooth.arc_radii.is_empty());
    assert!(
        smooth.arc_radii.iter().all(|&r| r == 200.0),
        "{:?}",
        smooth.arc_radii
    );
    assert!((smooth.curvature_limit - 1.0 / 200.0).abs() < 1e-15);
    // The planner's fillet test used the same radius: every arc is clear.
    let map = load_map(&shipped_map("paper.png"), None).unwrap();
    assert!(fillet_arcs_clear(
        &map,
        &plan.path,
        200.0,
        plan.params.radius
    ));
}

#[test]
fn smooth_defaults_to_auto_like_run() {
    let dir = tempfile::tempdir().unwrap();
    let m = shipped_map("paper.png").display().to_string();
    let p = |f: &str| dir.path().join(f).display().to_string();
    let (code, _, err) = cli(&["plan", "--map", &m, "--out", &p("plan.json")]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&[
        "smooth",
        "--map",
        &m,
        "--plan",
        &p("plan.json"),
        "--out",
        &p("default.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&[
        "smooth",
        "--map",
        &m,
        "--plan",
        &p("plan.json"),
        "--out",
        &p("auto.json"),
        "--method",
        "auto",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        read(dir.path().join("default.json").as_path()),
        read(dir.path().join("auto.json").as_path())
    );
    let s = SmoothResult::from_json(&read(&dir.path().join("default.json"))).unwrap();
    assert_ne!(
        s.method,
        SmoothMethod::Auto,
        "the result names the method it used"
    );
}

#[test]
fn run_writes_the_pipelines_documents() {
    let (dir, stdout) = run(&["--seed", "2", "--body"]);
    let out = dir.path().join("out");
    // The built-in map is maps/paper.png with its sidecar.
    let mut map_builtin: GridMap = load_map(&shipped_map("paper.png"), None).unwrap();
    if let Some(source) = map_builtin.source.as_mut() {
        source.file = "built-in paper-like map (maps/paper.png)".into();
    }
    let options = RunOptions {
        plan: PlanOptions {
            seed: Some(2),
            ..PlanOptions::default()
        },
        track: crrt_core::pipeline::TrackOptions {
            feed_step: Some(40.0),
            particles: Some(12),
            pso_iterations: Some(25),
            // `--body`: the options' default, like the CLI's, leaves the bodies out.
            body: true,
            no_timings: true,
            ..Default::default()
        },
        robot: RobotOptions::default(),
        ..RunOptions::default()
    };
    let result = Pipeline::new(&map_builtin, &options)
        .unwrap()
        .run(&Hooks::default())
        .unwrap();
    assert_eq!(
        read(&out.join("plan.json")),
        result.plan.to_json(false, false)
    );
    assert_eq!(
        read(&out.join("smooth.json")),
        result.smooth.unwrap().to_json()
    );
    assert_eq!(
        read(&out.join("track.json")),
        result.track.unwrap().to_json()
    );
    assert!(stdout.contains("plan:") && stdout.contains("track:"));
}

#[test]
fn a_failed_run_leaves_no_stale_members_of_an_earlier_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let mut args = vec!["run", "--out-dir", o];
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.join("track.json").is_file());
    // The same folder, a goal no path reaches in 50 iterations: exit 1, plan.json says
    // why, and the earlier smooth/track files are gone.
    let mut args = vec![
        "run",
        "--out-dir",
        o,
        "--max-iterations",
        "50",
        "--margin",
        "0",
    ];
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 1, "{err}");
    let plan = PlanResult::from_json(&read(&out.join("plan.json"))).unwrap();
    assert!(!plan.success);
    for stale in ["smooth.json", "smooth.png", "track.json", "track.png"] {
        assert!(
            !out.join(stale).exists(),
            "{stale} of the earlier run is still there"
        );
    }
}
