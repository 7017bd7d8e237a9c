//! Whole-body safety (SPEC §6) against an independent oracle: the main job's track is
//! `safe` exactly when a brute-force capsule check of every step's body against every
//! occupied cell and the map border (the feeder part before the trajectory's start
//! excepted) finds it clear, up to the documented contact tolerance; and `crrt run` /
//! `crrt track` exit 1 for an unsafe track unless `--allow-contact`.
//!
//! Soak: `CRRT_SOAK=1` runs the main job on 40 paper-style generated maps and checks
//! the oracle on each.

use crrt_core::geom::{Vec2, v2};
use crrt_core::map::{GridMap, MapGenParams, generate_map};
use crrt_core::pipeline::{Hooks, Pipeline, PlanOptions, RobotOptions, RunOptions, TrackOptions};
use crrt_core::track::{CONTACT_TOLERANCE_MM, TrackResult};
use crrt_suite::{capsule_clear_local, cli, first_touching_capsule, rect_map};

/// The oracle: whether every checked capsule of every step's body clears the cells and
/// the border with radius `r` ([`first_touching_capsule`]: the feeder line left out up
/// to the start).
fn oracle_clear(map: &GridMap, t: &TrackResult, r: f64) -> Result<(), String> {
    match first_touching_capsule(map, t, r) {
        Some((s, k)) => Err(format!("step s = {s}: capsule {k} touches")),
        None => Ok(()),
    }
}

/// Checks the verdict of `t` against the oracle both ways: safe ⇒ clear at
/// `r − tolerance`; unsafe ⇒ not clear at `r − tolerance`.
fn check_verdict(map: &GridMap, t: &TrackResult) {
    let r = t.robot.body_radius;
    let s = &t.summary;
    let clear = oracle_clear(map, t, r - CONTACT_TOLERANCE_MM - 1e-9);
    if s.safe {
        assert!(clear.is_ok(), "safe, but the oracle says {clear:?}");
        assert!(s.max_penetration_mm <= CONTACT_TOLERANCE_MM);
        assert!(t.safety_message().is_none());
    } else {
        assert!(
            clear.is_err(),
            "unsafe, but the oracle finds the body clear"
        );
        assert!(s.max_penetration_mm > CONTACT_TOLERANCE_MM);
        let m = t.safety_message().expect("a message");
        assert!(m.contains("steps") && m.contains("deepest"), "{m}");
        // ... and where on the map the body reached deepest.
        assert!(
            m.contains(", at body point (") && m.contains("mm from the base"),
            "{m}"
        );
    }
    // Exactly clear (no contact at all) agrees with the collision count.
    assert_eq!(oracle_clear(map, t, r).is_ok(), s.colliding_steps == 0);
    check_contacts(map, t);
}

/// Asserts that `t` is safe within the 2.51 % path-error bound, with the verdict the
/// oracle's ([`check_verdict`]).
fn check_good(map: &GridMap, t: &TrackResult) {
    check_verdict(map, t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(t.summary.max_e_path_pct <= 2.51);
}

/// Asserts that one of `run`'s notes contains `needle`.
fn assert_note(run: &crrt_core::safety::SafeRun, needle: &str) {
    assert!(
        run.notes.iter().any(|n| n.contains(needle)),
        "{needle:?} in none of {:?}",
        run.notes
    );
}

/// Each colliding step, and only those, names where it reaches deepest: one of its
/// body points (at its own d_k) off the feeder part (an end of a checked capsule
/// at or beyond the start),
/// with an obstacle or the border within the clearance left there plus half a
/// body-point spacing (the deepest place lies on a capsule that ends there).
fn check_contacts(map: &GridMap, t: &TrackResult) {
    let (r, spacing) = (t.robot.body_radius, t.robot.spacing);
    let layout = t.robot.body_layout().unwrap();
    let d = layout.d();
    let length = t.robot.length();
    for step in &t.steps {
        assert_eq!(step.contact.is_some(), step.collision, "s = {}", step.s);
        let Some(c) = step.contact else { continue };
        let j = d
            .iter()
            .position(|&dk| dk == c.along_mm)
            .unwrap_or_else(|| panic!("s = {}: {} mm is no body point's d_k", step.s, c.along_mm));
        assert_eq!(step.body.as_ref().expect("body points")[j], c.point);
        assert!(
            step.s - length + c.along_mm >= -1e-9,
            "s = {}: the contact {} mm along the body lies on the feeder part",
            step.s,
            c.along_mm
        );
        let p = v2(c.point[0], c.point[1]);
        let reach = r - step.penetration_mm + 0.5 * spacing + 1e-6;
        assert!(
            reach <= 0.0 || !capsule_clear_local(map, p, p, reach),
            "s = {}: nothing within {reach} mm of the contact {p:?}",
            step.s
        );
    }
}

fn options(start: [f64; 2], goal: [f64; 2], radius: f64, seed: u64) -> RunOptions {
    RunOptions {
        plan: PlanOptions {
            start: Some(start),
            goal: Some(goal),
            radius: Some(radius),
            seed: Some(seed),
            ..Default::default()
        },
        track: TrackOptions {
            // The oracle reads the bodies, which the options leave out by default.
            body: true,
            no_timings: true,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn run_job(map: &GridMap, options: &RunOptions) -> TrackResult {
    let run = Pipeline::new(map, options)
        .unwrap()
        .run(&Hooks::default())
        .unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    run.track.unwrap()
}

#[test]
fn a_start_two_mm_beyond_the_radius_from_two_walls_is_tracked_safely() {
    // `crrt gen-map --seed 1031 --obstacles 15 --radius 10 --start 12,12 --goal
    // 988,988`, then `crrt run --radius 10 --sections 3 --arc-length 300 --seed 31`:
    // the robot comes in along its feeder line, whose last body piece before the start
    // passes within the 10 mm radius of the left wall. That piece is in the insertion
    // channel; from the start on the body keeps clear.
    let map = map_1000(1031, 15, Some(v2(12.0, 12.0)), Some(v2(988.0, 988.0)));
    let mut opts = options([12.0, 12.0], [988.0, 988.0], 10.0, 31);
    opts.robot = RobotOptions {
        sections: Some(3),
        arc_length: Some(300.0),
        ..Default::default()
    };
    let t = run_job(&map, &opts);
    check_verdict(&map, &t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(t.summary.max_e_path_pct <= 2.51);
}

#[test]
fn cluttered_hand_made_map_is_tracked_safely() {
    // Start near the lower-left corner, goal 10 mm from the right border; three blocks
    // to pass between.
    let map = rect_map(
        900,
        500,
        &[
            [200, 260, 0, 170],
            [420, 480, 300, 500],
            [600, 700, 120, 220],
        ],
    );
    for (radius, seed) in [(10.0, 0), (6.0, 3)] {
        let t = run_job(&map, &options([20.0, 30.0], [890.0, 420.0], radius, seed));
        check_verdict(&map, &t);
        assert!(t.summary.safe, "{:?}", t.safety_message());
        assert!(
            t.summary.max_e_path_pct <= 2.51,
            "{}",
            t.summary.max_e_path_pct
        );
    }
}

#[test]
fn smaller_robot_on_a_generated_map_with_corner_endpoints() {
    let g = generate_map(&MapGenParams {
        width: 600,
        height: 600,
        obstacles: Some(8),
        start: Some(v2(20.0, 20.0)),
        goal: Some(v2(590.0, 590.0)),
        radius: 8.0,
        seed: 4,
        ..Default::default()
    })
    .unwrap();
    let mut o = options([20.0, 20.0], [590.0, 590.0], 8.0, 1);
    o.robot = RobotOptions {
        sections: Some(3),
        arc_length: Some(200.0),
        ..Default::default()
    };
    let t = run_job(&g.map, &o);
    assert_eq!(t.robot.sections, 3);
    check_verdict(&g.map, &t);
}

#[test]
fn the_verdict_matches_the_oracle_on_a_touching_track() {
    // The trajectory is smoothed for a 5 mm body past a block 8 mm below the path;
    // tracked with a 15 mm body it touches, and the verdict must say so.
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).display().to_string();
    let map = rect_map(800, 300, &[[380, 420, 0, 142]]);
    let pgm = p("m.pgm");
    save_pgm(&map, &pgm);
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &pgm,
        "--start",
        "20,150",
        "--goal",
        "780,150",
        "--radius",
        "5",
        "--out",
        &p("plan.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&[
        "smooth",
        "--map",
        &pgm,
        "--plan",
        &p("plan.json"),
        "--out",
        &p("smooth.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    let track_args = |extra: &[&str]| {
        let mut a: Vec<String> = [
            "track",
            "--map",
            &pgm,
            "--smooth",
            &p("smooth.json"),
            "--radius",
            "15",
            "--no-timings",
            "--no-repair",
            "--body",
            "--out",
            &p("track.json"),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let args = track_args(&[]);
    let (code, _, err) = cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 1, "an unsafe track exits 1: {err}");
    assert!(err.contains("unsafe") && err.contains("deepest"), "{err}");
    let text = std::fs::read_to_string(p("track.json")).unwrap();
    let t: TrackResult = serde_json::from_str(&text).unwrap();
    assert!(!t.summary.safe && text.contains("\"safe\": false"));
    check_verdict(&map, &t);
    let args = track_args(&["--allow-contact"]);
    let (code, out, err) = cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("--allow-contact"), "{out}");
    // The picture rings every touching step's deepest point (dark red, 140/0/0), none
    // for the 5 mm body the curve was smoothed for, which tracks it safely.
    let (touching_png, clear_png) = (p("touching.png"), p("clear.png"));
    let (touching_gif, clear_gif) = (p("touching.gif"), p("clear.gif"));
    let args = track_args(&[
        "--allow-contact",
        "--png",
        &touching_png,
        "--gif",
        &touching_gif,
    ]);
    let (code, _, err) = cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let mut args = track_args(&["--png", &clear_png, "--gif", &clear_gif]);
    let r = args.iter().position(|a| a == "--radius").unwrap();
    args[r + 1] = "5".to_string();
    let (code, _, err) = cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "the 5 mm body is safe: {err}");
    let rings = |f: &str| {
        let img = image::open(f).unwrap().to_rgb8();
        img.pixels().filter(|px| px.0 == [140, 0, 0]).count()
    };
    assert!(rings(&touching_png) > 0);
    assert_eq!(rings(&clear_png), 0);
    // Each GIF frame has a caption strip (34 px) with the verdict, red where the track
    // is not safe, and the step shown ("touching" in red on a touching step).
    let captions = |f: &str| -> Vec<(usize, usize)> {
        use image::AnimationDecoder;
        let file = std::io::BufReader::new(std::fs::File::open(f).unwrap());
        let frames = image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        frames
            .iter()
            .map(|fr| {
                let img = fr.buffer();
                let count = |rgb: [u8; 3]| {
                    (0..34)
                        .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
                        .filter(|&(x, y)| img.get_pixel(x, y).0[..3] == rgb)
                        .count()
                };
                (count([200, 20, 20]), count([20, 20, 25]))
            })
            .collect()
    };
    let (bad, good) = (captions(&touching_gif), captions(&clear_gif));
    assert!(bad.len() >= 2 && good.len() >= 2);
    assert!(bad.iter().all(|&(red, ink)| red > 0 && ink > 0), "{bad:?}");
    assert!(
        good.iter().all(|&(red, ink)| red == 0 && ink > 0),
        "{good:?}"
    );
}

#[test]
fn run_exit_code_follows_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out").display().to_string();
    let pgm = dir.path().join("m.pgm").display().to_string();
    save_pgm(&rect_map(900, 500, &[[300, 360, 0, 330]]), &pgm);
    let (code, out, err) = cli(&[
        "run",
        "--map",
        &pgm,
        "--start",
        "20,30",
        "--goal",
        "890,30",
        "--radius",
        "10",
        "--out-dir",
        &out_dir,
        "--no-timings",
        "--body",
    ]);
    let text = std::fs::read_to_string(dir.path().join("out/track.json")).unwrap();
    let t: TrackResult = serde_json::from_str(&text).unwrap();
    if t.summary.safe {
        assert_eq!(code, 0, "{err}");
    } else {
        assert_eq!(code, 1, "{out}");
        assert!(err.contains("unsafe"), "{err}");
    }
    check_verdict(&rect_map(900, 500, &[[300, 360, 0, 330]]), &t);
}

fn save_pgm(map: &GridMap, path: &str) {
    let (w, h) = (map.width(), map.height());
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            bytes.push(if map.is_occupied(col, row) { 0 } else { 255 });
        }
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn soak_generated_paper_style_maps() {
    if std::env::var("CRRT_SOAK").is_err() {
        return;
    }
    let mut safe = 0;
    for seed in 0..40u64 {
        let g = generate_map(&MapGenParams {
            obstacles: Some(15 + (seed as usize * 7) % 26),
            start: Some(v2(20.0, 20.0)),
            goal: Some(v2(990.0, 990.0)),
            radius: 10.0,
            seed,
            ..Default::default()
        })
        .unwrap();
        let t = run_job(&g.map, &options([20.0, 20.0], [990.0, 990.0], 10.0, seed));
        check_verdict(&g.map, &t);
        safe += usize::from(t.summary.safe);
    }
    eprintln!("soak: {safe} of 40 maps safe");
}

/// The main job on `crrt bench safety`'s map of seed `seed` with `obstacles`
/// obstacles, run as the bench runs it (planner and swarm seeded from the map seed).
fn bench_run(seed: u64, obstacles: usize) -> (GridMap, crrt_core::safety::SafeRun) {
    bench_run_with(seed, obstacles, &crrt_core::safety::SafetyParams::default())
}

/// [`bench_run`] with the safety parameters `safety`.
fn bench_run_with(
    seed: u64,
    obstacles: usize,
    safety: &crrt_core::safety::SafetyParams,
) -> (GridMap, crrt_core::safety::SafeRun) {
    use crrt_core::collision::CollisionChecker;
    let map = bench_job_map(seed, obstacles);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, seed);
    let run = run_safe(&job, safety);
    (map, run)
}

/// `plan_smooth_track` of `job` with `safety`, without progress, stages or cancelling.
fn run_safe(
    job: &crrt_core::safety::Job<'_>,
    safety: &crrt_core::safety::SafetyParams,
) -> crrt_core::safety::SafeRun {
    crrt_core::safety::plan_smooth_track(job, safety, &|_| {}, &|_, _| true, &|| false).unwrap()
}

/// Asserts that `run`'s kept track is the tracker's own on its smoothed curve with
/// `params` (what `crrt track` on the run's smooth.json gives).
fn check_reproduced(
    run: &crrt_core::safety::SafeRun,
    checker: &crrt_core::collision::CollisionChecker,
    params: &crrt_core::track::TrackParams,
) {
    use crrt_core::track::{Trajectory, track};
    let t = run.track.as_ref().unwrap();
    let traj = Trajectory::from_smooth_result(run.smooth.as_ref().unwrap()).unwrap();
    let again = track(&traj, checker, &t.robot, params, &|_, _| true).unwrap();
    assert_eq!(&again, t);
}

/// The job `crrt bench safety` runs on `map` (its map of seed `seed`): start (20, 20),
/// goal (990, 990), 10 mm body, planner and swarm seeded with `seed`, bodies kept.
fn bench_job<'a>(
    map: &'a GridMap,
    checker: &'a crrt_core::collision::CollisionChecker,
    seed: u64,
) -> crrt_core::safety::Job<'a> {
    use crrt_core::kinematics::Robot;
    use crrt_core::planner::PlannerParams;
    use crrt_core::smooth::{SmoothMethod, SmoothParams};
    use crrt_core::track::TrackParams;
    crrt_core::safety::Job {
        map,
        checker,
        start: v2(20.0, 20.0),
        goal: v2(990.0, 990.0),
        planner: PlannerParams {
            radius: 10.0,
            seed,
            ..PlannerParams::default()
        },
        smooth: SmoothParams {
            method: SmoothMethod::Auto,
            radius: 10.0,
            ..SmoothParams::default()
        },
        robot: Robot {
            body_radius: 10.0,
            ..Robot::default()
        },
        track: TrackParams {
            include_body: true,
            timings: false,
            seed,
            ..TrackParams::default()
        },
    }
}

#[test]
fn a_touching_round_is_pushed_again_where_the_body_touched_and_becomes_safe() {
    // `crrt bench safety --seed 301`'s map 14 (map seed 315, 34 obstacles), run as the
    // bench runs it: the first round's track touches, its path is pushed again where
    // the body touched, twice (the rounds before any raise of the field, which would
    // plan with more than the 10 mm margin, or the open lattice's), and the third round
    // is safe. (Map seeds 18 and 210, this test's earlier scenes, are safe in their
    // first round since the repair asks each body point only for what its target has.)
    let (map, run) = bench_run(315, 34);
    assert_eq!((run.rounds, run.chosen), (3, 2), "{:?}", run.notes);
    assert_eq!(run.extra_clearance_mm, 10.0);
    assert_ne!(run.plan.stats.solver, "open-lattice");
    assert_eq!(run.plan.params.min_turn_radius, 143.2394487827058);
    assert_eq!(run.plan.params.start_heading, None);
    assert!(run.pushed_mm > 0.0);
    let t = run.track.unwrap();
    check_verdict(&map, &t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(t.summary.max_e_path_pct <= 2.51);
}

#[test]
fn the_later_passes_run_where_some_round_touches_at_few_steps_though_the_kept_one_touches_at_many()
{
    // `crrt bench safety --seed 5201`'s first map (30 obstacles): every round of the
    // turning radii touches with the body's axis reaching an obstacle (the full 10 mm
    // radius deep), and the kept one, the first of those equally deep, touches at 69 of
    // its 147 steps, over the 40 % beyond which the later passes are not tried. Another
    // round touches at fewer, so they are: the longer ramp's pass makes the map safe.
    use crrt_core::safety::SafetyParams;
    let radii_only = SafetyParams {
        start_headings: vec![],
        long_ramp: None,
        shape: false,
        ..SafetyParams::default()
    };
    let (map, first) = bench_run_with(5201, 30, &radii_only);
    let t = first.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert_eq!(t.summary.max_penetration_mm, 10.0);
    assert_eq!((t.summary.colliding_steps, t.summary.steps), (69, 147));
    let (map, run) = bench_run(5201, 30);
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert_note(&run, "ramped up over 500 mm");
}

/// The job `crrt bench safety` runs on its map of seed `seed` with `obstacles`
/// obstacles (start (20, 20), goal (990, 990), 10 mm body, bodies kept).
fn bench_job_map(seed: u64, obstacles: usize) -> GridMap {
    map_1000(
        seed,
        obstacles,
        Some(v2(20.0, 20.0)),
        Some(v2(990.0, 990.0)),
    )
}

/// A generated 1000 × 1000 map of 1 mm cells for the 10 mm body, as `crrt gen-map`
/// draws it (start and goal None: the generator's own).
fn map_1000(seed: u64, obstacles: usize, start: Option<Vec2>, goal: Option<Vec2>) -> GridMap {
    generate_map(&MapGenParams {
        width: 1000,
        height: 1000,
        resolution: 1.0,
        obstacles: Some(obstacles),
        start,
        goal,
        radius: 10.0,
        min_turn_radius: None,
        seed,
    })
    .unwrap()
    .map
}

#[test]
fn a_larger_turning_radius_is_kept_where_r_min_rounds_touch() {
    // `crrt bench safety --seed 101`'s map 2 (map seed 103, 31 obstacles): every round
    // with R_min = L/θmax touches; the first round with twice R_min is safe.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::safety::SafetyParams;
    use crrt_core::track::{Trajectory, screen, track};
    let seed = 103;
    let map = bench_job_map(seed, 31);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, seed);
    let r_min = job.planner.min_turn_radius;
    let run_with = |safety: SafetyParams| run_safe(&job, &safety);
    // R_min alone (and no other start headings, no rounds around the contacts, no
    // pass with a longer margin ramp, no curve shaping):
    // touching, and the verdict says so.
    let alone = run_with(SafetyParams {
        shape: false,
        turn_radii: vec![1.0],
        start_headings: vec![],
        around_contacts: false,
        long_ramp: None,
        ..SafetyParams::default()
    });
    let t = alone.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert!(!t.summary.safe);
    assert_eq!(alone.plan.params.min_turn_radius, r_min);

    // The default schedule: R_min's rounds, then 2 R_min's, whose first is kept.
    let run = run_with(SafetyParams::default());
    assert_eq!(
        run.plan.params.min_turn_radius,
        2.0 * r_min,
        "{:?}",
        run.notes
    );
    assert_eq!(run.chosen + 1, run.rounds, "{:?}", run.notes);
    assert!(run.rounds > alone.rounds);
    let note = format!(
        "turns of radius {} mm (2 x the {r_min} mm asked)",
        2.0 * r_min
    );
    assert_note(&run, &note);
    let smooth = run.smooth.as_ref().unwrap();
    assert_eq!(smooth.curvature_limit, job.smooth.curvature_limit / 2.0);
    assert!(smooth.max_curvature <= smooth.curvature_limit * (1.0 + 1e-9));
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);

    // The kept track is the full tracker's on the kept curve (the screen only chose
    // it), and the screen's verdict on that curve agreed.
    let traj = Trajectory::from_smooth_result(smooth).unwrap();
    let full = track(&traj, &checker, &t.robot, &job.track, &|_, _| true).unwrap();
    assert_eq!(full.steps, t.steps);
    assert_eq!(full.summary, t.summary);
    let screened = screen(&traj, &checker, &t.robot, &job.track, &|_, _| true).unwrap();
    check_verdict(&map, &screened);
    assert_eq!(screened.summary.safe, t.summary.safe);
}

#[test]
fn turning_radius_factors_below_one_or_none_are_refused() {
    use crrt_core::safety::SafetyParams;
    for bad in [vec![], vec![1.0, 0.5], vec![f64::NAN], vec![1.0; 9]] {
        let e = SafetyParams {
            turn_radii: bad.clone(),
            ..SafetyParams::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`turn_radii`"), "{bad:?}: {e}");
    }
    assert_eq!(
        SafetyParams::default().turn_radii,
        [1.0, 2.0, 1.5, 3.0, 2.25, 2.5]
    );
}

#[test]
fn a_touching_round_is_followed_by_the_open_lattice_whose_track_is_kept_safe() {
    // `crrt bench safety --seed 101`'s map 19 (map seed 120, 15 obstacles): the first
    // round's track touches (without the open lattice's round the run ended unsafe, 26
    // touching steps; BENCHMARKS.md, "A path through open space"); the open lattice's
    // path, pushed, smoothed and tracked as the second round, is safe and kept.
    let (map, run) = bench_run(120, 15);
    assert_eq!((run.rounds, run.chosen), (2, 1), "{:?}", run.notes);
    assert_eq!(run.plan.stats.solver, "open-lattice");
    let t = run.track.unwrap();
    check_verdict(&map, &t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(t.summary.max_e_path_pct <= 2.51);
    // Without it (`open_lattice: false`, `crrt bench safety --no-open-lattice`) no
    // round at the first four turning radii is safe here, and no kept plan is the
    // lattice's (2.25 × R_min, tried after them, is safe without the lattice too; the
    // later passes are off here to keep to the lattice's part).
    let off = crrt_core::safety::SafetyParams {
        shape: false,
        open_lattice: false,
        turn_radii: vec![1.0, 2.0, 1.5, 3.0],
        around_contacts: false,
        low_tip_weight: None,
        long_ramp: None,
        ..Default::default()
    };
    let (map, run) = bench_run_with(120, 15, &off);
    assert_ne!(run.plan.stats.solver, "open-lattice");
    let t = run.track.unwrap();
    check_verdict(&map, &t);
    assert!(!t.summary.safe, "{:?}", run.notes);
}

#[test]
fn the_turning_radii_run_two_at_a_time_with_the_sequential_result_for_any_thread_count() {
    // Map seed 103 (see above): R_min's rounds touch and the first round at 2 R_min —
    // the second radius, run on a thread of its own — is kept. The whole result must
    // not depend on the rayon pool the job runs in (the crate's own test compares the
    // radii run two at a time with the radii run in turn).
    let in_pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| bench_run(103, 31).1)
    };
    let (one, two) = (in_pool(1), in_pool(2));
    let tracked = |r: &crrt_core::safety::SafeRun| r.track.as_ref().unwrap().to_json();
    assert_eq!(tracked(&one), tracked(&two));
    assert_eq!(
        one.plan.to_json(false, false),
        two.plan.to_json(false, false)
    );
    assert_eq!((one.rounds, one.chosen), (two.rounds, two.chosen));
    assert_eq!(one.notes, two.notes);
    assert!(one.track.as_ref().unwrap().summary.safe, "{:?}", one.notes);
    assert!(
        one.notes.iter().any(|n| n.contains("(2 x the")),
        "{:?}",
        one.notes
    );
}

#[test]
fn other_start_headings_are_tried_after_every_turning_radius_and_kept_where_safe() {
    // `crrt bench safety --seed 3101`'s map 1 (map seed 3102, 15 obstacles): every
    // round at every turning radius touches (38 steps at best); a round starting 0.3 rad
    // from the first round's heading, at 1.5 × R_min, is safe and kept.
    use crrt_core::safety::SafetyParams;
    // (The last passes, a longer margin ramp and a lower tip weight, and the curve
    // shaping are off: the second would make this map safe too.)
    let none = SafetyParams {
        shape: false,
        start_headings: vec![],
        low_tip_weight: None,
        long_ramp: None,
        ..SafetyParams::default()
    };
    let (map, without) = bench_run_with(3102, 15, &none);
    let t = without.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert!(!t.summary.safe, "{:?}", without.notes);
    assert_eq!(without.plan.params.start_heading, None);
    // The first round alone: its curve's start heading is the one turned.
    let first_only = SafetyParams {
        turn_radii: vec![1.0],
        rounds: 0,
        open_lattice: false,
        ..none.clone()
    };
    let (_, first) = bench_run_with(3102, 15, &first_only);
    assert_eq!(first.rounds, 1, "{:?}", first.notes);
    let h0 = first.smooth.as_ref().unwrap().samples[0][3];

    let (map, run) = bench_run(3102, 15);
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert!(run.rounds > without.rounds);
    assert!(run.chosen >= without.rounds, "{:?}", run.notes);
    // The kept round planned with a start heading of its own (its first edge respects
    // it), one of the turns of the first round's curve's heading, at 1.5 × R_min; a
    // note says so.
    let h = run
        .plan
        .params
        .start_heading
        .expect("a start heading of its own");
    let turned = SafetyParams::default()
        .start_headings
        .iter()
        .any(|d| (h - (h0 + d)).abs() < 1e-9);
    assert!(turned, "{h} is no turn of {h0}");
    assert_eq!(run.plan.params.min_turn_radius, 1.5 * 143.2394487827058f64);
    assert_note(&run, "plans with start heading");

    // A start heading the job fixes is kept: no rounds at other headings.
    use crrt_core::collision::CollisionChecker;
    let checker = CollisionChecker::new(&map);
    let mut job = bench_job(&map, &checker, 12);
    job.planner.start_heading = Some(h0);
    let fixed = run_safe(&job, &SafetyParams::default());
    let fixed_none = run_safe(&job, &none);
    assert_eq!(fixed.rounds, fixed_none.rounds);
    assert_eq!(fixed.plan.params.start_heading, Some(h0));
}

#[test]
fn a_turning_radius_round_whose_full_track_is_good_is_kept_without_other_headings() {
    // `crrt bench safety --seed 101`'s map 10 (map seed 111, 38 obstacles): no round's
    // screen is good, but the kept round's full track is safe within the bound, so no
    // start heading is tried (when the start-heading rounds were ranked with the rest
    // by their screens, a touching one displaced it).
    use crrt_core::safety::SafetyParams;
    let (map, run) = bench_run(111, 38);
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert_eq!(run.plan.params.start_heading, None);
    let none = SafetyParams {
        start_headings: vec![],
        ..SafetyParams::default()
    };
    let (_, without) = bench_run_with(111, 38, &none);
    assert_eq!((run.rounds, run.chosen), (without.rounds, without.chosen));
}

#[test]
fn start_heading_turns_out_of_range_are_refused() {
    use crrt_core::safety::SafetyParams;
    for bad in [vec![f64::NAN], vec![4.0], vec![0.1; 9]] {
        let e = SafetyParams {
            start_headings: bad.clone(),
            ..SafetyParams::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`start_headings`"), "{bad:?}: {e}");
    }
    for bad in [0.5, f64::NAN, f64::INFINITY] {
        let e = SafetyParams {
            start_heading_turn: bad,
            ..SafetyParams::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`start_heading_turn`"), "{bad}: {e}");
    }
}

#[test]
fn every_halving_of_the_margin_is_tried_before_the_bare_radius() {
    // `crrt bench safety --seed 301`'s map 11 (map seed 312, 34 obstacles): no path
    // keeps 10 mm or 5 mm beyond the body, one keeps 2.5 mm. With one round after the
    // first (the default), the halvings used to run out of rounds after 5 mm and the
    // run fell back to the bare radius saying that no path keeps any margin.
    let (map, run) = bench_run(312, 34);
    assert_eq!(run.extra_clearance_mm, 2.5, "{:?}", run.notes);
    assert_eq!(run.margin_mm, 2.5, "{:?}", run.notes);
    assert_note(&run, "trying 2.5 mm");
    assert!(
        !run.notes
            .iter()
            .any(|n| n.contains("no path keeps any margin")),
        "{:?}",
        run.notes
    );
    let t = run.track.unwrap();
    check_verdict(&map, &t);
}

#[test]
fn a_bare_radius_track_touching_along_most_of_the_curve_skips_the_curve_shaping() {
    // `crrt bench safety --seed 13401`'s map 9 (map seed 13409, 26 obstacles): no path
    // keeps even 1.25 mm beyond the body, so the bare radius plans its one round, whose
    // track touches at 127 of its 164 steps. As after the turning radii's rounds, the
    // curve shaping is not tried on a track touching at more than 40 % of its steps;
    // the exhaustive effort (no such limit) tries it, and it does not save the map.
    use crrt_core::safety::SafetyParams;
    let (map, run) = bench_run(13409, 26);
    assert_note(&run, "no path keeps any margin");
    assert_eq!(run.margin_mm, 0.0);
    assert_note(&run, "the curve shaping was not tried");
    let t = run.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert!(!t.summary.safe);
    assert!(t.summary.colliding_steps as f64 > 0.4 * t.summary.steps as f64);
    let every = SafetyParams {
        later_passes_max_touching: 1.0,
        ..SafetyParams::default()
    };
    let (_, tried) = bench_run_with(13409, 26, &every);
    assert!(
        !tried.notes.iter().any(|n| n.contains("was not tried")),
        "{:?}",
        tried.notes
    );
    assert!(!tried.track.unwrap().summary.safe);
}

#[test]
fn a_graze_in_the_last_steps_is_repaired_with_the_tip_on_a_goal_that_only_just_keeps_the_radius() {
    // `crrt bench safety --seed 301`'s map 12 (map seed 313, 37 obstacles): the goal
    // (990, 990) keeps exactly the 10 mm radius from the border, and in the last two
    // steps the body grazed an obstacle 0.03 mm deep mid-body. The repair asked every
    // point for the radius plus its safety, the tip too, which it can only have off the
    // goal, so it left both steps touching and the run unsafe; it now asks each point
    // for no more than its target has.
    let (map, run) = bench_run(313, 37);
    let t = run.track.unwrap();
    check_verdict(&map, &t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(t.summary.max_e_path_pct <= 2.51);
    // The tip still ends on the goal, within a millimetre.
    let last = t.steps.last().unwrap();
    assert!(last.e_tip < 1.0, "{}", last.e_tip);
}

#[test]
fn a_run_whose_every_round_touches_plans_again_around_the_contacts_and_keeps_a_safe_route() {
    // `crrt bench safety --seed 1 --run-seed-offset 1000`'s map 19 (map seed 20, 27
    // obstacles, run seed 1020) with the rounds at R_min alone and no start headings:
    // every round takes the diagonal through the middle and touches (23 steps at best,
    // the body's axis reaching an obstacle). With the map blocked at those contacts the
    // rounds find a route that is safe. (With the default turning radii a round at 2 ×
    // R_min is safe already, since the body's part on the feeder line is left out up to
    // the start itself.)
    use crrt_core::collision::CollisionChecker;
    use crrt_core::safety::SafetyParams;
    let map = bench_job_map(20, 27);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, 1020);
    let run_with = |safety: &SafetyParams| run_safe(&job, safety);
    // (The last passes, a longer margin ramp and a lower tip weight, are off: the
    // second would make this map safe too, in another way.)
    let off = SafetyParams {
        turn_radii: vec![1.0],
        start_headings: vec![],
        shape: false,
        around_contacts: false,
        low_tip_weight: None,
        long_ramp: None,
        ..SafetyParams::default()
    };
    let without = run_with(&off);
    let t0 = without.track.as_ref().unwrap();
    check_verdict(&map, t0);
    assert!(!t0.summary.safe, "{:?}", without.notes);

    // (Off by default.)
    let run = run_with(&SafetyParams {
        around_contacts: true,
        low_tip_weight: Some(crrt_core::safety::LOW_TIP_WEIGHT),
        ..off.clone()
    });
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert!(run.rounds > without.rounds && run.chosen >= without.rounds);
    assert_note(&run, "on the map blocked at the contacts of the best track");
    // The blocked map's rounds are screened only; the one full track is the real map's.
    assert!(
        !run.notes.iter().any(|n| n.contains("tracked in full),")),
        "{:?}",
        run.notes
    );
    // Another route, not the first one nudged: the kept path is longer by a tenth.
    let length = |r: &crrt_core::safety::SafeRun| r.smooth.as_ref().unwrap().length;
    assert!(
        length(&run) > 1.08 * length(&without),
        "{} {}",
        length(&run),
        length(&without)
    );
    // The kept curve is clear on the real map, and its track is the tracker's own
    // there (what `crrt track` on the run's smooth.json gives).
    assert!(run.smooth.as_ref().unwrap().collision_free);
    check_reproduced(&run, &checker, &job.track);
}

#[test]
fn a_run_left_touching_plans_again_with_a_lower_tip_weight_and_keeps_a_safe_track() {
    // `crrt bench safety --seed 701`'s map 15 (map seed 716, 39 obstacles, run seed
    // 716): with the tip weight lambda = 1 every round touches, the routes around the
    // contacts included (one step at best, 3.0 mm deep near (925, 825)). With lambda =
    // 0.2 a round at 1.5 R_min screens and tracks safe: the body gives up some tip
    // error for clearance, within the path-error bound.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::safety::{LOW_TIP_WEIGHT, SafetyParams};
    let map = bench_job_map(716, 39);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, 716);
    assert_eq!(job.track.lambda, 1.0);
    let run_with = |safety: &SafetyParams| run_safe(&job, safety);
    let off = SafetyParams {
        shape: false,
        around_contacts: true,
        low_tip_weight: None,
        long_ramp: None,
        ..SafetyParams::default()
    };
    let without = run_with(&off);
    let t0 = without.track.as_ref().unwrap();
    check_verdict(&map, t0);
    assert!(!t0.summary.safe, "{:?}", without.notes);
    assert_eq!(t0.params.lambda, 1.0);

    // (The pass with a longer margin ramp, before this one, is off: it makes this map
    // safe too, with lambda = 1.)
    // (Off by default; with the default passes the longer ramp saves this map too.)
    let run = run_with(&SafetyParams {
        long_ramp: None,
        around_contacts: true,
        low_tip_weight: Some(LOW_TIP_WEIGHT),
        ..SafetyParams::default()
    });
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert_eq!(t.params.lambda, LOW_TIP_WEIGHT);
    assert!(run.rounds > without.rounds && run.chosen >= without.rounds);
    assert_note(&run, "more with lambda = 0.2");
    // The kept track is the tracker's own with that weight (`crrt track --lambda 0.2`
    // on the run's smooth.json gives it).
    let mut params = job.track.clone();
    params.lambda = LOW_TIP_WEIGHT;
    check_reproduced(&run, &checker, &params);
}

#[test]
fn a_run_left_touching_near_the_goal_plans_again_with_a_longer_margin_ramp() {
    // `crrt bench safety --seed 801`'s map 3 (map seed 804, 35 obstacles): every round
    // of the passes before it touches near the goal (6 steps at best, 3.9 mm deep at
    // the tip's s = 1300-1360 mm). With the margin ramped up over 500 mm from the
    // endpoints instead of 40 mm a round is safe within the path-error bound.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::safety::{LONG_RAMP_MM, SafetyParams};
    let map = bench_job_map(804, 35);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, 804);
    let run_with = |safety: &SafetyParams| run_safe(&job, safety);
    let off = SafetyParams {
        shape: false,
        long_ramp: None,
        ..SafetyParams::default()
    };
    let without = run_with(&off);
    let t0 = without.track.as_ref().unwrap();
    check_verdict(&map, t0);
    assert!(!t0.summary.safe, "{:?}", without.notes);

    let run = run_with(&SafetyParams::default());
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert_eq!(t.params.lambda, 1.0);
    let ramped = format!("more with it ramped up over {LONG_RAMP_MM} mm");
    assert_note(&run, &ramped);
    // The kept track is the tracker's own (`crrt track` on the run's smooth.json gives
    // it).
    check_reproduced(&run, &checker, &job.track);
}

#[test]
fn a_safe_track_beyond_the_path_error_bound_is_kept_with_a_note() {
    // `crrt gen-map --seed 5 --obstacles 30 --radius 10` then `crrt run --radius 10
    // --seed 5` without the longer margin ramp's pass and with start headings turned
    // by ±0.1 rad too (the default before the eighteenth session): no round keeps the
    // body clear within 2.51 % of the robot length; the kept track is safe beyond it,
    // and the run says so (without the ±0.1 rad turns the kept track is not that one).
    // (With the longer ramp, the default, a round is safe within the bound.)
    use crrt_core::collision::CollisionChecker;
    use crrt_core::safety::SafetyParams;
    let map = map_1000(5, 30, None, None);
    let (start, goal) = (map.start.unwrap(), map.goal.unwrap());
    assert_eq!((start, goal), (v2(30.0, 30.0), v2(970.0, 970.0)));
    let checker = CollisionChecker::new(&map);
    let mut job = bench_job(&map, &checker, 5);
    (job.start, job.goal) = (start, goal);
    let within = run_safe(&job, &SafetyParams::default());
    let t = within.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert!(
        t.summary.safe && t.summary.max_e_path_pct <= 2.51,
        "{:?}",
        t.summary
    );
    let off = SafetyParams {
        shape: false,
        long_ramp: None,
        start_headings: vec![0.3, -0.3, 0.1, -0.1],
        ..SafetyParams::default()
    };
    let run = run_safe(&job, &off);
    let t = run.track.as_ref().unwrap();
    check_verdict(&map, t);
    assert!(
        t.summary.safe && t.summary.max_e_path_pct > 2.51,
        "{:?}",
        t.summary
    );
    let note = format!(
        "the kept track is safe with {:.2} %",
        t.summary.max_e_path_pct
    );
    assert_note(&run, &note);
}

#[test]
fn a_run_left_touching_by_every_pass_reshapes_its_curve_and_keeps_a_safe_track() {
    // `crrt bench safety --seed 1401`'s map 8 (map seed 1409, 21 obstacles): every round
    // and pass before the last step leaves the body touching (six steps, 6.3 mm deep,
    // the base section beside the box at about (80-200, 330-400) as the curve turns
    // off the left wall). Reshaping the kept curve with the tracker in the loop gives a
    // B-spline whose track is safe within the bound.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::pipeline::Stage;
    use crrt_core::safety::{SHAPE_CONTROL_POINTS, SafetyParams, plan_smooth_track};
    use crrt_core::smooth::SmoothMethod;
    let map = bench_job_map(1409, 21);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, 1409);
    let without = run_safe(
        &job,
        &SafetyParams {
            shape: false,
            ..SafetyParams::default()
        },
    );
    let t0 = without.track.as_ref().unwrap();
    check_verdict(&map, t0);
    assert!(!t0.summary.safe, "{:?}", without.notes);
    assert_eq!(
        without.smooth.as_ref().unwrap().method,
        SmoothMethod::Fillet
    );

    // (The stages the caller's thread reports: the shaping once, then the full track
    // of its curve last.)
    let stages = std::sync::Mutex::new(Vec::new());
    let on_stage = |s: Stage| stages.lock().unwrap().push(s);
    let run = plan_smooth_track(
        &job,
        &SafetyParams::default(),
        &on_stage,
        &|_, _| true,
        &|| false,
    )
    .unwrap();
    let stages = stages.into_inner().unwrap();
    assert_eq!(stages.iter().filter(|&&s| s == Stage::Shape).count(), 1);
    assert_eq!(stages.last(), Some(&Stage::Track));
    // The names Python's `stage` callback receives.
    let names: std::collections::BTreeSet<&str> = stages.iter().map(|s| s.name()).collect();
    assert_eq!(names, ["plan", "shape", "smooth", "track"].into());
    let t = run.track.as_ref().unwrap();
    check_good(&map, t);
    assert_note(&run, "the kept curve reshaped with the tracker in the loop");
    // The plan and the rounds are those of the run without the step; the curve is a
    // clamped cubic spline from the start to the goal within the curvature limit,
    // clear of the map for the body radius (within 0.005 mm, at the start 10 mm from
    // both walls) at every sample.
    assert_eq!(run.plan.path, without.plan.path);
    assert_eq!((run.rounds, run.chosen), (without.rounds, without.chosen));
    let smooth = run.smooth.as_ref().unwrap();
    assert_eq!((smooth.method, smooth.degree), (SmoothMethod::Bspline, 3));
    assert_eq!(smooth.control_points.len(), SHAPE_CONTROL_POINTS);
    assert_eq!(smooth.control_points[0], [20.0, 20.0]);
    assert_eq!(
        smooth.control_points[SHAPE_CONTROL_POINTS - 1],
        [990.0, 990.0]
    );
    assert!(smooth.collision_free && smooth.exceeds_limit.is_empty());
    assert!(smooth.max_curvature <= job.smooth.curvature_limit);
    for s in &smooth.samples {
        let p = v2(s[1], s[2]);
        assert!(checker.clearance(p, 10.0) >= 10.0 - 0.005, "{s:?}");
    }
    assert!(
        smooth
            .samples
            .iter()
            .all(|s| s[4].abs() <= smooth.max_curvature)
    );
    // The kept track is the tracker's own (`crrt track` on the run's smooth.json).
    check_reproduced(&run, &checker, &job.track);
}

#[test]
fn the_quick_effort_stops_after_the_turning_radii_and_says_so() {
    // Map seed 1409 (see above): no round at the turning radii keeps the body clear, so
    // the quick effort returns the touching track with a note pointing at the full
    // effort (whose curve shaping makes it safe). Map seed 315 (see above): a round at
    // R_min is safe, so the quick effort's run is the full effort's.
    use crrt_core::safety::Effort;
    let run = |seed: u64, obstacles: usize, effort: Option<Effort>| {
        let map = bench_job_map(seed, obstacles);
        let options = RunOptions {
            effort,
            ..options([20.0, 20.0], [990.0, 990.0], 10.0, seed)
        };
        let run = Pipeline::new(&map, &options)
            .unwrap()
            .run(&Hooks::default())
            .unwrap();
        check_verdict(&map, run.track.as_ref().unwrap());
        run
    };
    let quick = run(1409, 21, Some(Effort::Quick));
    let t = quick.track.as_ref().unwrap();
    assert!(!t.summary.safe, "{:?}", quick.notes);
    assert!(
        quick.notes.iter().any(|n| n.starts_with("effort quick:")
            && n.contains("the full effort (the default) may find a safe track")),
        "{:?}",
        quick.notes
    );
    let (quick, full) = (run(315, 34, Some(Effort::Quick)), run(315, 34, None));
    assert!(full.track.as_ref().unwrap().summary.safe);
    // (The plan's times differ from run to run.)
    assert_eq!(quick.plan.path, full.plan.path);
    assert_eq!((&quick.smooth, &quick.track), (&full.smooth, &full.track));
    assert_eq!(quick.notes, full.notes);
}

#[test]
fn a_touching_step_is_cleared_by_the_descent_from_its_clear_neighbours_posture() {
    // `crrt bench safety --seed 6101`'s map 6 (map seed 6107, 28 obstacles): the kept
    // round's curve (a fillet of 322.3 mm, 2.25 × R_min, through these nodes), tracked
    // as the bench tracks it. At s = 1320 and 1330 mm the cheapest postures (E_path
    // about 4 mm) reach 1.7 mm into the clearance by the wall at x = 0; the
    // obstacle-aware swarm's best is elsewhere and far off the path. The repair descent
    // from the posture of the clear step before (E_path about 20 mm) reaches a clear
    // one within the bound, and the track is safe.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::smooth::{SmoothMethod, SmoothParams, smooth_path};
    use crrt_core::track::{Trajectory, track};
    let seed = 6107;
    let map = bench_job_map(seed, 28);
    let checker = CollisionChecker::new(&map);
    let job = bench_job(&map, &checker, seed);
    let nodes = [
        [20.0, 20.0],
        [15.098813269880747, 190.79601119707698],
        [17.098813269880743, 222.85813014464915],
        [24.901186730119285, 268.45015253880314],
        [74.58266720031249, 406.47759202920133],
        [142.3162637600316, 525.8661750108274],
        [180.01559295343063, 570.5233054841719],
        [283.17313776255344, 656.2863470934309],
        [461.8165547401186, 769.274777649089],
        [703.8061444961959, 839.9603205829744],
        [928.4655785309186, 964.1521276732256],
        [990.0, 990.0],
    ]
    .map(|[x, y]| v2(x, y));
    let params = SmoothParams {
        method: SmoothMethod::Fillet,
        radius: 10.0,
        min_turn_radius: 322.28875976108804,
        ..SmoothParams::default()
    };
    let (_, smooth) = smooth_path(&nodes, &checker, &params).unwrap();
    assert!(smooth.collision_free);
    let traj = Trajectory::from_smooth_result(&smooth).unwrap();
    let t = track(&traj, &checker, &job.robot, &job.track, &|_, _| true).unwrap();
    check_verdict(&map, &t);
    assert!(t.summary.safe, "{:?}", t.safety_message());
    assert!(
        t.summary.max_e_path_pct <= 2.51,
        "{}",
        t.summary.max_e_path_pct
    );
    // The steps that touched keep postures far from the cheapest ones.
    for s in [1320.0, 1330.0] {
        let step = t.steps.iter().find(|st| st.s == s).unwrap();
        assert!(step.e_path > 10.0, "s = {s}: E_path {}", step.e_path);
    }
}

/// `Pipeline::run` on the generated map of a user-style sweep case
/// (`scripts/user_sweep.py`), given as the case's `crrt gen-map` and `crrt run` flags
/// (`--radius`, `--sections`, `--arc-length`, `--seed`): the track (checked against the
/// oracle) and the notes.
fn sweep_case(gen_flags: &str, run_flags: &str) -> (TrackResult, Vec<String>) {
    use std::collections::HashMap;
    fn flags(args: &str) -> HashMap<&str, &str> {
        let words: Vec<&str> = args.split_whitespace().collect();
        words.chunks(2).map(|w| (w[0], w[1])).collect()
    }
    let point = |v: &str| {
        let (x, y) = v.split_once(',').unwrap();
        v2(x.parse().unwrap(), y.parse().unwrap())
    };
    let (g, r) = (flags(gen_flags), flags(run_flags));
    let num = |f: &HashMap<&str, &str>, k: &str| -> f64 { f[k].parse().unwrap() };
    let map = MapGenParams {
        width: num(&g, "--width") as usize,
        height: num(&g, "--height") as usize,
        resolution: num(&g, "--resolution"),
        obstacles: g.get("--obstacles").map(|v| v.parse().unwrap()),
        start: Some(point(g["--start"])),
        goal: Some(point(g["--goal"])),
        radius: num(&g, "--radius"),
        min_turn_radius: None,
        seed: num(&g, "--seed") as u64,
    };
    let grid = generate_map(&map).unwrap().map;
    let (s, e) = (map.start.unwrap(), map.goal.unwrap());
    let mut opts = options(
        [s.x, s.y],
        [e.x, e.y],
        num(&r, "--radius"),
        num(&r, "--seed") as u64,
    );
    opts.robot = RobotOptions {
        sections: Some(num(&r, "--sections") as usize),
        arc_length: Some(num(&r, "--arc-length")),
        ..Default::default()
    };
    let run = Pipeline::new(&grid, &opts)
        .unwrap()
        .run(&Hooks::default())
        .unwrap();
    let t = run.track.unwrap();
    check_verdict(&grid, &t);
    // The endpoint note, for front ends' warnings, is the one among the notes.
    let noted: Vec<&String> = run
        .notes
        .iter()
        .filter(|n| n.contains("the deepest contact is"))
        .collect();
    assert_eq!(noted, run.endpoint_note.iter().collect::<Vec<_>>());
    (t, run.notes)
}

/// The unsafe track of a sweep case ([`sweep_case`]) whose deepest contact lies by the
/// start `start`: that contact's distance from the start, its target's arc length on
/// the curve, and the run's endpoint note.
fn noted_start(gen_flags: &str, run_flags: &str, start: Vec2) -> (f64, f64, String) {
    let (t, notes) = sweep_case(gen_flags, run_flags);
    assert!(!t.summary.safe);
    let step = &t.steps[t.deepest_step().unwrap()];
    let c = step.contact.unwrap();
    let d = (v2(c.point[0], c.point[1]) - start).norm();
    assert!(
        d < 2.0 * t.robot.body_radius + crrt_core::safety::ENDPOINT_NEAR_MM,
        "{d}"
    );
    let note = notes
        .iter()
        .find(|n| n.contains("the deepest contact is"))
        .unwrap_or_else(|| panic!("no endpoint note in {notes:?}"));
    assert!(
        note.contains(&format!("{d:.1} mm from the start")),
        "{note}"
    );
    (
        d,
        step.s - t.summary.robot_length_mm + c.along_mm,
        note.clone(),
    )
}

#[test]
fn an_unsafe_track_touching_by_a_tight_start_says_the_start_has_no_room() {
    // `scripts/user_sweep.py --seed 3`, case 41 (its `crrt gen-map` and `crrt run`
    // flags): the start is 2 mm beyond the radius from two walls; the body point at the
    // start sits about 9 mm from it, by the border.
    let (_, _, note) = noted_start(
        "--seed 3041 --width 800 --height 600 --resolution 0.5 --radius 3 --start 5,5 --goal 395,295 --obstacles 30",
        "--radius 3 --sections 5 --arc-length 200 --seed 41",
        v2(5.0, 5.0),
    );
    assert!(
        note.contains("only 2.0 mm beyond the 3 mm body radius"),
        "{note}"
    );
}

#[test]
fn a_start_with_less_room_than_the_body_leaves_the_curve_by_is_named_too() {
    // `scripts/user_sweep.py --seed 5`, case 43 (its `crrt gen-map` and `crrt run`
    // flags). The start keeps 10 mm beyond the radius (more than the 5 mm below which
    // the note always speaks), but the body point targeting the start sits 20 mm from
    // it, outside the map: the section straddling the start.
    let (d, target_s, note) = noted_start(
        "--seed 5043 --width 1500 --height 1000 --resolution 0.5 --radius 8 --start 18,18 --goal 732,482 --obstacles 50",
        "--radius 8 --sections 5 --arc-length 200 --seed 43",
        v2(18.0, 18.0),
    );
    // Its target on the curve is the start itself, so its deviation is its distance.
    assert!(target_s.abs() < 1e-6, "{target_s}");
    assert!(d > 10.0 + crrt_core::safety::TIGHT_ENDPOINT_MM, "{d}");
    assert!(
        note.contains("only 10.0 mm beyond the 8 mm body radius")
            && note.contains(&format!("the body is {d:.1} mm off the curve there")),
        "{note}"
    );
}

#[test]
fn a_contact_whose_target_is_the_start_names_the_start_however_far_the_body_strays() {
    // `scripts/user_sweep.py --seed 8`, case 45: a 2 x 400 mm robot, 8 mm body, the
    // start 2 mm beyond the radius from two walls. The deepest contact is the body
    // point targeting the start itself, 38.7 mm from it outside the map: farther from
    // the start than two radii plus 20 mm, but its target is the start, so the note
    // names the start.
    let (t, notes) = sweep_case(
        "--seed 8045 --width 1000 --height 800 --resolution 0.5 --radius 8 --start 10,10 --goal 490.0,390.0 --obstacles 15",
        "--radius 8 --sections 2 --arc-length 400 --seed 45",
    );
    assert!(!t.summary.safe);
    let step = &t.steps[t.deepest_step().unwrap()];
    let c = step.contact.unwrap();
    let d = (v2(c.point[0], c.point[1]) - v2(10.0, 10.0)).norm();
    assert!(d > 2.0 * 8.0 + crrt_core::safety::ENDPOINT_NEAR_MM, "{d}");
    assert!(step.target_s(t.summary.robot_length_mm, c.along_mm).abs() < 1e-6);
    let note = notes
        .iter()
        .find(|n| n.contains("the deepest contact is"))
        .unwrap_or_else(|| panic!("no endpoint note in {notes:?}"));
    assert!(
        note.contains(&format!("{d:.1} mm from the start"))
            && note.contains("only 2.0 mm beyond the 8 mm body radius"),
        "{note}"
    );
}

#[test]
fn an_unsafe_track_touching_far_from_a_tight_start_does_not_blame_it() {
    // `scripts/user_sweep.py --seed 3`, case 52: the start is 2 mm beyond the radius
    // from two walls too, but a 2 × 400 mm robot touches along the curve, far from it.
    let (t, notes) = sweep_case(
        "--seed 3052 --width 600 --height 800 --resolution 1.0 --radius 5 --start 7,7 --goal 593,793 --obstacles 15",
        "--radius 5 --sections 2 --arc-length 400 --seed 52",
    );
    assert!(!t.summary.safe);
    let c = t.steps[t.deepest_step().unwrap()].contact.unwrap();
    assert!((v2(c.point[0], c.point[1]) - v2(7.0, 7.0)).norm() > 100.0);
    assert!(
        !notes.iter().any(|n| n.contains("the deepest contact is")),
        "{notes:?}"
    );
}

#[test]
fn crrt_run_and_crrt_track_name_a_tight_start() {
    // The sweep case above through the CLI: `crrt run` notes it, and `crrt track` of
    // its smooth.json prints the same note before it exits 1.
    let dir = tempfile::tempdir().unwrap();
    let at = |f: &str| dir.path().join(f).display().to_string();
    let (map, out_dir) = (at("map.png"), at("out"));
    let (code, _, err) = cli(&[
        "gen-map",
        "--seed",
        "3041",
        "--width",
        "800",
        "--height",
        "600",
        "--resolution",
        "0.5",
        "--radius",
        "3",
        "--start",
        "5,5",
        "--goal",
        "395,295",
        "--obstacles",
        "30",
        "--out",
        &map,
    ]);
    assert_eq!(code, 0, "{err}");
    let robot = [
        "--radius",
        "3",
        "--sections",
        "5",
        "--arc-length",
        "200",
        "--seed",
        "41",
    ];
    let mut run = vec!["run", "--map", &map, "--out-dir", &out_dir];
    run.extend(robot);
    let (code, out, err) = cli(&run);
    assert_eq!(code, 1, "{err}");
    let note = |out: &str| {
        out.lines()
            .find(|l| l.starts_with("note: whole-body safety: the deepest contact is"))
            .map(str::to_owned)
    };
    let noted = note(&out).unwrap_or_else(|| panic!("no endpoint note in {out}"));
    assert!(noted.contains("from the start"), "{noted}");
    let (smooth, track_json) = (format!("{out_dir}/smooth.json"), at("track.json"));
    let mut track = vec![
        "track",
        "--map",
        &map,
        "--smooth",
        &smooth,
        "--out",
        &track_json,
    ];
    track.extend(robot);
    let (code, out, err) = cli(&track);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("unsafe:"), "{err}");
    assert_eq!(note(&out), Some(noted));
}

#[test]
fn a_start_mid_map_gets_a_curve_whose_line_behind_the_start_misses_the_islands() {
    // A cluttered map with the start in the middle (`crrt gen-map --seed 7018 …`,
    // `crrt run --radius 10 --seed 18`): the first rounds' curves start toward the goal
    // and the straight behind the start, where the body is fed in, crosses obstacles
    // inside the map. The feeder pass plans curves that start along directions with a
    // clear line behind the start, and keeps a safe one.
    let (t, notes) = sweep_case(
        "--seed 7018 --width 1000 --height 1000 --resolution 1.0 --radius 10 --start 500,450 --goal 980,980 --obstacles 30",
        "--radius 10 --sections 4 --arc-length 300 --seed 18",
    );
    assert!(t.summary.safe, "{:?}", t.summary);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("touched on the feeder line") && n.contains("one of them kept")),
        "{notes:?}"
    );
    // The kept curve's first direction: the first step's base lies on the line behind
    // the start, which keeps the radius from every island.
    let map = generate_map(&MapGenParams {
        width: 1000,
        height: 1000,
        resolution: 1.0,
        obstacles: Some(30),
        start: Some(v2(500.0, 450.0)),
        goal: Some(v2(980.0, 980.0)),
        radius: 10.0,
        min_turn_radius: None,
        seed: 7018,
    })
    .unwrap()
    .map;
    let checker = crrt_core::collision::CollisionChecker::new(&map);
    let base = t.steps[0].base;
    let r = t.robot.body_radius;
    assert!(
        checker.island_clearance(v2(base[0], base[1]), v2(500.0, 450.0), r) >= r,
        "{base:?}"
    );
    assert!(t.steps.iter().all(|s| !s.collision));
}

#[test]
fn crrt_run_writes_the_feeder_pass_plan_from_the_users_start() {
    // The map above through the CLI: plan.json's start and first node are the start
    // asked for (the lead-in's end is the second node), and the run exits 0.
    let dir = tempfile::tempdir().unwrap();
    let at = |f: &str| dir.path().join(f).display().to_string();
    let (map, out) = (at("map.png"), at("out"));
    let (code, _, err) = cli(&[
        "gen-map",
        "--seed",
        "7018",
        "--obstacles",
        "30",
        "--radius",
        "10",
        "--start",
        "500,450",
        "--goal",
        "980,980",
        "--out",
        &map,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, stdout, err) = cli(&[
        "run",
        "--map",
        &map,
        "--radius",
        "10",
        "--seed",
        "18",
        "--out-dir",
        &out,
    ]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(stdout.contains("touched on the feeder line"), "{stdout}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/plan.json")).unwrap())
            .unwrap();
    assert_eq!(plan["start"], serde_json::json!([500.0, 450.0]));
    assert_eq!(plan["path"][0], serde_json::json!([500.0, 450.0]));
    let h = plan["params"]["start_heading"].as_f64().unwrap();
    let (a, b) = (&plan["path"][0], &plan["path"][1]);
    let dir_ab = (b[1].as_f64().unwrap() - a[1].as_f64().unwrap())
        .atan2(b[0].as_f64().unwrap() - a[0].as_f64().unwrap());
    assert!((dir_ab - h).abs() < 1e-9, "{dir_ab} vs {h}");
    // The stats count the lead-in too.
    let nodes = plan["path"].as_array().unwrap().len();
    assert_eq!(plan["stats"]["path_nodes"], nodes);
    let raw: Vec<(f64, f64)> = plan["raw_path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    let raw_length: f64 = raw
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
        .sum();
    let stat = plan["stats"]["raw_path_length_mm"].as_f64().unwrap();
    assert!((stat - raw_length).abs() < 1e-6, "{stat} vs {raw_length}");
}
