//! Whether the swarm ever beat its warm start (`summary.swarm_improved_steps`), and
//! that the CLI says so when it never did: then the swarm's settings cannot change the
//! postures (issue 15, item 9: `--seed/--particles/--pso-iterations/--patience`
//! changed nothing on lab.png, silently).

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::kinematics::Robot;
use crrt_core::map::GridMap;
use crrt_core::pso::PsoConfig;
use crrt_core::track::{TrackParams, TrackResult, Trajectory, track};
use crrt_suite::{cli, shipped_map};

fn run(traj: &Trajectory, seed: u64, particles: usize, warm_start: bool) -> TrackResult {
    run_with(traj, seed, particles, warm_start, true)
}

fn run_with(
    traj: &Trajectory,
    seed: u64,
    particles: usize,
    warm_start: bool,
    refine: bool,
) -> TrackResult {
    let map = GridMap::new(400, 80, 5.0, [0.0, 0.0], vec![false; 400 * 80]).unwrap();
    let params = TrackParams {
        feed_step: 100.0,
        seed,
        warm_start,
        refine,
        pso: PsoConfig {
            particles,
            iterations: 30,
            ..PsoConfig::default()
        },
        ..TrackParams::default()
    };
    let checker = CollisionChecker::new(&map);
    track(traj, &checker, &Robot::default(), &params, &|_, _| true).unwrap()
}

fn bends(r: &TrackResult) -> Vec<Vec<u64>> {
    r.steps
        .iter()
        .map(|s| s.bend.iter().map(|b| b.to_bits()).collect())
        .collect()
}

#[test]
fn exact_warm_starts_leave_the_swarm_nothing_to_improve() {
    // Straight: the heading guess (all sections straight) is the exact optimum.
    let straight = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1900.0, 200.0)]).unwrap();
    let a = run(&straight, 0, 40, true);
    let b = run(&straight, 9, 12, true);
    assert_eq!(a.summary.swarm_improved_steps, Some(0));
    assert_eq!(b.summary.swarm_improved_steps, Some(0));
    assert_eq!(bends(&a), bends(&b), "postures depend on the swarm");
    // Without a warm start every posture is the swarm's.
    let cold = run(&straight, 0, 40, false);
    assert_eq!(cold.summary.swarm_improved_steps, Some(cold.steps.len()));
    // A wave the heading guess only approximates.
    let wave: Vec<_> = (0..=360)
        .map(|i| {
            let x = 100.0 + 5.0 * i as f64;
            v2(x, 200.0 + 80.0 * (x / 300.0).sin())
        })
        .collect();
    let bent = Trajectory::from_polyline(&wave).unwrap();
    let c = run(&bent, 0, 40, true);
    let improved = c.summary.swarm_improved_steps.unwrap();
    if improved == 0 {
        assert_eq!(bends(&c), bends(&run(&bent, 9, 12, true)));
    }
    // Without the local descent the raw heading guess is beaten, and the swarm's
    // seed then matters.
    let raw = run_with(&bent, 0, 40, true, false);
    assert!(raw.summary.swarm_improved_steps.unwrap() > 0);
    assert_ne!(bends(&raw), bends(&run_with(&bent, 9, 40, true, false)));
    // The count reads back from track.json; files without it read as unknown.
    let back = TrackResult::from_json(&c.to_json()).unwrap();
    assert_eq!(back.summary.swarm_improved_steps, Some(improved));
    let mut old: serde_json::Value = serde_json::from_str(&c.to_json()).unwrap();
    old["summary"]
        .as_object_mut()
        .unwrap()
        .remove("swarm_improved_steps");
    let old = TrackResult::from_json(&old.to_string()).unwrap();
    assert_eq!(old.summary.swarm_improved_steps, None);
}

#[test]
fn cli_says_when_the_swarm_flags_change_nothing_on_lab() {
    let dir = tempfile::tempdir().unwrap();
    let map = shipped_map("lab.png");
    let map = map.to_str().unwrap();
    let run_dir = dir.path().join("run");
    let (code, _, err) = cli(&[
        "run",
        "--map",
        map,
        "--out-dir",
        run_dir.to_str().unwrap(),
        "--no-timings",
    ]);
    assert_eq!(code, 0, "{err}");
    let smooth = run_dir.join("smooth.json");
    let mut outcomes = Vec::new();
    for (name, seed, particles) in [("a.json", "0", "40"), ("b.json", "3", "12")] {
        let out = dir.path().join(name);
        let (code, stdout, err) = cli(&[
            "track",
            "--map",
            map,
            "--smooth",
            smooth.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--seed",
            seed,
            "--particles",
            particles,
            "--no-timings",
        ]);
        assert_eq!(code, 0, "{err}");
        let track: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let improved = track["summary"]["swarm_improved_steps"].as_u64().unwrap();
        let says = stdout.contains("the swarm never improved on the warm start");
        assert_eq!(says, improved == 0, "{stdout}");
        let postures: Vec<serde_json::Value> = track["steps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["bend"].clone())
            .collect();
        outcomes.push((improved, postures));
    }
    // The case: lab.png's warm starts are never beaten, and then the postures
    // are the same whatever the swarm's seed and size.
    assert_eq!((outcomes[0].0, outcomes[1].0), (0, 0));
    assert_eq!(outcomes[0].1, outcomes[1].1);
}
