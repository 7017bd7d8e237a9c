//! Pushing a planned path into free space (`crrt_core::safety::widen_path`, SPEC §6)
//! against the brute-force oracles of tests/support: on hand-made maps the pushed path
//! keeps the target clearance where the map has room (every segment and fillet arc,
//! cell by cell), keeps the body radius clear and the curvature turn test, and stays
//! put where the curve already keeps the target; the main job on a cluttered scene
//! pushes its path and tracks safely.

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::fillet::DEFAULT_MIN_TURN_RADIUS;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;
use crrt_core::pipeline::{Hooks, Pipeline, PlanOptions, RunOptions, TrackOptions};
use crrt_core::planner::{TurnConstraint, TurnTest};
use crrt_core::safety::{
    Deviations, Keep, RoomMap, SAFETY_MM, TURN_WEIGHT, widen_path, widen_path_body,
};
use crrt_core::smooth::FilletCurve;
use crrt_suite::{
    capsule_clear_local, fillet_arcs_clear, fillets_fit, first_touching_capsule, rect_map,
};

const R: f64 = 10.0;

/// What the pushes keep on `checker`: the body radius `R` and the `curvature` test.
fn keep_on(checker: &CollisionChecker) -> Keep<'_> {
    Keep {
        checker,
        radius: R,
        turn: Some(curvature_test()),
        start_dir: None,
    }
}

fn curvature_test() -> TurnTest {
    TurnTest {
        kind: TurnConstraint::Curvature,
        max_turn: std::f64::consts::PI,
        min_radius: DEFAULT_MIN_TURN_RADIUS,
    }
}

/// Whether the fillet curve through `path` (R_min arcs, the lines between their
/// tangent points) keeps `c` clear of every cell and the border (brute force).
fn curve_keeps(map: &GridMap, path: &[Vec2], c: f64) -> bool {
    let turns = crrt_suite::turns(path);
    let tan = |k: usize| {
        if k == 0 || k + 1 == path.len() {
            0.0
        } else {
            DEFAULT_MIN_TURN_RADIUS * (turns[k - 1] / 2.0).tan()
        }
    };
    let lines = (0..path.len() - 1).all(|i| {
        let u = (path[i + 1] - path[i]).normalize();
        capsule_clear_local(map, path[i] + u * tan(i), path[i + 1] - u * tan(i + 1), c)
    });
    lines && fillet_arcs_clear(map, path, DEFAULT_MIN_TURN_RADIUS, c)
}

/// The clearance the room map may overstate on 1 mm cells (its distance transform
/// measures to cell centres, up to (√2 − 1)/2 mm more than to a cell's corner, and its
/// interpolation up to 1/8 mm more) plus the dip of the clearance between the cost's
/// samples 4 mm apart (hundredths of a mm): half a millimetre covers them.
const TOL: f64 = 0.5;

/// A 600 × 450 map with one block [250, 350) × [0, 200) and a path over it whose
/// R_min fillet passes its top corners about 15.7 mm away, with room above.
fn corner_scene() -> (GridMap, Vec<Vec2>) {
    let map = rect_map(600, 450, &[[250, 350, 0, 200]]);
    let path = vec![v2(60.0, 60.0), v2(300.0, 275.0), v2(540.0, 60.0)];
    (map, path)
}

#[test]
fn a_path_round_a_block_corner_is_pushed_to_the_target_clearance() {
    let (map, path) = corner_scene();
    let checker = CollisionChecker::new(&map);
    let room = RoomMap::new(&map);
    let target = R + 40.0;
    // The planned path is valid but keeps less than 20 mm at the block's corners.
    assert!(curve_keeps(&map, &path, R) && fillets_fit(&path, DEFAULT_MIN_TURN_RADIUS));
    assert!(!curve_keeps(&map, &path, 20.0));
    let keep = keep_on(&checker);
    let w = widen_path(&path, &room, target, 0.0, &keep);
    let p = &w.path;
    assert_eq!(p.len(), 3);
    assert_eq!((p[0], p[2]), (path[0], path[2]), "the endpoints stay");
    assert!(w.max_move_mm > 0.0 && w.cost[1] < w.cost[0]);
    // The oracle: the whole curve keeps the target (the endpoints have 60 mm of room).
    assert!(curve_keeps(&map, p, target - TOL), "{p:?}");
    // ... and every constraint of the plan: the body radius and the turn test.
    assert!(curve_keeps(&map, p, R));
    assert!(fillets_fit(p, DEFAULT_MIN_TURN_RADIUS));
    // Deterministic.
    assert_eq!(widen_path(&path, &room, target, 0.0, &keep), w);
}

#[test]
fn a_measured_body_deviation_pushes_the_path_away_from_what_the_body_hit() {
    // A block [250, 350) × [0, 170) under a straight path at y = 220: the curve keeps
    // 50 mm, but a tracked body that sagged 45 mm below it over the block (s = 200–300
    // mm from the start, x = 250–350 mm) came within 5 mm of the block's top.
    let map = rect_map(600, 450, &[[250, 350, 0, 170]]);
    let path = vec![v2(50.0, 220.0), v2(300.0, 220.0), v2(550.0, 220.0)];
    let checker = CollisionChecker::new(&map);
    let room = RoomMap::new(&map);
    let keep = keep_on(&checker);
    let sag = v2(0.0, -45.0);
    let at: Vec<f64> = (0..=25).map(|i| 200.0 + 4.0 * i as f64).collect();
    let dev = Deviations::new(at.iter().map(|&s| (s, sag, 5.0)).collect());
    let body = R + SAFETY_MM;
    let deviated_clear = |p: &[Vec2], c: f64| {
        let fc = FilletCurve::new(p, DEFAULT_MIN_TURN_RADIUS);
        at.iter().all(|&s| {
            let q = fc.eval(s).pos + sag;
            capsule_clear_local(&map, q, q, c)
        })
    };
    assert!(!deviated_clear(&path, 6.0), "the body as measured touches");
    // The plain push sees a curve that keeps its target and does not move it.
    let plain = widen_path(&path, &room, R, TURN_WEIGHT, &keep);
    assert_eq!(plain.path, path);
    let w = widen_path_body(&path, &room, R, TURN_WEIGHT, &keep, &dev, body);
    let p = &w.path;
    assert_eq!((p[0], p[2]), (path[0], path[2]), "the endpoints stay");
    assert!(p[1].y > path[1].y, "pushed up, away from the block: {p:?}");
    assert!(w.cost[1] < w.cost[0]);
    // The oracle: the deviated body points of the pushed curve keep the body radius
    // and the safety distance (to the room map's accuracy and the cost's balance).
    assert!(deviated_clear(p, body - 2.0 * TOL), "{p:?}");
    assert!(curve_keeps(&map, p, R) && fillets_fit(p, DEFAULT_MIN_TURN_RADIUS));
    assert_eq!(
        widen_path_body(&path, &room, R, TURN_WEIGHT, &keep, &dev, body),
        w
    );
    // Without deviations it is the plain push.
    let none = Deviations::new(Vec::new());
    assert_eq!(
        widen_path_body(&path, &room, R, TURN_WEIGHT, &keep, &none, body),
        plain
    );
}

#[test]
fn deviations_keep_the_closest_few_per_sample() {
    let points = (0..10)
        .map(|i| (1.0 + 0.1 * i as f64, v2(i as f64, 0.0), 10.0 - i as f64))
        .chain([(9.0, v2(0.0, 1.0), 3.0), (f64::NAN, v2(0.0, 0.0), 0.0)])
        .collect();
    let dev = Deviations::new(points);
    // Three of the ten in the first 4 mm bin (the closest), the one in the third bin;
    // the NaN is dropped.
    assert_eq!(dev.len(), 4);
}

#[test]
fn the_turn_weight_holds_the_turns_back() {
    let (map, path) = corner_scene();
    let checker = CollisionChecker::new(&map);
    let room = RoomMap::new(&map);
    let keep = keep_on(&checker);
    let free = widen_path(&path, &room, R + 40.0, 0.0, &keep);
    let weighed = widen_path(&path, &room, R + 40.0, TURN_WEIGHT, &keep);
    let turn = |p: &[Vec2]| crrt_suite::turns(p)[0];
    // Without the weight the apex climbs until the curve keeps the target, sharpening
    // its turn; with it the apex stays lower and the turn no sharper than planned (here
    // it even eases it), still valid for the body and the turn test.
    assert!(turn(&free.path) > turn(&path) + 0.3, "{free:?}");
    assert!(turn(&weighed.path) <= turn(&path), "{weighed:?}");
    assert!(weighed.cost[1] < weighed.cost[0]);
    assert!(curve_keeps(&map, &weighed.path, R));
    assert!(fillets_fit(&weighed.path, DEFAULT_MIN_TURN_RADIUS));
}

#[test]
fn a_path_keeping_the_target_does_not_move() {
    let (map, _) = corner_scene();
    let checker = CollisionChecker::new(&map);
    let room = RoomMap::new(&map);
    let path = vec![v2(60.0, 300.0), v2(300.0, 330.0), v2(540.0, 300.0)];
    assert!(curve_keeps(&map, &path, 60.0));
    let keep = keep_on(&checker);
    let w = widen_path(&path, &room, 60.0, TURN_WEIGHT, &keep);
    assert_eq!(w.path, path);
    assert_eq!(w.max_move_mm, 0.0);
}

#[test]
fn in_a_gap_the_node_settles_in_the_middle() {
    // Two blocks leave a gap x ∈ [280, 340) (60 mm); a path through its middle but for
    // a node 12 mm from the left block. No curve keeps 50 mm there: the best is 30 mm,
    // the straight line down the middle.
    let map = rect_map(600, 400, &[[180, 280, 0, 400], [340, 440, 0, 400]]);
    let checker = CollisionChecker::new(&map);
    let room = RoomMap::new(&map);
    let path = vec![v2(310.0, 20.0), v2(292.0, 200.0), v2(310.0, 380.0)];
    assert!(curve_keeps(&map, &path, R) && !curve_keeps(&map, &path, 15.0));
    let keep = keep_on(&checker);
    let w = widen_path(&path, &room, R + 40.0, 0.0, &keep);
    // The node moves to the middle, within the finest move (1 mm).
    assert!((w.path[1].x - 310.0).abs() <= 1.0, "{:?}", w.path);
    assert!(capsule_clear_local(&map, w.path[1], w.path[1], 29.0 - TOL));
    assert!(curve_keeps(&map, &w.path, R));
    assert!(fillets_fit(&w.path, DEFAULT_MIN_TURN_RADIUS));
}

#[test]
fn the_main_job_pushes_its_path_on_a_cluttered_scene_and_tracks_safely() {
    // Blocks the shortest path wraps closely, with room around them.
    let map = rect_map(
        1000,
        700,
        &[
            [250, 330, 0, 260],
            [480, 560, 330, 700],
            [700, 780, 150, 330],
        ],
    );
    let options = RunOptions {
        plan: PlanOptions {
            start: Some([40.0, 40.0]),
            goal: Some([960.0, 660.0]),
            radius: Some(R),
            seed: Some(2),
            ..Default::default()
        },
        track: TrackOptions {
            no_timings: true,
            body: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let run = Pipeline::new(&map, &options)
        .unwrap()
        .run(&Hooks::default())
        .unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert!(
        run.notes.iter().any(|n| n.contains("pushed")),
        "{:?}",
        run.notes
    );
    // The pushed plan is still valid for the body on the real map.
    assert!(curve_keeps(&map, &run.plan.path, R));
    assert!(fillets_fit(&run.plan.path, DEFAULT_MIN_TURN_RADIUS));
    let t = run.track.unwrap();
    assert!(t.summary.safe, "{:?}", t.safety_message());
    // The oracle: every checked body capsule keeps the radius (up to the contact
    // tolerance), brute force, the feeder line left out up to the start.
    let r = R - crrt_core::track::CONTACT_TOLERANCE_MM - 1e-9;
    if let Some((s, k)) = first_touching_capsule(&map, &t, r) {
        panic!("step s = {s}: capsule {k} touches");
    }
}
