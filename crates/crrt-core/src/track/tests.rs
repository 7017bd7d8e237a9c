//! Tests of the tracking loop (trajectory tests live in `trajectory.rs`).

use super::tracker::{checked_part, stations};
use super::*;
use crate::collision::CollisionChecker;
use crate::error::CrrtError;
use crate::geom::{Vec2, v2};
use crate::kinematics::{Pose2, Robot, wrap_angle};
use crate::map::GridMap;
use crate::pso::PsoConfig;

/// Exact samples every `ds` mm of a curve made of pieces `(length, curvature)` (lines
/// and circular arcs) from `start`.
fn piecewise(start: Pose2, pieces: &[(f64, f64)], ds: f64) -> Vec<[f64; 5]> {
    let mut out = vec![[
        0.0,
        start.x,
        start.y,
        wrap_angle(start.heading),
        pieces[0].1,
    ]];
    let (mut pose, mut s0) = (start, 0.0);
    for &(len, kappa) in pieces {
        let n = (len / ds - 1e-9).ceil() as usize;
        for i in 1..=n {
            let u = (i as f64 * ds).min(len);
            let p = crate::kinematics::planar_arc_point(pose, len, kappa * len, u);
            let h = pose.heading + kappa * u;
            out.push([s0 + u, p.x, p.y, wrap_angle(h), kappa]);
        }
        pose = crate::kinematics::planar_arc_end(pose, len, kappa * len);
        s0 += len;
    }
    out
}

/// Samples of the body of `robot` with bends `betas` from `base` (s = d_k, exact
/// headings): a trajectory the robot fits exactly once fully inserted.
fn body_samples(robot: &Robot, base: Pose2, betas: &[f64]) -> Vec<[f64; 5]> {
    let layout = robot.body_layout().unwrap();
    let points = layout.planar(base, betas).unwrap();
    let sec = robot.section_length();
    layout
        .d()
        .iter()
        .zip(&points)
        .map(|(&d, p)| {
            let j = ((d / sec).floor() as usize).min(robot.sections - 1);
            let before: f64 = betas[..j].iter().sum();
            let local = d - j as f64 * sec - robot.connector_length;
            let (h, k) = if local <= 0.0 {
                (base.heading + before, 0.0)
            } else {
                let kappa = betas[j] / robot.arc_length;
                (base.heading + before + kappa * local, kappa)
            };
            [d, p.x, p.y, wrap_angle(h), k]
        })
        .collect()
}

fn free_map(width_mm: usize, height_mm: usize) -> GridMap {
    let (w, h) = (width_mm / 5, height_mm / 5);
    GridMap::new(w, h, 5.0, [0.0, 0.0], vec![false; w * h]).unwrap()
}

/// A map of 5 mm cells with the given obstacle rectangles (world mm, multiples of 5).
fn map_with(width_mm: usize, height_mm: usize, blocks: &[[usize; 4]]) -> GridMap {
    let mut map = free_map(width_mm, height_mm);
    let rows = height_mm / 5;
    for &[x0, y0, x1, y1] in blocks {
        for c in x0 / 5..x1 / 5 {
            for r in y0 / 5..y1 / 5 {
                map.set_occupied(c, rows - 1 - r, true);
            }
        }
    }
    map
}

fn fast(feed_step: f64) -> TrackParams {
    TrackParams {
        feed_step,
        pso: PsoConfig {
            particles: 20,
            iterations: 40,
            ..PsoConfig::default()
        },
        timings: false,
        ..TrackParams::default()
    }
}

fn run(traj: &Trajectory, map: &GridMap, robot: &Robot, params: &TrackParams) -> TrackResult {
    track(traj, &CollisionChecker::new(map), robot, params, &|_, _| {
        true
    })
    .unwrap()
}

const BENDS: [f64; 4] = [0.9, -1.4, 0.5, 2.0];

/// `bends` with bend j moved by `by(j)`: postures near a guess, for the tests that
/// compare two ways of evaluating one.
fn moved_bends(bends: &[f64], by: impl Fn(usize) -> f64) -> Vec<f64> {
    bends.iter().enumerate().map(|(j, b)| b + by(j)).collect()
}

fn reachable() -> (Robot, Trajectory) {
    let robot = Robot::default();
    let samples = body_samples(&robot, Pose2::new(1500.0, 300.0, 0.4), &BENDS);
    (robot, Trajectory::from_samples(&samples).unwrap())
}

#[test]
fn an_exactly_reachable_trajectory_is_tracked_to_zero_error_at_the_end() {
    let (robot, traj) = reachable();
    let map = free_map(3000, 2000);
    let r = run(&traj, &map, &robot, &fast(30.0));
    let last = r.steps.last().unwrap();
    assert_eq!(last.s, traj.end());
    assert_eq!(last.s, robot.length());
    assert!(
        last.e_path < 1e-6 && last.e_tip < 1e-6,
        "{} {}",
        last.e_path,
        last.e_tip
    );
    for (b, want) in last.bend.iter().zip(BENDS) {
        assert!((b - want).abs() < 1e-6, "{:?}", last.bend);
    }
    // Along the way the robot straddles the feeder line and curves it cannot fit with
    // constant curvature (sections spanning bends of 0.9, −1.4 and 2 rad): the errors
    // are those of the best postures (a 400 × 2000 swarm started from ours finds no
    // better one at the worst steps), below the paper's experimental 2.5–3.9 % of ℓ.
    assert!(r.summary.max_e_path_mm < 28.7, "{:?}", r.summary);
    assert!(r.summary.max_e_tip_mm < 0.6, "{:?}", r.summary);
    // Regression: the warm-start chain stayed in a worse basin (F = 40.0 mm at s = 870,
    // with the previous step's bends as the swarm's best start); the locally fitted
    // heading guess reaches the big swarm's 13.933 mm.
    let s870 = r.steps.iter().find(|s| s.s == 870.0).unwrap();
    assert!(s870.cost < 13.934, "{}", s870.cost);
    assert_eq!(r.summary.colliding_steps, 0);
}

#[test]
fn a_straight_line_gives_straight_bends_and_no_error() {
    let robot = Robot::default();
    let traj = Trajectory::from_polyline(&[v2(100.0, 100.0), v2(700.0, 500.0)]).unwrap();
    let r = run(&traj, &free_map(1000, 1000), &robot, &fast(50.0));
    assert_eq!(r.steps.len(), 1 + (traj.length() / 50.0).ceil() as usize);
    for step in &r.steps {
        assert!(step.bend.iter().all(|b| b.abs() < 1e-9), "{:?}", step.bend);
        assert!(step.e_path < 1e-9 && step.e_tip < 1e-9);
        for l in step.tendon_lengths.iter().flatten() {
            assert!((l - robot.arc_length).abs() < 1e-6);
        }
    }
    let last = r.steps.last().unwrap();
    assert_eq!(last.s, traj.end());
    assert!((v2(last.tip[0], last.tip[1]) - v2(700.0, 500.0)).norm() < 1e-9);
}

#[test]
fn a_curved_trajectory_is_followed_to_its_end() {
    let robot = Robot::default();
    let samples = piecewise(
        Pose2::new(200.0, 200.0, 0.0),
        &[
            (200.0, 0.0),
            (300.0, 1.0 / 250.0),
            (150.0, 0.0),
            (350.0, -1.0 / 180.0),
        ],
        5.0,
    );
    let traj = Trajectory::from_samples(&samples).unwrap();
    let r = run(&traj, &free_map(1500, 1500), &robot, &fast(25.0));
    let last = r.steps.last().unwrap();
    assert_eq!(last.s, 1000.0);
    let (end, _) = traj.eval(1000.0);
    assert!((v2(last.tip[0], last.tip[1]) - end).norm() == last.e_tip);
    assert!(last.e_tip < 1.0, "{}", last.e_tip);
    assert!(r.summary.max_e_path_pct < 1.5, "{:?}", r.summary);
    assert!(r.summary.max_e_tip_mm < 1.0, "{:?}", r.summary);
    for step in &r.steps {
        let body = step.body.as_ref().unwrap();
        assert_eq!(body.len(), 253);
        assert_eq!(body[252], step.tip);
        assert_eq!(&body[0][..], &step.base[..2]);
        assert!(step.bend.iter().all(|b| b.abs() <= robot.max_bend));
        assert_eq!(step.tendon_lengths, robot.planar_tendon_lengths(&step.bend));
        for ((b, t), p) in step.bend.iter().zip(&step.theta).zip(&step.phi) {
            assert_eq!(*t, b.abs());
            assert_eq!(*p, if *b < 0.0 { std::f64::consts::PI } else { 0.0 });
        }
    }
}

#[test]
fn the_warm_start_and_refinement_never_do_worse_than_the_heading_guess() {
    // Costs are monotone through the pipeline: every step's cost is at most that of
    // the trajectory's heading-change guess (it is one of the swarm's particles).
    let robot = Robot::default();
    let samples = piecewise(
        Pose2::new(0.0, 0.0, 0.0),
        &[(100.0, 0.0), (200.0, 1.0 / 150.0), (200.0, -1.0 / 300.0)],
        5.0,
    );
    let traj = Trajectory::from_samples(&samples).unwrap();
    let params = fast(50.0);
    let layout = robot.body_layout().unwrap();
    let r = track(
        &traj,
        &CollisionChecker::new(&free_map(10, 10)),
        &robot,
        &params,
        &|_, _| true,
    )
    .unwrap();
    for step in &r.steps {
        let problem = super::cost::StepProblem::new(&layout, &traj, step.s, 1260.0, 1.0);
        let guess = problem.cost(&problem.heading_guess(&traj, &robot));
        assert!(
            step.cost <= guess,
            "s = {}: {} > {guess}",
            step.s,
            step.cost
        );
        assert_eq!(step.cost, step.e_path + step.e_tip);
    }
}

/// A straight trajectory along y = 200 from x = 100 to 1900 (s = x − 100), tracking
/// parameters with 50 mm steps, no bodies and no repair, and a 2000 × 400 map with a
/// block 5 mm from the backbone, inside the 15 mm body radius: the tip's disc reaches
/// x = 1000 at s = 885, and the body stays across it from then on.
fn straight_past_a_block() -> (Trajectory, TrackParams, GridMap) {
    let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1900.0, 200.0)]).unwrap();
    let params = TrackParams {
        include_body: false,
        repair: false,
        ..fast(50.0)
    };
    (traj, params, map_with(2000, 400, &[[1000, 205, 1010, 215]]))
}

#[test]
fn obstacles_near_the_body_set_the_collision_flag() {
    let robot = Robot::default();
    let (traj, params, near) = straight_past_a_block();
    let r = run(&traj, &near, &robot, &params);
    for step in &r.steps {
        assert_eq!(step.collision, step.s >= 885.0, "s = {}", step.s);
        assert!(step.body.is_none());
    }
    assert_eq!(r.summary.colliding_steps, 19); // s = 900, 950, …, 1800
    // 20 mm from the backbone: clear.
    let clear = map_with(2000, 400, &[[1000, 220, 1010, 230]]);
    assert_eq!(
        run(&traj, &clear, &robot, &params).summary.colliding_steps,
        0
    );
}

#[test]
fn the_feeder_line_keeps_clear_of_islands_and_passes_walls_at_the_border() {
    let robot = Robot::default();
    // The trajectory starts at x = 1400; its feeder line runs back through x = 900
    // and leaves the map at x = 140 − 1260 < 0 for the first steps.
    let traj = Trajectory::from_polyline(&[v2(1400.0, 200.0), v2(1900.0, 200.0)]).unwrap();
    let params = TrackParams {
        repair: false,
        ..fast(100.0)
    };
    let checked = TrackParams {
        check_feeder: true,
        ..params.clone()
    };
    // A wall across the map at x = 900 (it reaches the border): the port the robot is
    // fed in through, checked only on request.
    let wall = map_with(2000, 400, &[[900, 0, 910, 400]]);
    assert_eq!(
        run(&traj, &wall, &robot, &params).summary.colliding_steps,
        0
    );
    let r = run(&traj, &wall, &robot, &checked);
    assert_eq!(r.summary.colliding_steps, r.steps.len());
    // An island on the feeder line (a block clear of the border): no robot fed in
    // through the start can lie across it, so every step touches, there.
    let island = map_with(2000, 400, &[[900, 195, 910, 205]]);
    let r = run(&traj, &island, &robot, &params);
    assert_eq!(r.summary.colliding_steps, r.steps.len());
    assert!(!r.summary.safe);
    for st in &r.steps {
        let c = st.contact.expect("a touching step names its contact");
        assert!((880.0..=930.0).contains(&c.point[0]), "{c:?}");
        assert!(
            st.s - robot.length() + c.along_mm < traj.start(),
            "{c:?} is on the feeder"
        );
        assert!(
            (st.penetration_mm - robot.body_radius).abs() < 1e-6,
            "{}",
            st.penetration_mm
        );
    }
    // The island moved off the line by more than the radius: clear again.
    let aside = map_with(2000, 400, &[[900, 240, 910, 250]]);
    assert_eq!(
        run(&traj, &aside, &robot, &params).summary.colliding_steps,
        0
    );
    // Without the obstacle the feeder still leaves nothing to flag here (x ≥ 140).
    let r = run(&traj, &free_map(2000, 400), &robot, &checked);
    assert_eq!(r.summary.colliding_steps, 0);
}

#[test]
fn a_start_by_a_wall_counts_only_the_body_past_the_start() {
    // A straight trajectory from 12 mm off two walls toward the far corner: the body
    // comes in along its feeder line, whose last 5 mm before the start pass within the
    // 10 mm radius of the left wall (at x = 12 − 5·cos h). That part is in the
    // insertion channel; the body from the start on keeps 2 mm.
    let robot = Robot {
        body_radius: 10.0,
        ..Robot::default()
    };
    let (start, end) = (v2(12.0, 12.0), v2(1500.0, 1000.0));
    let traj = Trajectory::from_polyline(&[start, end]).unwrap();
    let map = GridMap::new(1600, 1100, 1.0, [0.0, 0.0], vec![false; 1600 * 1100]).unwrap();
    let behind = start - (end - start).normalize() * 5.0;
    assert!(behind.x < 10.0 && behind.y < 10.0 + 5.0, "{behind:?}");
    for feed_step in [10.0, 7.0] {
        // 10 mm: a body point targets the start exactly at every step while the
        // start lies along the body; 7 mm: a capsule straddles the start.
        let params = TrackParams {
            repair: false,
            ..fast(feed_step)
        };
        let r = run(&traj, &map, &robot, &params);
        assert_eq!(
            r.summary.colliding_steps, 0,
            "feed {feed_step}: {:?}",
            r.summary
        );
        assert!(r.summary.safe);
        // Checking the feeder line too flags every step until the base is in the map.
        let checked = TrackParams {
            check_feeder: true,
            ..params
        };
        let r = run(&traj, &map, &robot, &checked);
        let inserting = r.steps.iter().filter(|s| s.s < robot.length()).count();
        assert!(r.summary.colliding_steps >= inserting, "{:?}", r.summary);
    }
    // A wall just past the start is still found: 4 mm beyond it along the curve the
    // body needs 10 mm, and the bottom wall is moved up to leave 8.
    let mut cells = vec![false; 1600 * 1100];
    let lift = 12.0 + 4.0 * (end - start).normalize().y - 8.0;
    for row in 1100 - lift.ceil() as usize..1100 {
        cells[row * 1600..(row + 1) * 1600].fill(true);
    }
    let walled = GridMap::new(1600, 1100, 1.0, [0.0, 0.0], cells).unwrap();
    let r = run(&traj, &walled, &robot, &fast(10.0));
    assert!(
        r.steps[0].collision || r.steps[1].collision,
        "{:?}",
        r.summary
    );
}

#[test]
fn the_checked_part_of_a_capsule_starts_at_the_start() {
    let (a, b) = (v2(0.0, 0.0), v2(4.0, 0.0));
    assert_eq!(checked_part(a, b, -9.0, -5.0, Some(0.0)), None);
    assert_eq!(
        checked_part(a, b, -4.0, 0.0, Some(0.0)),
        Some((b, b, false))
    );
    assert_eq!(
        checked_part(a, b, -1.0, 3.0, Some(0.0)),
        Some((v2(1.0, 0.0), b, false))
    );
    assert_eq!(checked_part(a, b, 0.0, 4.0, Some(0.0)), Some((a, b, true)));
    assert_eq!(checked_part(a, b, -9.0, -5.0, None), Some((a, b, true)));
}

#[test]
fn identical_for_one_and_two_threads_and_serial() {
    let (robot, traj) = reachable();
    let checker = CollisionChecker::new(&free_map(3000, 2000));
    let params = TrackParams {
        feed_step: 120.0,
        ..fast(0.0)
    };
    let json = |threads: usize, parallel: bool| {
        let p = TrackParams {
            parallel,
            ..params.clone()
        };
        let r = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| track(&traj, &checker, &robot, &p, &|_, _| true).unwrap());
        assert_eq!(r.summary.time_s, 0.0);
        serde_json::to_string(&r).unwrap()
    };
    let one = json(1, true);
    let two = json(2, true);
    let serial = json(2, false);
    assert_eq!(one, two);
    // Called from outside any pool, the steps run on the global pool while this thread
    // reports progress.
    let p = TrackParams {
        parallel: true,
        ..params.clone()
    };
    let global = track(&traj, &checker, &robot, &p, &|_, _| true).unwrap();
    assert_eq!(one, serde_json::to_string(&global).unwrap());
    // Only the echoed `parallel` parameter differs.
    assert_eq!(
        one,
        serial.replace("\"parallel\":false", "\"parallel\":true")
    );
    // And the seed matters.
    let other = TrackParams {
        seed: 1,
        refine: false,
        warm_start: false,
        ..params.clone()
    };
    let a = track(&traj, &checker, &robot, &other, &|_, _| true).unwrap();
    let b = track(
        &traj,
        &checker,
        &robot,
        &TrackParams { seed: 2, ..other },
        &|_, _| true,
    )
    .unwrap();
    assert_ne!(a.steps[3].bend, b.steps[3].bend);
}

#[test]
fn bad_parameters_are_named() {
    let traj = Trajectory::from_polyline(&[v2(0.0, 0.0), v2(100.0, 0.0)]).unwrap();
    let checker = CollisionChecker::new(&free_map(100, 100));
    let err = |robot: &Robot, p: &TrackParams| {
        let e = track(&traj, &checker, robot, p, &|_, _| true).unwrap_err();
        assert!(matches!(e, CrrtError::InvalidParameter { .. }), "{e}");
        e.to_string()
    };
    let robot = Robot::default();
    let d = TrackParams::default();
    for feed in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let p = TrackParams {
            feed_step: feed,
            ..d.clone()
        };
        assert!(err(&robot, &p).contains("`feed_step`"));
    }
    for lambda in [-0.5, f64::NAN] {
        let p = TrackParams {
            lambda,
            ..d.clone()
        };
        assert!(err(&robot, &p).contains("`lambda`"));
    }
    let mut p = d.clone();
    p.pso.max_velocity = 0.0;
    assert!(err(&robot, &p).contains("`pso.max_velocity`"));
    let mut p = d.clone();
    p.pso.patience = Some(0);
    assert!(err(&robot, &p).contains("`pso.patience`"));
    let bad = Robot {
        max_bend: 4.0,
        ..Robot::default()
    };
    assert!(err(&bad, &d).contains("`max_bend`"));
    let bad = Robot {
        sections: 0,
        ..Robot::default()
    };
    assert!(err(&bad, &d).contains("`sections`"));
    let p = TrackParams {
        feed_step: 1e-5,
        ..d.clone()
    };
    assert!(err(&robot, &p).contains("above the limit"));
    // λ = 0 is allowed (path error only).
    assert!(TrackParams { lambda: 0.0, ..d }.validate().is_ok());
}

#[test]
fn progress_is_reported_and_can_cancel() {
    let traj = Trajectory::from_polyline(&[v2(50.0, 50.0), v2(250.0, 50.0)]).unwrap();
    let checker = CollisionChecker::new(&free_map(300, 100));
    let robot = Robot {
        sections: 1,
        ..Robot::default()
    };
    // Serially: a report after every step.
    let serial = TrackParams {
        parallel: false,
        ..fast(50.0)
    };
    let seen = std::cell::RefCell::new(Vec::new());
    track(&traj, &checker, &robot, &serial, &|done, total| {
        seen.borrow_mut().push((done, total));
        true
    })
    .unwrap();
    assert_eq!(*seen.borrow(), (0..=5).map(|i| (i, 5)).collect::<Vec<_>>());
    let calls = std::cell::Cell::new(0);
    let e = track(&traj, &checker, &robot, &serial, &|done, _| {
        calls.set(calls.get() + 1);
        done < 2
    })
    .unwrap_err();
    assert!(matches!(e, CrrtError::Interrupted));
    assert_eq!(calls.get(), 3);
    // In parallel: after every step as it completes, increasing, ending with
    // (total, total); from inside a rayon pool once, at the end.
    let long = Trajectory::from_polyline(&[v2(50.0, 50.0), v2(250.0, 50.0)]).unwrap();
    let params = fast(5.0);
    seen.borrow_mut().clear();
    let r = track(&long, &checker, &robot, &params, &|done, total| {
        seen.borrow_mut().push((done, total));
        true
    })
    .unwrap();
    let seen = seen.into_inner();
    assert_eq!(r.steps.len(), 41);
    assert_eq!((seen[0], *seen.last().unwrap()), ((0, 41), (41, 41)));
    assert_eq!(seen, (0..=41).map(|i| (i, 41)).collect::<Vec<_>>());
    let seen = std::sync::Mutex::new(Vec::new());
    let pooled = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            track(&long, &checker, &robot, &params, &|done, total| {
                seen.lock().unwrap().push((done, total));
                true
            })
        })
        .unwrap();
    assert_eq!(*seen.lock().unwrap(), [(0, 41), (41, 41)]);
    assert_eq!(pooled.steps, r.steps);
    for p in [&serial, &params] {
        let e = track(&traj, &checker, &robot, p, &|_, _| false).unwrap_err();
        assert!(matches!(e, CrrtError::Interrupted));
        let e = track(&long, &checker, &robot, p, &|done, _| done == 0).unwrap_err();
        assert!(matches!(e, CrrtError::Interrupted));
    }
}

#[test]
fn steps_end_exactly_at_the_end() {
    let line = |len: f64| Trajectory::from_polyline(&[v2(0.0, 0.0), v2(len, 0.0)]).unwrap();
    let s = stations(&line(1500.0), 10.0).unwrap();
    assert_eq!((s.len(), s[1], s[149], s[150]), (151, 10.0, 1490.0, 1500.0));
    let s = stations(&line(1505.0), 10.0).unwrap();
    assert_eq!((s.len(), s[150], s[151]), (152, 1500.0, 1505.0));
    let s = stations(&line(1_500.000_000_1), 10.0).unwrap();
    assert_eq!((s.len(), s[149], s[150]), (151, 1490.0, 1_500.000_000_1));
    assert_eq!(stations(&line(2.0), 10.0).unwrap(), vec![0.0, 2.0]);
}

#[test]
fn track_json_has_the_spec_keys() {
    let traj = Trajectory::from_polyline(&[v2(50.0, 50.0), v2(150.0, 50.0)]).unwrap();
    let robot = Robot {
        sections: 2,
        ..Robot::default()
    };
    let r = run(&traj, &free_map(200, 100), &robot, &fast(100.0));
    let v: serde_json::Value = serde_json::to_value(&r).unwrap();
    for k in [
        "sections",
        "arc_length",
        "connector_length",
        "max_bend",
        "tendon_radius",
        "body_radius",
        "spacing",
    ] {
        assert!(v["robot"].get(k).is_some(), "robot.{k}");
    }
    let step = &v["steps"][0];
    for k in [
        "s",
        "base",
        "bend",
        "theta",
        "phi",
        "tendon_lengths",
        "tip",
        "e_path",
        "e_tip",
        "collision",
        "body",
    ] {
        assert!(step.get(k).is_some(), "steps[].{k}");
    }
    assert_eq!(step["base"].as_array().unwrap().len(), 3);
    assert_eq!(step["tendon_lengths"][1].as_array().unwrap().len(), 3);
    for k in [
        "max_e_path_mm",
        "max_e_tip_mm",
        "mean_e_path_mm",
        "mean_e_tip_mm",
        "max_e_path_pct",
        "max_e_tip_pct",
        "colliding_steps",
        "steps",
        "time_s",
    ] {
        assert!(v["summary"].get(k).is_some(), "summary.{k}");
    }
    let back: TrackResult = serde_json::from_value(v).unwrap();
    assert_eq!(back, r);
}

/// Not a test: prints the errors on a 1500 mm lines-and-arcs trajectory for each
/// solver variant (`cargo test -p crrt-core --release track::tests::report -- --ignored
/// --nocapture`).
#[test]
#[ignore]
fn report_errors_on_a_sample_trajectory() {
    let robot = Robot::default();
    let traj = Trajectory::from_samples(&sample_trajectory()).unwrap();
    let checker = CollisionChecker::new(&free_map(10, 10));
    for (name, warm_start, refine) in [
        ("paper (cold swarm)", false, false),
        ("cold swarm + refine", false, true),
        ("warm swarm", true, false),
        ("warm swarm + refine", true, true),
    ] {
        let params = TrackParams {
            warm_start,
            refine,
            ..TrackParams::default()
        };
        let r = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
        let s = &r.summary;
        println!(
            "{name:22} max E_path {:.4} mm ({:.4} %), max E_tip {:.4} mm ({:.4} %), \
             mean E_path {:.4}, mean E_tip {:.4}, evals {}, {:.3} s",
            s.max_e_path_mm,
            s.max_e_path_pct,
            s.max_e_tip_mm,
            s.max_e_tip_pct,
            s.mean_e_path_mm,
            s.mean_e_tip_mm,
            s.evaluations,
            s.time_s
        );
    }
}

/// The benchmark's trajectory: 1500 mm of lines and arcs (radii 180–400 mm).
fn sample_trajectory() -> Vec<[f64; 5]> {
    piecewise(
        Pose2::new(100.0, 100.0, 0.3),
        &[
            (200.0, 0.0),
            (300.0, 1.0 / 250.0),
            (150.0, 0.0),
            (350.0, -1.0 / 180.0),
            (100.0, 0.0),
            (400.0, 1.0 / 400.0),
        ],
        5.0,
    )
}

/// Slow oracle (`--ignored`, run it with `--release`): at the five worst steps of the
/// sample trajectory, a 400-particle swarm run for 2000 iterations from our bends
/// lowers F by less than 0.01 mm.
#[test]
#[ignore]
fn worst_steps_are_not_improved_by_a_big_swarm() {
    let robot = Robot::default();
    let traj = Trajectory::from_samples(&sample_trajectory()).unwrap();
    let checker = CollisionChecker::new(&free_map(10, 10));
    let params = TrackParams {
        timings: false,
        ..TrackParams::default()
    };
    let r = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    let layout = robot.body_layout().unwrap();
    let mut worst: Vec<_> = r.steps.iter().collect();
    worst.sort_by(|a, b| b.cost.total_cmp(&a.cost));
    let big = PsoConfig {
        particles: 400,
        iterations: 2000,
        ..PsoConfig::default()
    };
    let bounds = vec![(-robot.max_bend, robot.max_bend); robot.sections];
    for step in worst.iter().take(5) {
        let problem = super::cost::StepProblem::new(&layout, &traj, step.s, 1260.0, 1.0);
        let best = crate::pso::minimize(&big, &bounds, &[&step.bend], |x| problem.cost(x)).unwrap();
        println!(
            "s = {}: F = {} mm, big swarm {} mm",
            step.s, step.cost, best.best_cost
        );
        assert!(best.best_cost > step.cost - 0.01, "s = {}", step.s);
    }
}

#[test]
fn the_screen_runs_no_swarm_and_flags_collisions_exactly() {
    // On an exactly reachable curve the descended heading guess is the posture: the
    // screen reaches the track's errors with far fewer evaluations and no swarm.
    let (robot, traj) = reachable();
    let map = free_map(3000, 1500);
    let checker = CollisionChecker::new(&map);
    let params = fast(25.0);
    let full = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    let cheap = screen(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    assert_eq!(cheap.steps.len(), full.steps.len());
    assert_eq!(cheap.summary.swarm_improved_steps, Some(0));
    assert!(cheap.summary.evaluations * 5 < full.summary.evaluations);
    let (a, b) = (cheap.steps.last().unwrap(), full.steps.last().unwrap());
    assert!(a.e_tip < 1e-6 && b.e_tip < 1e-6, "{} {}", a.e_tip, b.e_tip);
    assert_eq!(cheap.params, params);
    // Its collision flags are the exact check's, as the track's (repair off).
    let (traj, params, near) = straight_past_a_block();
    let checker = CollisionChecker::new(&near);
    let r = screen(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    for step in &r.steps {
        assert_eq!(step.collision, step.s >= 885.0, "s = {}", step.s);
    }
}

#[test]
fn the_safety_message_counts_steps_beyond_the_tolerance_and_names_the_grazes() {
    let robot = Robot::default();
    let (traj, params, near) = straight_past_a_block();
    let mut r = run(&traj, &near, &robot, &params);
    assert_eq!(r.summary.colliding_steps, 19);
    let message = |r: &TrackResult| r.safety_message().expect("unsafe");
    let m = message(&r);
    assert!(m.contains("at 19 of "), "{m}");
    assert!(!m.contains("tolerance"), "{m}");
    // Two of the touching steps only graze (within the tolerance): they stay in
    // colliding_steps, and the message counts them apart.
    for step in r.steps.iter_mut().filter(|st| st.collision).take(2) {
        step.penetration_mm = 0.5 * CONTACT_TOLERANCE_MM;
    }
    let m = message(&r);
    assert!(m.contains("at 17 of "), "{m}");
    assert!(
        m.contains("(and 2 more touching within the 0.01 mm tolerance)"),
        "{m}"
    );
}

#[test]
fn the_verdict_counts_the_steps_beyond_the_tolerance_and_calls_grazes_safe() {
    let robot = Robot::default();
    let (traj, params, near) = straight_past_a_block();
    let mut r = run(&traj, &near, &robot, &params);
    let steps = r.summary.steps;
    assert!(!r.summary.safe);
    assert_eq!(r.touching_steps(), 19);
    let deepest = format!("{:.2}", r.summary.max_penetration_mm);
    assert_eq!(
        r.verdict(),
        format!("NOT SAFE: 19 of {steps} steps touch (deepest {deepest} mm)")
    );
    // Two grazes within the tolerance are not counted as touching.
    for step in r.steps.iter_mut().filter(|st| st.collision).take(2) {
        step.penetration_mm = 0.5 * CONTACT_TOLERANCE_MM;
    }
    assert_eq!(r.touching_steps(), 17);
    assert!(
        r.verdict().starts_with("NOT SAFE: 17 of "),
        "{}",
        r.verdict()
    );
    // Every step a graze: safe, and the verdict says why steps are still flagged.
    for step in r.steps.iter_mut().filter(|st| st.collision) {
        step.penetration_mm = 0.5 * CONTACT_TOLERANCE_MM;
    }
    r.summary.safe = true;
    r.summary.max_penetration_mm = 0.5 * CONTACT_TOLERANCE_MM;
    assert_eq!(r.touching_steps(), 0);
    assert_eq!(
        r.verdict(),
        "safe (19 steps touching within the 0.01 mm contact tolerance)"
    );
    r.steps.iter_mut().for_each(|st| st.collision = false);
    r.summary.colliding_steps = 0;
    assert_eq!(r.verdict(), "safe");
}

#[test]
fn a_screen_budget_bounds_the_descents_and_can_leave_out_the_aware_swarm() {
    use super::{Budget, screen_with};
    let (robot, traj) = reachable();
    let checker = CollisionChecker::new(&free_map(3000, 1500));
    let params = fast(25.0);
    let screened = |budget: Budget| screen_with(&traj, &checker, &robot, &params, budget).unwrap();
    // The screen's own budget is `screen`.
    let full = screened(Budget::SCREEN);
    let plain = screen(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    assert_eq!(full, plain);
    // One descent iteration per step: the guess (1 evaluation), one model (n + 1) and
    // one trial (1) at most, on a free map (no repair).
    let one = screened(Budget {
        descent_iterations: 1,
        ..Budget::SCREEN
    });
    let n = robot.sections;
    assert!(one.summary.evaluations <= one.steps.len() * (n + 3));
    assert!(one.summary.evaluations * 3 < full.summary.evaluations);
    // Fewer iterations never find lower errors than the screen's at any step here.
    for (a, b) in one.steps.iter().zip(&full.steps) {
        assert!(
            a.cost >= b.cost - 1e-9,
            "s = {}: {} < {}",
            a.s,
            a.cost,
            b.cost
        );
    }

    // A 100 mm block across the last 400 mm of a straight trajectory: the body cannot
    // clear it within the error bounds, so the repair leaves its 9 steps touching (no
    // more than the screen's limit for the aware swarm), and the aware swarm tries the
    // first of them, unless the budget leaves it out. The verdicts are the same.
    let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1400.0, 200.0)]).unwrap();
    let checker = CollisionChecker::new(&map_with(2000, 400, &[[1000, 150, 1010, 250]]));
    let params = TrackParams {
        include_body: false,
        ..fast(50.0)
    };
    let with = screen_with(&traj, &checker, &robot, &params, Budget::SCREEN).unwrap();
    let without = Budget {
        aware: false,
        ..Budget::SCREEN
    };
    let without = screen_with(&traj, &checker, &robot, &params, without).unwrap();
    assert_eq!(with.summary.colliding_steps, 9);
    assert!(without.summary.evaluations < with.summary.evaluations);
    assert_eq!(with.steps, without.steps);
}

#[test]
fn a_distance_grid_built_beforehand_changes_no_track() {
    use super::{Budget, screen_with};
    // The block of the test above: the repair runs at every step near it. With the
    // checker's distance grid built (as `plan_smooth_track` builds it up front) the
    // repair reads the grid's bounds and skips far points; without it, every point is
    // measured exactly. The answers are the same bit for bit.
    let (robot, _) = reachable();
    let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1400.0, 200.0)]).unwrap();
    let map = map_with(2000, 400, &[[1000, 150, 1010, 250]]);
    let params = TrackParams {
        include_body: false,
        ..fast(50.0)
    };
    let no_aware = Budget {
        aware: false,
        ..Budget::SCREEN
    };
    let (plain, built) = (CollisionChecker::new(&map), CollisionChecker::new(&map));
    built.distance_grid();
    let without = screen_with(&traj, &plain, &robot, &params, no_aware).unwrap();
    let with = screen_with(&traj, &built, &robot, &params, no_aware).unwrap();
    assert!(plain.built_distance_grid().is_none());
    assert_eq!(without.summary.colliding_steps, 9);
    assert_eq!(with.steps, without.steps);
    assert_eq!(with.summary, without.summary);
}

#[test]
fn a_depth_cap_stops_the_repair_only_once_the_penetrations_reach_it() {
    use super::{Budget, screen_with};
    // The block of the test above: the repair leaves 9 steps touching.
    let (robot, _) = reachable();
    let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1400.0, 200.0)]).unwrap();
    let checker = CollisionChecker::new(&map_with(2000, 400, &[[1000, 150, 1010, 250]]));
    let params = TrackParams {
        include_body: false,
        parallel: false,
        ..fast(50.0)
    };
    let capped = |cap: Option<f64>| {
        let budget = Budget {
            aware: false,
            depth_cap: cap,
            ..Budget::SCREEN
        };
        screen_with(&traj, &checker, &robot, &params, budget).unwrap()
    };
    let depth =
        |t: &TrackResult| -> f64 { t.steps.iter().map(|s| s.penetration_mm.max(0.0)).sum() };
    let uncapped = capped(None);
    let total = depth(&uncapped);
    assert_eq!(uncapped.summary.colliding_steps, 9);
    // A cap above the summed penetration changes nothing, bit for bit.
    assert_eq!(capped(Some(total + 1e-6)), uncapped);
    // A cap the deepest step alone reaches: one repair, the rest left as they were
    // before the repair, so the sum still reaches the cap. (Here the repair clears
    // none of them, so the steps are the uncapped screen's, for fewer evaluations.)
    let deepest = uncapped.summary.max_penetration_mm;
    let early = capped(Some(0.5 * deepest));
    assert!(early.summary.evaluations < uncapped.summary.evaluations);
    assert!(depth(&early) >= 0.5 * deepest);
    assert_eq!(early.steps, uncapped.steps);
    // With the aware swarm in the budget the cap is not used (the swarm may still
    // clear a step the cap would count).
    let aware = |cap| Budget {
        depth_cap: cap,
        ..Budget::SCREEN
    };
    assert_eq!(
        screen_with(&traj, &checker, &robot, &params, aware(Some(0.0))).unwrap(),
        screen_with(&traj, &checker, &robot, &params, aware(None)).unwrap()
    );
}

#[test]
fn errors_of_written_residuals_equal_the_errors_of_the_bends_bit_for_bit() {
    let (robot, traj) = reachable();
    let layout = robot.body_layout().unwrap();
    let mut r = vec![v2(0.0, 0.0); layout.len()];
    let mut starts = vec![crate::kinematics::SectionStart::default(); robot.sections];
    for (i, s) in [300.0, 900.0, 1260.0, traj.length()]
        .into_iter()
        .enumerate()
    {
        let problem = super::cost::StepProblem::new(&layout, &traj, s, robot.length(), 0.7);
        let guess = problem.heading_guess(&traj, &robot);
        for t in 0..5 {
            let betas = moved_bends(&guess, |j| 0.05 * ((i + j * 3 + t) as f64).sin());
            assert!(problem.residuals(&betas, &mut r, &mut starts));
            let (want, got) = (problem.errors(&betas), problem.errors_of_residuals(&r));
            assert_eq!(
                got.cost.to_bits(),
                want.cost.to_bits(),
                "s = {s}, trial {t}"
            );
            assert_eq!((got.e_path, got.e_tip), (want.e_path, want.e_tip));
            assert!(want.cost > 0.0 && want.cost.is_finite());
        }
    }
}

#[test]
fn errors_into_gives_the_errors_and_the_body_of_the_bends_bit_for_bit() {
    let (robot, traj) = reachable();
    let layout = robot.body_layout().unwrap();
    let mut body = vec![v2(1.0, 2.0); 3];
    for s in [300.0, 900.0, traj.length()] {
        let problem = super::cost::StepProblem::new(&layout, &traj, s, robot.length(), 0.7);
        let guess = problem.heading_guess(&traj, &robot);
        for t in 0..4 {
            let betas = moved_bends(&guess, |j| 0.07 * ((j * 5 + t) as f64).cos());
            let (got, tip) = problem.errors_into(&betas, &mut body).unwrap();
            let want = problem.errors(&betas);
            assert_eq!(
                [got.e_path, got.e_tip, got.cost].map(f64::to_bits),
                [want.e_path, want.e_tip, want.cost].map(f64::to_bits),
                "s = {s}, trial {t}"
            );
            let points = layout.planar(problem.base(), &betas).unwrap();
            assert_eq!(body, points);
            assert_eq!(tip, *points.last().unwrap());
        }
        assert!(problem.errors_into(&[0.1], &mut body).is_err());
    }
}

#[test]
fn capped_costs_are_the_full_costs_up_to_their_cap_and_bound_them_beyond() {
    let (robot, traj) = reachable();
    let layout = robot.body_layout().unwrap();
    // A penalty of the obstacle-aware swarm's kind: nonnegative, point by point.
    let penalty = |k: usize, p: Vec2| if k > 20 { (0.01 * p.x).max(0.0) } else { 0.0 };
    let (mut below, mut beyond) = (0, 0);
    for s in [300.0, 900.0, traj.length()] {
        let problem = super::cost::StepProblem::new(&layout, &traj, s, robot.length(), 0.7);
        let guess = problem.heading_guess(&traj, &robot);
        for t in 0..6 {
            let betas = moved_bends(&guess, |j| 0.3 * t as f64 * ((j * 7 + t) as f64).sin());
            let tip = layout.planar_tip(problem.base(), &betas).unwrap();
            let mut last = v2(f64::NAN, f64::NAN);
            let end = layout
                .planar_visit(problem.base(), &betas, |_, p| last = p)
                .unwrap();
            assert_eq!(tip, end, "s = {s}, trial {t}: the tip pose bit for bit");
            assert_eq!(tip.position(), last);
            let full = [problem.cost(&betas), problem.cost_plus(&betas, penalty)];
            for f in [0.0, 0.05, 0.3, 0.7, 0.99, 1.0, 1.5, f64::INFINITY] {
                for (i, &want) in full.iter().enumerate() {
                    let cap = if f.is_finite() { want * f } else { f };
                    let got = if i == 0 {
                        problem.cost_capped(&betas, cap)
                    } else {
                        problem.cost_plus_capped(&betas, cap, penalty)
                    };
                    if want <= cap {
                        assert_eq!(got.to_bits(), want.to_bits(), "s = {s}, trial {t}, cap {f}");
                        below += 1;
                    } else {
                        assert!(
                            got > cap && got <= want,
                            "s = {s}, trial {t}, cap {f}: {got}"
                        );
                        beyond += 1;
                    }
                }
            }
        }
        assert_eq!(problem.cost_capped(&[0.1], 1.0), f64::INFINITY);
        assert_eq!(
            problem.cost_plus_capped(&[0.1], 1.0, penalty),
            f64::INFINITY
        );
    }
    assert!(below > 50 && beyond > 50, "{below} below, {beyond} beyond");
}

#[test]
fn swarms_on_the_capped_costs_are_the_swarms_on_the_full_costs() {
    let (robot, traj) = reachable();
    let layout = robot.body_layout().unwrap();
    let bounds = vec![(-robot.max_bend, robot.max_bend); robot.sections];
    let penalty = |k: usize, p: Vec2| {
        if k > 30 {
            (0.02 * (p.y - 100.0)).max(0.0)
        } else {
            0.0
        }
    };
    for (i, s) in [400.0, 1000.0, traj.length()].into_iter().enumerate() {
        let problem = super::cost::StepProblem::new(&layout, &traj, s, robot.length(), 1.0);
        let guess = problem.heading_guess(&traj, &robot);
        let config = PsoConfig {
            seed: 11 + i as u64,
            iterations: 60,
            parallel: false,
            ..PsoConfig::default()
        };
        let plain = crate::pso::minimize(&config, &bounds, &[&guess], |b| problem.cost(b));
        let capped = crate::pso::minimize_capped(
            &config,
            &bounds,
            &[&guess],
            |b, cap| problem.cost_capped(b, cap),
            &mut |_, _| true,
        );
        assert_eq!(plain.unwrap(), capped.unwrap(), "s = {s}");
        let plain = crate::pso::minimize(&config, &bounds, &[], |b| problem.cost_plus(b, penalty));
        let capped = crate::pso::minimize_capped(
            &config,
            &bounds,
            &[],
            |b, cap| problem.cost_plus_capped(b, cap, penalty),
            &mut |_, _| true,
        );
        assert_eq!(plain.unwrap(), capped.unwrap(), "s = {s}, with a penalty");
    }
}

#[test]
fn the_obstacle_aware_swarm_is_the_swarm_on_its_full_cost() {
    let robot = Robot::default();
    let (traj, _, map) = straight_past_a_block();
    let checker = CollisionChecker::new(&map);
    let grid = checker.distance_grid();
    let layout = robot.body_layout().unwrap();
    let bounds = vec![(-robot.max_bend, robot.max_bend); robot.sections];
    let aware = super::aware::Aware {
        grid,
        target: robot.body_radius + 2.0,
        radius: robot.body_radius,
        first: 0,
    };
    let mut touched = 0;
    for (i, s) in [1000.0, 1300.0, 1800.0].into_iter().enumerate() {
        let problem = super::cost::StepProblem::new(&layout, &traj, s, robot.length(), 1.0);
        let guess = problem.heading_guess(&traj, &robot);
        touched += usize::from(aware.depth(&problem, &guess) > 0.0);
        let config = PsoConfig {
            seed: 5 + i as u64,
            iterations: 50,
            parallel: false,
            ..PsoConfig::default()
        };
        let full = crate::pso::minimize(&config, &bounds, &[&guess], |b| aware.cost(&problem, b));
        let swarm = aware.minimize(&problem, &config, &bounds, &[&guess]);
        assert_eq!(swarm.unwrap(), full.unwrap(), "s = {s}");
    }
    // The straight body passes the block 5 mm from its axis: the penalty is in play.
    assert!(touched >= 2, "{touched}");
}
