//! Planner behaviour on hand-made maps with known answers, and properties over many
//! seeded random maps, judged by the independent oracles of `crrt_suite`.

use crrt_core::geom::{Vec2, polyline_length, v2};
use crrt_core::map::{GridMap, MapGenParams, generate_map};
use crrt_core::planner::{Algorithm, PlannerParams, TurnConstraint, plan};
use crrt_suite::{ascii_map, fillet_arcs_clear, fillets_fit, path_clear, turns};

fn params(algorithm: Algorithm, seed: u64) -> PlannerParams {
    PlannerParams {
        algorithm,
        seed,
        ..Default::default()
    }
}

#[test]
fn free_map_gives_the_straight_segment() {
    let map = GridMap::new(500, 400, 1.0, [0.0, 0.0], vec![false; 500 * 400]).unwrap();
    let (s, g) = (v2(30.0, 30.0), v2(460.0, 350.0));
    for seed in 0..5 {
        let r = plan(&map, s, g, &params(Algorithm::ContinuumRrtStar, seed)).unwrap();
        assert!(r.success);
        assert_eq!(r.path, vec![s, g], "seed {seed}");
        assert_eq!(r.raw_path.first(), Some(&s));
        assert_eq!(r.raw_path.last(), Some(&g));
    }
}

/// A 600 x 300 mm map split by a wall at x in [280, 320) with one 80 mm gap at y in [200, 280).
fn gap_map() -> GridMap {
    let (w, h) = (600, 300);
    let mut occ = vec![false; w * h];
    for yb in 0..h {
        if (200..280).contains(&yb) {
            continue;
        }
        for col in 280..320 {
            occ[(h - 1 - yb) * w + col] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
}

#[test]
fn wall_with_one_gap_routes_through_the_gap() {
    let map = gap_map();
    for alg in Algorithm::ALL {
        for seed in 0..4 {
            let r = plan(&map, v2(50.0, 50.0), v2(550.0, 50.0), &params(alg, seed)).unwrap();
            assert!(r.success, "{alg:?} seed {seed}");
            assert!(path_clear(&map, &r.path, 15.0));
            // Where the path crosses x = 300 it must be inside the gap (with the body radius).
            let crossing = r
                .path
                .windows(2)
                .find(|w| (w[0].x - 300.0) * (w[1].x - 300.0) <= 0.0)
                .unwrap();
            let t = (300.0 - crossing[0].x) / (crossing[1].x - crossing[0].x);
            let y = crossing[0].y + t * (crossing[1].y - crossing[0].y);
            assert!((215.0..=265.0).contains(&y), "{alg:?} crossed at y = {y}");
        }
    }
}

#[test]
fn enclosed_goal_fails_with_a_reason() {
    let map = ascii_map(
        &[
            "..........",
            "..........",
            "......####",
            "......#...",
            "......#...",
            "......####",
            "..........",
        ],
        20.0,
    );
    let p = PlannerParams {
        max_iterations: 3000,
        radius: 5.0,
        step: 20.0,
        ..Default::default()
    };
    for alg in Algorithm::ALL {
        let r = plan(
            &map,
            v2(30.0, 30.0),
            v2(170.0, 60.0),
            &PlannerParams {
                algorithm: alg,
                ..p.clone()
            },
        )
        .unwrap();
        assert!(!r.success);
        // The radius check before sampling proves it.
        assert!(
            r.reason
                .as_deref()
                .unwrap()
                .contains("unreachable for body radius 5 mm")
        );
        assert_eq!(r.stats.iterations, 0);
        assert!(r.path.is_empty());
        // Without the map checks the tree spends every iteration.
        let r = plan(
            &map,
            v2(30.0, 30.0),
            v2(170.0, 60.0),
            &PlannerParams {
                algorithm: alg,
                fallback_after: 0,
                ..p.clone()
            },
        )
        .unwrap();
        assert!(!r.success);
        assert!(r.reason.as_deref().unwrap().contains("no path found"));
        assert_eq!(r.stats.iterations, 3000);
        assert!(r.path.is_empty());
    }
}

fn random_maps(n: u64, size: usize) -> Vec<GridMap> {
    (0..n)
        .map(|seed| {
            generate_map(&MapGenParams {
                width: size,
                height: size,
                seed: 1000 + seed,
                radius: 10.0,
                ..Default::default()
            })
            .unwrap()
            .map
        })
        .collect()
}

fn check_valid(map: &GridMap, path: &[Vec2], p: &PlannerParams, start: Vec2, goal: Vec2) {
    assert_eq!(path.first(), Some(&start));
    assert_eq!(path.last(), Some(&goal));
    assert!(path.iter().all(|q| map.contains(*q)));
    assert!(path_clear(map, path, p.radius), "path collides: {path:?}");
    if p.algorithm == Algorithm::ContinuumRrtStar {
        match p.turn_constraint {
            TurnConstraint::Angle => {
                assert!(
                    turns(path).iter().all(|&a| a <= p.max_turn + 1e-9),
                    "turn above max_turn"
                )
            }
            TurnConstraint::Curvature => {
                assert!(fillets_fit(path, p.min_turn_radius), "fillet does not fit");
                assert!(
                    fillet_arcs_clear(map, path, p.min_turn_radius, p.radius - 1e-3),
                    "a fillet arc collides: {path:?}"
                )
            }
        }
    }
}

#[test]
fn random_maps_paths_are_valid_for_every_planner_and_turn_test() {
    for (i, map) in random_maps(8, 500).iter().enumerate() {
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        for alg in Algorithm::ALL {
            for turn in [TurnConstraint::Angle, TurnConstraint::Curvature] {
                if turn == TurnConstraint::Curvature && alg != Algorithm::ContinuumRrtStar {
                    continue;
                }
                let p = PlannerParams {
                    radius: 10.0,
                    turn_constraint: turn,
                    ..params(alg, i as u64)
                };
                let r = plan(map, s, g, &p).unwrap();
                assert!(r.success, "map {i} {alg:?} {turn:?}: {:?}", r.reason);
                check_valid(map, &r.path, &p, s, g);
                check_valid(map, &r.raw_path, &p, s, g);
                assert!(
                    polyline_length(&r.path) <= polyline_length(&r.raw_path) + 1e-9,
                    "optimisation lengthened"
                );
                assert!((r.stats.path_length_mm - polyline_length(&r.path)).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn start_heading_constrains_the_first_edge() {
    let map = GridMap::new(600, 600, 1.0, [0.0, 0.0], vec![false; 360_000]).unwrap();
    let (s, g) = (v2(100.0, 300.0), v2(500.0, 300.0));
    // Heading straight down while the goal is to the right: with a 60° bound the first
    // edge may deviate at most 60° from the heading.
    let p = PlannerParams {
        start_heading: Some(-std::f64::consts::FRAC_PI_2),
        max_turn: 1.0,
        turn_constraint: TurnConstraint::Angle,
        ..Default::default()
    };
    let r = plan(&map, s, g, &p).unwrap();
    assert!(r.success);
    let first = r.path[1] - r.path[0];
    let angle = (first.y.atan2(first.x) + std::f64::consts::FRAC_PI_2).abs();
    assert!(
        angle <= 1.0 + 1e-9,
        "first edge turns {angle} rad from the heading"
    );
    assert!(turns(&r.path).iter().all(|&a| a <= 1.0 + 1e-9));
}

#[test]
fn rrt_star_is_no_longer_than_rrt_on_average_and_continuum_uses_fewer_iterations() {
    let maps = random_maps(12, 1000);
    let mut len = [0.0; 3];
    let mut iters = [0usize; 3];
    for (i, map) in maps.iter().enumerate() {
        // The paper's setting: start (20, 20), goal (990, 990) on a 1000 x 1000 map.
        let (s, g) = (v2(20.0, 20.0), v2(990.0, 990.0));
        if !crrt_suite::capsule_clear_local(map, s, s, 10.0)
            || !crrt_suite::capsule_clear_local(map, g, g, 10.0)
        {
            continue;
        }
        for (k, alg) in Algorithm::ALL.iter().enumerate() {
            // The paper's algorithm: the angle turn test.
            let r = plan(
                map,
                s,
                g,
                &PlannerParams {
                    radius: 10.0,
                    turn_constraint: TurnConstraint::Angle,
                    ..params(*alg, i as u64)
                },
            )
            .unwrap();
            assert!(r.success, "map {i} {alg:?}");
            len[k] += r.stats.path_length_mm;
            iters[k] += r.stats.iterations;
        }
    }
    assert!(len[1] <= len[0], "RRT* {} vs RRT {}", len[1], len[0]);
    assert!(
        iters[2] < iters[1],
        "continuum-RRT* {} vs RRT* {} iterations",
        iters[2],
        iters[1]
    );
    assert!(
        len[2] <= len[1],
        "continuum-RRT* {} vs RRT* {}",
        len[2],
        len[1]
    );
}

#[test]
fn same_seed_same_result() {
    let map = &random_maps(1, 600)[0];
    let (s, g) = (map.start.unwrap(), map.goal.unwrap());
    for alg in Algorithm::ALL {
        let a = plan(map, s, g, &params(alg, 9)).unwrap();
        let b = plan(map, s, g, &params(alg, 9)).unwrap();
        assert_eq!(a.path, b.path);
        assert_eq!(a.raw_path, b.raw_path);
        assert_eq!(a.stats.iterations, b.stats.iterations);
    }
}

#[test]
fn bad_parameters_and_endpoints_are_named() {
    let map = gap_map();
    let (s, g) = (v2(50.0, 50.0), v2(550.0, 50.0));
    let bad = |p: PlannerParams, s: Vec2, g: Vec2| plan(&map, s, g, &p).unwrap_err().to_string();
    let d = PlannerParams::default();
    assert!(
        bad(
            PlannerParams {
                step: 0.0,
                ..d.clone()
            },
            s,
            g
        )
        .contains("`step`")
    );
    assert!(
        bad(
            PlannerParams {
                step: f64::NAN,
                ..d.clone()
            },
            s,
            g
        )
        .contains("`step`")
    );
    assert!(
        bad(
            PlannerParams {
                radius: -1.0,
                ..d.clone()
            },
            s,
            g
        )
        .contains("`radius`")
    );
    assert!(
        bad(
            PlannerParams {
                max_turn: 4.0,
                ..d.clone()
            },
            s,
            g
        )
        .contains("`max_turn`")
    );
    assert!(
        bad(
            PlannerParams {
                max_turn: 0.0,
                ..d.clone()
            },
            s,
            g
        )
        .contains("`max_turn`")
    );
    assert!(bad(d.clone(), v2(-5.0, 50.0), g).contains("outside the map"));
    assert!(bad(d.clone(), s, v2(300.0, 100.0)).contains("inside an obstacle"));
    assert!(bad(d.clone(), s, v2(270.0, 100.0)).contains("body radius"));
    assert!(bad(d.clone(), v2(f64::NAN, 1.0), g).contains("finite"));
    assert!(
        "dijkstra"
            .parse::<Algorithm>()
            .unwrap_err()
            .to_string()
            .contains("algorithm")
    );
}

#[test]
fn refinement_never_lengthens_the_first_solution() {
    let map = &random_maps(1, 600)[0];
    let (s, g) = (map.start.unwrap(), map.goal.unwrap());
    for alg in [Algorithm::RrtStar, Algorithm::ContinuumRrtStar] {
        let first = plan(
            map,
            s,
            g,
            &PlannerParams {
                optimize: Some(false),
                ..params(alg, 4)
            },
        )
        .unwrap();
        let refined = plan(
            map,
            s,
            g,
            &PlannerParams {
                optimize: Some(false),
                refine_iterations: 1500,
                ..params(alg, 4)
            },
        )
        .unwrap();
        assert!(first.success && refined.success);
        assert_eq!(refined.stats.iterations, first.stats.iterations + 1500);
        assert!(refined.stats.raw_path_length_mm <= first.stats.raw_path_length_mm + 1e-9);
        let p = PlannerParams {
            radius: 15.0,
            ..params(alg, 4)
        };
        check_valid(map, &refined.raw_path, &p, s, g);
    }
}
