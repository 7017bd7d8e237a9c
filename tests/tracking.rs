//! Follow-the-leader tracking against the brute-force oracle: the collision flag of
//! every step agrees with a capsule-by-capsule check of the body against every cell,
//! and the collision repair (on by default) turns colliding postures into clear ones.

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::kinematics::Robot;
use crrt_core::map::GridMap;
use crrt_core::pso::PsoConfig;
use crrt_core::track::{TrackParams, TrackResult, Trajectory, track};
use crrt_suite::capsule_clear_local;

/// A 2000 × 400 mm map of 1 mm cells with one block at x ∈ [1000, 1010),
/// y ∈ [y0, y0 + 10).
fn block_map(y0: usize) -> GridMap {
    let (w, h) = (2000, 400);
    let mut cells = vec![false; w * h];
    for y in y0..y0 + 10 {
        for x in 1000..1010 {
            cells[(h - 1 - y) * w + x] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap()
}

fn run(map: &GridMap, repair: bool) -> TrackResult {
    // Straight along y = 200 from x = 100 to 1900; the feeder line is x < 100.
    let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1900.0, 200.0)]).unwrap();
    let params = TrackParams {
        feed_step: 50.0,
        repair,
        pso: PsoConfig {
            particles: 12,
            iterations: 25,
            ..PsoConfig::default()
        },
        ..TrackParams::default()
    };
    let checker = CollisionChecker::new(map);
    track(&traj, &checker, &Robot::default(), &params, &|_, _| true).unwrap()
}

/// The oracle's verdict on a step: some capsule off the feeder line touches a cell.
fn oracle_collides(map: &GridMap, body: &[[f64; 2]], radius: f64) -> bool {
    let pts: Vec<Vec2> = body.iter().map(|p| v2(p[0], p[1])).collect();
    pts.windows(2)
        .any(|w| w[1].x >= 100.0 - 1e-9 && !capsule_clear_local(map, w[0], w[1], radius))
}

#[test]
fn collision_flags_agree_with_the_oracle_and_repair_clears_the_body() {
    // 5 mm above the backbone, inside the 15 mm body radius.
    let map = block_map(205);
    let plain = run(&map, false);
    let repaired = run(&map, true);
    for r in [&plain, &repaired] {
        for step in &r.steps {
            let body = step.body.as_ref().unwrap();
            assert_eq!(
                step.collision,
                oracle_collides(&map, body, 15.0),
                "s = {}",
                step.s
            );
        }
    }
    // Without repair the body runs through the block once the tip has passed it.
    assert!(plain.summary.colliding_steps >= 15, "{:?}", plain.summary);
    // With repair every step bends the body below the block, at a price in path error.
    assert_eq!(
        repaired.summary.colliding_steps, 0,
        "{:?}",
        repaired.summary
    );
    for (a, b) in plain.steps.iter().zip(&repaired.steps) {
        assert_eq!(a.s, b.s);
        if a.collision {
            assert!(b.e_path > a.e_path && b.e_path < 30.0, "s = {}", a.s);
        } else {
            assert_eq!(a.bend, b.bend, "s = {}: a clear step was changed", a.s);
        }
    }
    assert!(repaired.summary.evaluations > plain.summary.evaluations);
}

#[test]
fn repair_leaves_a_clear_track_alone() {
    // 25 mm above the backbone: never touched.
    let map = block_map(225);
    let (plain, repaired) = (run(&map, false), run(&map, true));
    assert_eq!(plain.summary.colliding_steps, 0);
    assert_eq!(plain.steps, repaired.steps);
}

/// Exact samples every 1 mm of a line, a left turn of radius 200 mm through
/// `turn` rad and a line, from (100, 100) heading along +x (600 mm lines).
fn turn_samples(turn: f64) -> Vec<[f64; 5]> {
    use crrt_core::kinematics::{Pose2, planar_arc_end, planar_arc_point};
    let pieces = [(600.0, 0.0), (200.0 * turn, 1.0 / 200.0), (600.0, 0.0)];
    let mut pose = Pose2::new(100.0, 100.0, 0.0);
    let mut out = vec![[0.0, pose.x, pose.y, 0.0, 0.0]];
    let mut s0 = 0.0;
    for (len, kappa) in pieces {
        let n = (len - 1e-9_f64).ceil() as usize;
        for i in 1..=n {
            let u = (i as f64).min(len);
            let p = planar_arc_point(pose, len, kappa * len, u);
            out.push([s0 + u, p.x, p.y, pose.heading + kappa * u, kappa]);
        }
        pose = planar_arc_end(pose, len, kappa * len);
        s0 += len;
    }
    out
}

/// A 1200 × 1200 mm map of 1 mm cells with a `side` mm square block whose nearest
/// side's centre is `gap` mm inside the turn's middle (towards the turn's centre).
fn inside_turn_map(turn: f64, gap: f64, side: usize) -> GridMap {
    let (w, h) = (1200, 1200);
    let centre = v2(700.0, 300.0);
    let mid = -std::f64::consts::FRAC_PI_2 + turn / 2.0;
    let normal = v2(mid.cos(), mid.sin());
    let c = centre + normal * (200.0 - gap - side as f64 / 2.0);
    let mut cells = vec![false; w * h];
    let half = side as f64 / 2.0;
    for y in (c.y - half).round() as usize..(c.y + half).round() as usize {
        for x in (c.x - half).round() as usize..(c.x + half).round() as usize {
            cells[(h - 1 - y) * w + x] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap()
}

/// The turn of `inside_turn_map` (90°, block `gap` mm inside its middle), tracked by
/// the 10 mm body with the default swarm, collision handling on or off.
fn inside_turn(gap: f64, repair: bool, parallel: bool) -> (GridMap, TrackResult) {
    let turn = std::f64::consts::FRAC_PI_2;
    let map = inside_turn_map(turn, gap, 40);
    let traj = Trajectory::from_samples(&turn_samples(turn)).unwrap();
    let robot = Robot {
        body_radius: 10.0,
        ..Robot::default()
    };
    let params = TrackParams {
        repair,
        parallel,
        timings: false,
        ..TrackParams::default()
    };
    let checker = CollisionChecker::new(&map);
    let result = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
    (map, result)
}

#[test]
fn the_body_on_the_inside_of_a_turn_is_moved_clear_within_the_error_bound() {
    let (map, plain) = inside_turn(25.0, false, true);
    let (_, aware) = inside_turn(25.0, true, true);
    // The best-F postures cut the inside of the turn, through the block 25 mm inside
    // the curve (15 mm beyond the body radius).
    assert!(plain.summary.colliding_steps >= 20, "{:?}", plain.summary);
    let bound = 2.51 / 100.0 * aware.summary.robot_length_mm;
    for (a, b) in plain.steps.iter().zip(&aware.steps) {
        assert_eq!(a.s, b.s);
        for step in [a, b] {
            let body = step.body.as_ref().unwrap();
            assert_eq!(
                step.collision,
                oracle_collides(&map, body, 10.0),
                "s = {}",
                step.s
            );
        }
        // Every step is clear by the oracle; a moved posture keeps both errors
        // within the bound (2.51 % of ℓ) or within one body radius of the touching one.
        assert!(!b.collision, "s = {}", b.s);
        if a.collision {
            assert!(b.e_path <= bound.max(a.e_path + 10.0), "s = {}", a.s);
            assert!(b.e_tip <= bound.max(a.e_tip + 10.0), "s = {}", a.s);
        } else {
            assert_eq!(a.bend, b.bend, "s = {}: a clear step was changed", a.s);
        }
    }
    assert!(aware.summary.safe);
    assert!(aware.summary.max_e_path_mm <= bound, "{:?}", aware.summary);
}

#[test]
fn obstacle_aware_tracking_is_identical_for_one_and_two_threads_and_serial() {
    // 12 mm inside the curve: steps the local repair leaves touching go through the
    // obstacle-aware swarm (and some stay touching: the flag is still the oracle's).
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| inside_turn(12.0, true, true))
    };
    let ((map, one), (_, two)) = (on(1), on(2));
    let (_, serial) = inside_turn(12.0, true, false);
    let (_, plain) = inside_turn(12.0, false, true);
    assert!(one.summary.colliding_steps > 0);
    assert!(one.summary.colliding_steps < plain.summary.colliding_steps);
    for step in &one.steps {
        let body = step.body.as_ref().unwrap();
        assert_eq!(
            step.collision,
            oracle_collides(&map, body, 10.0),
            "s = {}",
            step.s
        );
    }
    assert_eq!(one, two);
    assert_eq!(one.steps, serial.steps);
    assert_eq!(one.summary, serial.summary);
}
