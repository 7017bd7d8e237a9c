//! The clearance- and curvature-aware heading lattice (`crrt_core::planner::open_lattice`,
//! issue 12) on hand-made maps, judged by the brute-force oracles of tests/support: it
//! takes a longer open route over a short cluttered one (and the short one when its
//! costs are off), its polyline passes the curvature test and its fillet curve keeps
//! the body radius clear cell by cell; bad and unreachable input is answered clearly.

use crrt_core::CrrtError;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::fillet::DEFAULT_MIN_TURN_RADIUS;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;
use crrt_core::planner::{OpenCosts, PlanResult, PlannerParams, TurnConstraint, open_lattice};
use crrt_core::safety::RoomMap;
use crrt_core::smooth::{SmoothMethod, SmoothParams, smooth_path};
use crrt_suite::{fillet_arcs_clear, fillets_fit, path_clear, rect_map};

const R: f64 = 10.0;

/// 800 × 560 mm: a solid block under a clutter band x ∈ [215, 595): two rows of 30 mm
/// pillars (tops at 280 and 350 mm) leave a straight 40 mm lane along y = 300 from the
/// start (40, 300) to the goal (760, 300), 20 mm from the pillars on either side; above
/// the pillars, 210 mm of open space to the top border.
fn clutter_or_open() -> GridMap {
    let mut rects = vec![[200, 610, 0, 235]];
    for i in 0..6 {
        let x0 = 215 + 70 * i;
        rects.push([x0, x0 + 30, 250, 280]);
        rects.push([x0, x0 + 30, 320, 350]);
    }
    rect_map(800, 560, &rects)
}

const START: Vec2 = Vec2::new(40.0, 300.0);
const GOAL: Vec2 = Vec2::new(760.0, 300.0);

fn params() -> PlannerParams {
    PlannerParams {
        radius: R,
        ..Default::default()
    }
}

fn run(map: &GridMap, costs: &OpenCosts) -> crrt_core::Result<PlanResult> {
    let checker = CollisionChecker::new(map);
    let room = RoomMap::new(map);
    open_lattice(map, &checker, START, GOAL, &params(), costs, &|p| {
        room.clearance(p)
    })
}

/// Whether some point of `path` (sampled every 2 mm) over the clutter band's x range
/// lies below the pillars' tops.
fn through_clutter(path: &[Vec2]) -> bool {
    path.windows(2).any(|w| {
        let n = ((w[1] - w[0]).norm() / 2.0).ceil().max(1.0) as usize;
        (0..=n).any(|i| {
            let p = w[0] + (w[1] - w[0]) * (i as f64 / n as f64);
            (215.0..595.0).contains(&p.x) && p.y < 355.0
        })
    })
}

/// Everything a returned path must satisfy, by the oracles and the fillet smoother.
fn assert_valid(map: &GridMap, res: &PlanResult) {
    assert!(res.success, "{:?}", res.reason);
    let path = &res.path;
    assert_eq!((path.first(), path.last()), (Some(&START), Some(&GOAL)));
    assert!(path_clear(map, path, R), "a segment collides");
    assert!(
        fillets_fit(path, DEFAULT_MIN_TURN_RADIUS),
        "tangents do not fit R_min"
    );
    assert!(
        fillet_arcs_clear(map, path, DEFAULT_MIN_TURN_RADIUS, R),
        "a fillet arc collides"
    );
    let sp = SmoothParams {
        method: SmoothMethod::Fillet,
        radius: R,
        ..Default::default()
    };
    let (_, s) = smooth_path(path, &CollisionChecker::new(map), &sp).expect("fillet curve");
    assert!(s.max_curvature <= 1.0 / DEFAULT_MIN_TURN_RADIUS + 1e-9);
    assert_eq!(res.stats.solver, "open-lattice");
}

#[test]
fn the_open_lattice_takes_the_open_route_over_the_cluttered_lane() {
    let map = clutter_or_open();
    let res = run(&map, &OpenCosts::default()).unwrap();
    assert_valid(&map, &res);
    assert!(!through_clutter(&res.path), "{:?}", res.path);
    // Longer than the straight lane, which it refused.
    assert!(res.stats.path_length_mm > (GOAL - START).norm() + 50.0);
    // Deterministic.
    assert_eq!(run(&map, &OpenCosts::default()).unwrap().path, res.path);
}

#[test]
fn without_its_costs_the_lattice_takes_the_short_cluttered_lane() {
    let map = clutter_or_open();
    let costs = OpenCosts {
        clearance_weight: 0.0,
        curvature_weight: 0.0,
        reversal_weight: 0.0,
        ..Default::default()
    };
    let res = run(&map, &costs).unwrap();
    assert_valid(&map, &res);
    assert!(through_clutter(&res.path), "{:?}", res.path);
}

#[test]
fn bad_costs_and_the_angle_test_are_refused_by_name() {
    let map = clutter_or_open();
    for (costs, name) in [
        (
            OpenCosts {
                radii: vec![0.5],
                ..Default::default()
            },
            "radii",
        ),
        (
            OpenCosts {
                radii: Vec::new(),
                ..Default::default()
            },
            "radii",
        ),
        (
            OpenCosts {
                room: f64::NAN,
                ..Default::default()
            },
            "room",
        ),
        (
            OpenCosts {
                heuristic_weight: 0.5,
                ..Default::default()
            },
            "heuristic_weight",
        ),
        (
            OpenCosts {
                max_expansions: 0,
                ..Default::default()
            },
            "max_expansions",
        ),
    ] {
        match run(&map, &costs) {
            Err(CrrtError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let checker = CollisionChecker::new(&map);
    let angle = PlannerParams {
        turn_constraint: TurnConstraint::Angle,
        ..params()
    };
    let err = open_lattice(
        &map,
        &checker,
        START,
        GOAL,
        &angle,
        &OpenCosts::default(),
        &|_| 0.0,
    )
    .unwrap_err();
    assert!(
        matches!(&err, CrrtError::InvalidParameter { name, .. } if name == "turn_constraint"),
        "{err}"
    );
    // A start inside a pillar.
    let err = open_lattice(
        &map,
        &checker,
        v2(230.0, 265.0),
        GOAL,
        &params(),
        &OpenCosts::default(),
        &|_| 0.0,
    )
    .unwrap_err();
    assert!(
        matches!(&err, CrrtError::InvalidPoint { which, .. } if which == "start"),
        "{err}"
    );
}

#[test]
fn an_unreachable_goal_and_a_spent_budget_are_failures_with_reasons() {
    // A wall across the map between start and goal; a budget large enough to expand
    // every state the start reaches (the default's 50 000 is spent first here).
    let map = rect_map(800, 560, &[[390, 410, 0, 560]]);
    let everything = OpenCosts {
        max_expansions: 5_000_000,
        ..Default::default()
    };
    let res = run(&map, &everything).unwrap();
    assert!(!res.success && res.path.is_empty());
    let reason = res.reason.unwrap();
    assert!(
        reason.contains("expanded every reachable state"),
        "{reason}"
    );
    let map = clutter_or_open();
    let costs = OpenCosts {
        max_expansions: 10,
        ..Default::default()
    };
    let res = run(&map, &costs).unwrap();
    assert!(!res.success);
    let reason = res.reason.unwrap();
    assert!(reason.contains("gave up after 10 expansions"), "{reason}");
}
