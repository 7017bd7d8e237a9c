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
