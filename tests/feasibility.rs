//! Issue 13: curvature-limited planning finds a path wherever one exists and says why a
//! map has none. Hand-made maps with known answers, and generated maps cross-checked
//! against the independent lattice oracle of `crrt_suite` (more of them with
//! `CRRT_SOAK=1`).

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::{GridMap, MapGenParams, generate_map};
use crrt_core::planner::{
    Algorithm, DEFAULT_FALLBACK_AFTER, DEFAULT_MIN_TURN_RADIUS, PlanResult, PlannerParams, plan,
    plan_with_checker,
};
use crrt_core::smooth::{SmoothMethod, SmoothParams, smooth_path};
use crrt_suite::{fillet_arcs_clear, fillets_fit, hybrid_astar_oracle, lattice_oracle, path_clear};

const R: f64 = 10.0;

/// A map of 1 mm cells, all obstacle except the given free rectangles
/// `(x0, y0, x1, y1)` in mm.
fn carve(w: usize, h: usize, free: &[(f64, f64, f64, f64)]) -> GridMap {
    let mut occ = vec![true; w * h];
    for row in 0..h {
        for col in 0..w {
            let (x, y) = (col as f64 + 0.5, (h - 1 - row) as f64 + 0.5);
            if free
                .iter()
                .any(|&(x0, y0, x1, y1)| x >= x0 && x < x1 && y >= y0 && y < y1)
            {
                occ[row * w + col] = false;
            }
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
}

fn params(seed: u64) -> PlannerParams {
    PlannerParams {
        seed,
        radius: R,
        ..Default::default()
    }
}

/// Everything a returned path must satisfy, judged by the oracles and the smoother.
fn assert_valid(map: &GridMap, res: &PlanResult, s: Vec2, g: Vec2, what: &str) {
    assert!(res.success, "{what}: {:?}", res.reason);
    for path in [&res.path, &res.raw_path] {
        assert_eq!(path.first(), Some(&s), "{what}");
        assert_eq!(path.last(), Some(&g), "{what}");
        assert!(path_clear(map, path, R), "{what}: a segment collides");
        assert!(
            fillets_fit(path, DEFAULT_MIN_TURN_RADIUS),
            "{what}: tangents do not fit"
        );
        assert!(
            fillet_arcs_clear(map, path, DEFAULT_MIN_TURN_RADIUS, R),
            "{what}: a fillet arc collides"
        );
    }
    let checker = CollisionChecker::new(map);
    let sp = SmoothParams {
        method: SmoothMethod::Fillet,
        radius: R,
        ..Default::default()
    };
    smooth_path(&res.path, &checker, &sp).unwrap_or_else(|e| panic!("{what}: fillet: {e}"));
}

/// A room above an L-shaped corridor 40 mm wide: a 10 mm body fits, but the corridor's
/// corner needs a turn far tighter than R_min.
fn l_pocket() -> GridMap {
    carve(
        800,
        800,
        &[
            (0.0, 400.0, 800.0, 800.0),
            (380.0, 100.0, 420.0, 400.0),
            (380.0, 100.0, 700.0, 140.0),
        ],
    )
}

#[test]
fn a_pocket_too_tight_to_turn_into_is_reported_with_the_turn_limit() {
    let map = l_pocket();
    let (s, g) = (v2(100.0, 700.0), v2(650.0, 120.0));
    // Independent evidence: the body fits (RRT* has no turn test) but no
    // curvature-bounded path exists (the oracle).
    let rrt = plan(
        &map,
        s,
        g,
        &PlannerParams {
            algorithm: Algorithm::RrtStar,
            ..params(0)
        },
    )
    .unwrap();
    assert!(rrt.success && path_clear(&map, &rrt.path, R));
    assert!(!lattice_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R));
    for seed in 0..2 {
        let res = plan(&map, s, g, &params(seed)).unwrap();
        assert!(!res.success);
        let reason = res.reason.unwrap();
        assert!(
            reason.contains(
                "reachable for body radius 10 mm, but no path with turns of radius >= 143.24 mm"
            ),
            "{reason}"
        );
        assert_eq!(res.stats.ended_by, "turn-infeasible");
        // It stops at a stall instead of spending every iteration.
        assert!(
            (DEFAULT_FALLBACK_AFTER..20_000).contains(&res.stats.iterations),
            "{}",
            res.stats.iterations
        );
        // The place named is in the corridor's vertical leg, short of the corner's exit.
        let at = reason
            .split("closest they come to the goal is (")
            .nth(1)
            .unwrap();
        let xy: Vec<f64> = at
            .split(')')
            .next()
            .unwrap()
            .split(", ")
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(
            (370.0..=430.0).contains(&xy[0]) && (90.0..=400.0).contains(&xy[1]),
            "{xy:?}"
        );
    }
}

/// A wall at x ∈ [280, 320) with one 15 mm gap at y ∈ [143, 158).
fn narrow_gap() -> GridMap {
    carve(
        600,
        300,
        &[
            (0.0, 0.0, 280.0, 300.0),
            (320.0, 0.0, 600.0, 300.0),
            (280.0, 143.0, 320.0, 158.0),
        ],
    )
}

#[test]
fn a_gap_narrower_than_the_body_is_reported_with_the_radius() {
    let map = narrow_gap();
    let (s, g) = (v2(50.0, 150.5), v2(550.0, 150.5));
    for alg in Algorithm::ALL {
        let res = plan(
            &map,
            s,
            g,
            &PlannerParams {
                algorithm: alg,
                ..params(1)
            },
        )
        .unwrap();
        assert!(!res.success, "{alg:?}");
        let reason = res.reason.unwrap();
        assert!(
            reason.contains("unreachable for body radius 10 mm"),
            "{reason}"
        );
        assert_eq!(res.stats.ended_by, "radius-unreachable");
        // Answered up front, before any sampling.
        assert_eq!(res.stats.iterations, 0);
    }
    // An 18 mm gap at y ∈ [142, 160) is within the quick necessary check's slack: the full flood fill
    // proves it once the tree stalls.
    let near = carve(
        600,
        300,
        &[
            (0.0, 0.0, 280.0, 300.0),
            (320.0, 0.0, 600.0, 300.0),
            (280.0, 142.0, 320.0, 160.0),
        ],
    );
    for alg in Algorithm::ALL {
        let res = plan(
            &near,
            s,
            g,
            &PlannerParams {
                algorithm: alg,
                ..params(1)
            },
        )
        .unwrap();
        assert!(!res.success, "{alg:?}");
        assert_eq!(res.stats.ended_by, "radius-unreachable", "{alg:?}");
        assert!(
            res.reason
                .unwrap()
                .contains("unreachable for body radius 10 mm")
        );
        assert!(
            (DEFAULT_FALLBACK_AFTER..20_000).contains(&res.stats.iterations),
            "{alg:?}: {}",
            res.stats.iterations
        );
    }
    // A 7 mm body passes (straight through the gap).
    let res = plan(
        &map,
        s,
        g,
        &PlannerParams {
            radius: 7.0,
            ..params(1)
        },
    )
    .unwrap();
    assert!(res.success, "{:?}", res.reason);
    assert!(path_clear(&map, &res.path, 7.0));
}

/// Writes `map` as a PNG (black obstacles, white free space, 1 mm a pixel).
fn save_png(map: &GridMap, path: &std::path::Path) {
    let (w, h) = (map.width(), map.height());
    let img = image::GrayImage::from_fn(w as u32, h as u32, |x, y| {
        image::Luma([if map.is_occupied(x as usize, y as usize) {
            0
        } else {
            255
        }])
    });
    img.save(path).unwrap();
}

/// Both reasons reach `crrt plan`'s stderr and plan.json, and `crrt run`'s plan.json.
#[test]
fn the_reasons_reach_crrt_plan_and_crrt_run() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "pocket.png",
            l_pocket(),
            "100,700",
            "650,120",
            "reachable for body radius 10 mm, but no path with turns of radius >= 143.24 mm",
            "turn-infeasible",
        ),
        (
            "gap.png",
            narrow_gap(),
            "50,150.5",
            "550,150.5",
            "the goal is unreachable for body radius 10 mm",
            "radius-unreachable",
        ),
    ];
    for (file, map, s, g, needle, ended_by) in cases {
        let png = dir.path().join(file);
        save_png(&map, &png);
        let out = dir.path().join("plan.json");
        let common = ["--map", png.to_str().unwrap(), "--start", s, "--goal", g];
        let mut args = vec!["plan"];
        args.extend(common);
        args.extend(["--radius", "10", "--out", out.to_str().unwrap()]);
        let (code, _, err) = crrt_suite::cli(&args);
        assert_eq!(code, 1, "{file}: {err}");
        assert!(err.contains(needle), "{file}: {err}");
        let doc = PlanResult::from_json(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert!(doc.reason.as_deref().unwrap().contains(needle), "{file}");
        assert_eq!(doc.stats.ended_by, ended_by, "{file}");
        let run_dir = dir.path().join(format!("run-{file}"));
        let mut args = vec!["run"];
        args.extend(common);
        args.extend([
            "--radius",
            "10",
            "--margin",
            "0",
            "--out-dir",
            run_dir.to_str().unwrap(),
        ]);
        let (code, _, err) = crrt_suite::cli(&args);
        assert_eq!(code, 1, "{file}: {err}");
        assert!(err.contains(needle), "{file}: {err}");
        let doc =
            PlanResult::from_json(&std::fs::read_to_string(run_dir.join("plan.json")).unwrap())
                .unwrap();
        assert!(doc.reason.as_deref().unwrap().contains(needle), "{file}");
    }
}

/// Issue 15 items 10 and 13: an unreachable goal is answered at the stall point however
/// large the iteration cap, and a refinement says which limit ended it (a time budget
/// alone is not capped by `max_iterations`).
#[test]
fn limits_are_named_and_unreachable_goals_do_not_use_the_cap() {
    let boxed = carve(
        400,
        400,
        &[
            (0.0, 0.0, 400.0, 200.0),
            (0.0, 200.0, 180.0, 400.0),
            (220.0, 200.0, 400.0, 400.0),
            (185.0, 300.0, 215.0, 390.0),
        ],
    );
    let res = plan(
        &boxed,
        v2(50.0, 50.0),
        v2(200.0, 350.0),
        &PlannerParams {
            max_iterations: 100_000_000,
            ..params(0)
        },
    )
    .unwrap();
    assert_eq!(res.stats.ended_by, "radius-unreachable", "{:?}", res.reason);
    assert_eq!(res.stats.iterations, 0);

    let free = GridMap::new(400, 300, 1.0, [0.0, 0.0], vec![false; 400 * 300]).unwrap();
    let (s, g) = (v2(30.0, 30.0), v2(370.0, 270.0));
    let first = plan(&free, s, g, &params(0)).unwrap();
    assert_eq!(first.stats.ended_by, "first-solution");
    let by_count = plan(
        &free,
        s,
        g,
        &PlannerParams {
            refine_iterations: 40,
            refine_time_s: Some(1e6),
            ..params(0)
        },
    )
    .unwrap();
    assert_eq!(by_count.stats.ended_by, "refine-iterations");
    assert_eq!(by_count.stats.iterations, first.stats.iterations + 40);
    let by_time = plan(
        &free,
        s,
        v2(90.0, 90.0),
        &PlannerParams {
            max_iterations: 200,
            refine_time_s: Some(0.1),
            ..params(0)
        },
    )
    .unwrap();
    assert!(by_time.success);
    assert_eq!(by_time.stats.ended_by, "refine-time");
    assert!(
        by_time.stats.iterations > 200,
        "{}",
        by_time.stats.iterations
    );
}

/// Maps where continuum-RRT*'s (x, y) tree stalls: the corridor must be entered with
/// a heading the tree's nodes near its mouth never have.
fn stall_maps() -> Vec<(&'static str, GridMap, Vec2, Vec2)> {
    vec![
        (
            "zig",
            carve(
                800,
                800,
                &[
                    (0.0, 600.0, 800.0, 800.0),
                    (500.0, 450.0, 800.0, 600.0),
                    (100.0, 300.0, 800.0, 450.0),
                    (100.0, 50.0, 140.0, 300.0),
                ],
            ),
            v2(100.0, 700.0),
            v2(120.0, 80.0),
        ),
        (
            "chimney",
            carve(
                900,
                600,
                &[(0.0, 0.0, 900.0, 200.0), (600.0, 200.0, 640.0, 560.0)],
            ),
            v2(850.0, 100.0),
            v2(620.0, 540.0),
        ),
    ]
}

#[test]
fn maps_where_the_tree_stalls_are_solved() {
    for (name, map, s, g) in stall_maps() {
        assert!(
            lattice_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R),
            "{name}"
        );
        // Without the fallback the tree spends all 20 000 iterations and fails.
        let old = plan(
            &map,
            s,
            g,
            &PlannerParams {
                fallback_after: 0,
                ..params(0)
            },
        )
        .unwrap();
        assert!(!old.success, "{name}");
        for seed in 0..3 {
            let res = plan(&map, s, g, &params(seed)).unwrap();
            assert_valid(&map, &res, s, g, &format!("{name} seed {seed}"));
        }
        let res = plan(&map, s, g, &params(0)).unwrap();
        assert_eq!(
            (res.stats.solver.as_str(), res.stats.ended_by.as_str()),
            ("lattice", "lattice")
        );
    }
}

#[test]
fn the_lattice_first_skips_the_tree_only_where_no_path_exists() {
    // `lattice_first` runs the checks after a stall before the tree. Where they prove
    // no path (the L-pocket), the plan fails with the same reason without sampling;
    // where the tree stalls (the stall maps) or finds its own path (a generated map
    // with no stall), the plan is the one without it, iterations and all.
    let first = |seed| PlannerParams {
        lattice_first: true,
        ..params(seed)
    };
    let (s, g) = (v2(100.0, 700.0), v2(650.0, 120.0));
    let pocket = l_pocket();
    let after = plan(&pocket, s, g, &params(0)).unwrap();
    let before = plan(&pocket, s, g, &first(0)).unwrap();
    assert_eq!(before.stats.ended_by, "turn-infeasible");
    assert_eq!(before.stats.iterations, 0);
    assert!(after.stats.iterations >= DEFAULT_FALLBACK_AFTER);
    assert_eq!(before.reason, after.reason);
    let mut cases: Vec<(GridMap, Vec2, Vec2)> = stall_maps()
        .into_iter()
        .map(|(_, m, s, g)| (m, s, g))
        .collect();
    let open = generated(400, 8, 3);
    let ends = (open.start.unwrap(), open.goal.unwrap());
    cases.push((open, ends.0, ends.1));
    let mut solvers = Vec::new();
    for (map, s, g) in &cases {
        for seed in 0..2 {
            let plain = plan(map, *s, *g, &params(seed)).unwrap();
            let early = plan(map, *s, *g, &first(seed)).unwrap();
            assert!(plain.success);
            assert_eq!(plain.to_json(false, false), early.to_json(false, false));
            solvers.push(plain.stats.solver);
        }
    }
    // Both kinds of plan were compared: taken from a stalled tree's lattice and the
    // tree's own.
    assert!(solvers.iter().any(|s| s == "lattice") && solvers.iter().any(|s| s == "tree"));
}

/// A generated `size`² map, start (20, 20), goal `size − 10` mm along both axes (the
/// issue's (990, 990) on 1000 × 1000 maps).
fn generated(size: usize, obstacles: usize, seed: u64) -> GridMap {
    let f = size as f64;
    generate_map(&MapGenParams {
        width: size,
        height: size,
        obstacles: Some(obstacles),
        start: Some(v2(20.0, 20.0)),
        goal: Some(v2(f - 10.0, f - 10.0)),
        radius: R,
        seed,
        ..Default::default()
    })
    .unwrap()
    .map
}

/// The planner succeeds wherever the oracle does, and every path it returns is valid.
fn cross_check(size: usize, obstacles: std::ops::Range<usize>, maps: u64, seeds: &[u64]) {
    let span = (obstacles.end - obstacles.start) as u64;
    let mut feasible = 0;
    for m in 0..maps {
        let map = generated(size, obstacles.start + (m * 7 % span) as usize, 500 + m);
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        let checker = CollisionChecker::new(&map);
        let oracle = lattice_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R);
        feasible += oracle as usize;
        for &seed in seeds {
            let res = plan_with_checker(&map, &checker, s, g, &params(seed)).unwrap();
            let what = format!("map {m} seed {seed}");
            if oracle {
                assert_valid(&map, &res, s, g, &what);
            } else if res.success {
                // The oracle keeps extra clearance; a path it misses must still be valid.
                assert_valid(&map, &res, s, g, &what);
            } else {
                assert!(
                    ["turn-infeasible", "radius-unreachable"]
                        .contains(&res.stats.ended_by.as_str()),
                    "{what}: {:?}",
                    res.reason
                );
            }
        }
    }
    assert!(feasible > 0, "no feasible map among {maps}");
}

#[test]
fn generated_maps_are_solved_wherever_the_oracle_solves_them() {
    cross_check(400, 8..16, 4, &[0, 1]);
}

#[test]
fn soak_generated_paper_style_maps() {
    if std::env::var("CRRT_SOAK").is_err() {
        return;
    }
    cross_check(1000, 15..41, 50, &[3, 5]);
}

/// The independent hybrid A* of `crrt_suite` gets known answers: the straight line on
/// a free map, nothing in the L-pocket, a path through the stall maps.
#[test]
fn the_independent_oracle_gets_known_answers() {
    let free = GridMap::new(400, 300, 1.0, [0.0, 0.0], vec![false; 400 * 300]).unwrap();
    let (s, g) = (v2(50.0, 150.0), v2(350.0, 150.0));
    let p = hybrid_astar_oracle(&free, s, g, DEFAULT_MIN_TURN_RADIUS, R, 8.0, 72).unwrap();
    assert!((p.length - 300.0).abs() < 1e-6, "{}", p.length);
    assert!(
        hybrid_astar_oracle(
            &l_pocket(),
            v2(100.0, 700.0),
            v2(650.0, 120.0),
            DEFAULT_MIN_TURN_RADIUS,
            R,
            8.0,
            72
        )
        .is_none()
    );
    for (name, map, s, g) in stall_maps() {
        let p = hybrid_astar_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R, 8.0, 72)
            .unwrap_or_else(|| panic!("{name}"));
        assert_eq!((p.points[0], *p.points.last().unwrap()), (s, g));
        assert!(path_clear(&map, &p.points, R), "{name}");
        assert!(p.length >= (g - s).norm(), "{name}");
    }
}

/// Length of `path` with each corner rounded by its fillet of radius `r_min` (what the
/// fillet smoother makes of it): each corner of turn α saves `r_min·(2·tan(α/2) − α)`.
fn filleted_length(path: &[Vec2], r_min: f64) -> f64 {
    let saved: f64 = crrt_suite::turns(path)
        .iter()
        .map(|&a| r_min * (2.0 * (0.5 * a).tan() - a))
        .sum();
    crrt_core::geom::polyline_length(path) - saved
}

/// Planner against the independent hybrid A* (`cell` mm × 360°/`headings` bins) on the
/// 50 paper-style maps, seeds 3 and 5: success on every map the oracle solves (asserted
/// when `assert` is set), length ratios and times printed.
fn against_the_independent_oracle(cell: f64, headings: usize, assert: bool) {
    use std::time::Instant;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            f64::NAN
        } else {
            v[v.len() / 2]
        }
    };
    let (mut poly, mut fil, mut t_oracle, mut t_plan) = (vec![], vec![], vec![], vec![]);
    let (mut feasible, mut runs, mut ok) = (0, 0, 0);
    for m in 0..50u64 {
        let map = generated(1000, 15 + (m * 7 % 26) as usize, 500 + m);
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        let checker = CollisionChecker::new(&map);
        let t = Instant::now();
        let oracle = hybrid_astar_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R, cell, headings);
        t_oracle.push(t.elapsed().as_secs_f64());
        feasible += oracle.is_some() as usize;
        for seed in [3u64, 5] {
            let t = Instant::now();
            let res = plan_with_checker(&map, &checker, s, g, &params(seed)).unwrap();
            t_plan.push(t.elapsed().as_secs_f64() * 1e3);
            let Some(o) = &oracle else {
                println!(
                    "map {m} seed {seed}: oracle none, planner {} {}",
                    res.success, res.stats.ended_by
                );
                continue;
            };
            runs += 1;
            ok += res.success as usize;
            if assert {
                assert_valid(&map, &res, s, g, &format!("map {m} seed {seed}"));
            }
            if res.success {
                poly.push(res.stats.path_length_mm / o.length);
                fil.push(filleted_length(&res.path, DEFAULT_MIN_TURN_RADIUS) / o.length);
            }
            println!(
                "map {m} seed {seed}: oracle {:.1} mm, planner {} {:.1} mm ({}) ratio {:.4}",
                o.length,
                res.success,
                res.stats.path_length_mm,
                res.stats.solver,
                res.stats.path_length_mm / o.length
            );
        }
    }
    println!(
        "oracle {cell} mm x {:.0}°: feasible {feasible}/50 (median {:.2} s a map); planner \
         successes {ok}/{runs}; length / oracle: polyline median {:.4} (max {:.4}), \
         filleted median {:.4} (max {:.4}); plan time median {:.3} ms",
        360.0 / headings as f64,
        median(t_oracle),
        median(poly.clone()),
        poly.iter().cloned().fold(0.0, f64::max),
        median(fil.clone()),
        fil.iter().cloned().fold(0.0, f64::max),
        median(t_plan)
    );
}

/// Issue 13's length goal against an independent reference (2 mm × 2° bins; minutes).
#[test]
fn soak_lengths_against_the_independent_oracle() {
    if std::env::var("CRRT_SOAK").is_err() {
        return;
    }
    against_the_independent_oracle(2.0, 180, true);
}

/// The same at 4 mm × 3°, printing only (BENCHMARKS.md).
#[test]
#[ignore]
fn report_independent_oracle_coarse() {
    against_the_independent_oracle(4.0, 120, false);
}

/// The figures of BENCHMARKS.md's "Curvature-limited planning" section (no assertions):
/// `cargo test --release --test feasibility -- --ignored --nocapture report`.
#[test]
#[ignore]
fn report_generated_paper_style_maps() {
    report(15..41);
}

/// The same on denser maps (40–99 obstacles), where the tree stalls more often.
#[test]
#[ignore]
fn report_generated_dense_maps() {
    report(40..100);
}

/// The shipped maps with their sidecars (start, goal, radius), seeds 0–3.
#[test]
#[ignore]
fn report_shipped_maps() {
    use std::time::Instant;
    for name in ["paper", "lab", "narrow", "bugtrap", "maze"] {
        let path = crrt_suite::shipped_map(&format!("{name}.png"));
        let map = crrt_core::map::load_map(&path, None).unwrap();
        let (s, g, r) = (map.start.unwrap(), map.goal.unwrap(), map.radius.unwrap());
        let checker = CollisionChecker::new(&map);
        for seed in 0..4 {
            for (label, fa) in [("default", DEFAULT_FALLBACK_AFTER), ("no fallback", 0)] {
                let p = PlannerParams {
                    seed,
                    radius: r,
                    fallback_after: fa,
                    ..Default::default()
                };
                let t = Instant::now();
                let res = plan_with_checker(&map, &checker, s, g, &p).unwrap();
                println!(
                    "{name} seed {seed} {label}: {} {:.2} ms {} iterations, {}, {}",
                    res.success,
                    t.elapsed().as_secs_f64() * 1e3,
                    res.stats.iterations,
                    res.stats.ended_by,
                    res.reason.unwrap_or_default()
                );
            }
        }
    }
}

fn report(obstacles: std::ops::Range<usize>) {
    let span = (obstacles.end - obstacles.start) as u64;
    use crrt_core::geom::polyline_length;
    use crrt_core::planner::{ClearanceField, Lattice, LatticeOutcome, TurnConstraint};
    use std::time::Instant;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            f64::NAN
        } else {
            v[v.len() / 2]
        }
    };
    let (mut t_new, mut t_old, mut t_angle, mut ratios) = (vec![], vec![], vec![], vec![]);
    let (mut feasible, mut ok_new, mut ok_old, mut runs_feasible) = (0, 0, 0, 0);
    let mut t_infeasible = vec![];
    let mut lattice_runs = 0;
    for m in 0..50u64 {
        let map = generated(1000, obstacles.start + (m * 7 % span) as usize, 500 + m);
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        let checker = CollisionChecker::new(&map);
        let oracle = lattice_oracle(&map, s, g, DEFAULT_MIN_TURN_RADIUS, R);
        feasible += oracle as usize;
        let field = ClearanceField::new(&map);
        let turn = params(0).turn_test().unwrap();
        let reference = match Lattice::new(&map, &field, &checker, turn, R, None)
            .with_weight(1.0)
            .search(s, g, false)
        {
            LatticeOutcome::Path(p) => Some(polyline_length(&p)),
            _ => None,
        };
        for seed in [3u64, 5] {
            let timed = |p: &PlannerParams| {
                let t = Instant::now();
                let r = plan_with_checker(&map, &checker, s, g, p).unwrap();
                (r, t.elapsed().as_secs_f64() * 1e3)
            };
            let (new, tn) = timed(&params(seed));
            // Without the map checks: the planner before the up-front check on every
            // map its tree solves before stalling.
            let (old, to) = timed(&PlannerParams {
                fallback_after: 0,
                ..params(seed)
            });
            let (_, ta) = timed(&PlannerParams {
                turn_constraint: TurnConstraint::Angle,
                ..params(seed)
            });
            t_new.push(tn);
            t_old.push(to);
            t_angle.push(ta);
            if oracle {
                runs_feasible += 1;
                ok_new += new.success as usize;
                ok_old += old.success as usize;
            } else if !new.success {
                t_infeasible.push(tn);
            }
            lattice_runs += (new.stats.solver == "lattice") as usize;
            if let (true, Some(l)) = (new.success, reference) {
                ratios.push(new.stats.path_length_mm / l);
            }
            println!(
                "map {m} seed {seed}: oracle {oracle} new {} {:.2} ms {} {} old {} {:.2} ms angle {:.2} ms ratio {:.4}",
                new.success,
                tn,
                new.stats.ended_by,
                new.stats.iterations,
                old.success,
                to,
                ta,
                reference.map_or(f64::NAN, |l| new.stats.path_length_mm / l)
            );
        }
    }
    println!(
        "feasible maps (oracle) {feasible}/50; successes on them: new {ok_new}/{runs_feasible}, \
         no map checks {ok_old}/{runs_feasible}; lattice solutions {lattice_runs}"
    );
    println!(
        "median time: new {:.3} ms, no map checks {:.3} ms, angle {:.3} ms; infeasible answers: median {:.1} ms, max {:.1} ms ({})",
        median(t_new.clone()),
        median(t_old.clone()),
        median(t_angle.clone()),
        median(t_infeasible.clone()),
        t_infeasible.iter().cloned().fold(0.0, f64::max),
        t_infeasible.len()
    );
    println!(
        "length / lattice A* length: median {:.4}, max {:.4} over {} runs",
        median(ratios.clone()),
        ratios.iter().cloned().fold(0.0, f64::max),
        ratios.len()
    );
}

/// The up-front radius check on the 15–40 maps: how often the cheap check connects at
/// each cell size (a share of the body radius), its time (mean of 10 runs; median and
/// max over maps) against the full distance transform and flood fill.
#[test]
#[ignore]
fn report_up_front_radius_check() {
    use crrt_core::planner::{ClearanceField, radius_connected_with};
    use std::time::Instant;
    for share in [0.25, 0.5, 1.0] {
        let (mut ok, mut ts, mut te) = (0, vec![], vec![]);
        for m in 0..50u64 {
            let map = generated(1000, 15 + (m * 7 % 26) as usize, 500 + m);
            let (s, g) = (map.start.unwrap(), map.goal.unwrap());
            let checker = CollisionChecker::new(&map);
            let t = Instant::now();
            let mut c = false;
            for _ in 0..10 {
                c = radius_connected_with(&map, &checker, s, g, R, share, 20_000);
            }
            ts.push(t.elapsed().as_secs_f64() * 1e2);
            ok += c as usize;
            let t = Instant::now();
            let f = ClearanceField::new(&map);
            let _ = f.radius_reach(s, g, R);
            te.push(t.elapsed().as_secs_f64() * 1e3);
        }
        ts.sort_by(f64::total_cmp);
        te.sort_by(f64::total_cmp);
        println!(
            "share {share}: connected {ok}/50, time median {:.3} ms max {:.3} ms; edt+fill median {:.1} ms",
            ts[25], ts[49], te[25]
        );
    }
}

/// Plan time with and without the map checks on the 15–40 maps, seeds 3 and 5: per run
/// the fastest of 5 repetitions (the two settings alternate), median over runs.
#[test]
#[ignore]
fn report_plan_time_with_and_without_map_checks() {
    use std::time::Instant;
    let (mut with, mut without) = (vec![], vec![]);
    for m in 0..50u64 {
        let map = generated(1000, 15 + (m * 7 % 26) as usize, 500 + m);
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        let checker = CollisionChecker::new(&map);
        for seed in [3u64, 5] {
            let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
            for _ in 0..5 {
                for (fa, best) in [(DEFAULT_FALLBACK_AFTER, &mut a), (0, &mut b)] {
                    let p = PlannerParams {
                        fallback_after: fa,
                        ..params(seed)
                    };
                    let t = Instant::now();
                    let r = plan_with_checker(&map, &checker, s, g, &p).unwrap();
                    *best = best.min(t.elapsed().as_secs_f64() * 1e3);
                    assert!(r.success);
                }
            }
            with.push(a);
            without.push(b);
        }
    }
    let ratios: Vec<f64> = with.iter().zip(&without).map(|(a, b)| a / b).collect();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "median plan time: with map checks {:.3} ms, without {:.3} ms; median per-run ratio {:.3}",
        median(with),
        median(without),
        median(ratios)
    );
}

/// Times and answers on the hand-made maps, seeds 0–3 (BENCHMARKS.md).
#[test]
#[ignore]
fn report_hand_made_maps() {
    use std::time::Instant;
    let mut maps = vec![
        ("L-pocket", l_pocket(), v2(100.0, 700.0), v2(650.0, 120.0)),
        ("gap", narrow_gap(), v2(50.0, 150.5), v2(550.0, 150.5)),
    ];
    maps.extend(stall_maps());
    for (name, map, s, g) in maps {
        let checker = CollisionChecker::new(&map);
        for seed in 0..4 {
            for (label, fa) in [("default", DEFAULT_FALLBACK_AFTER), ("no map checks", 0)] {
                let p = PlannerParams {
                    fallback_after: fa,
                    ..params(seed)
                };
                let t = Instant::now();
                let res = plan_with_checker(&map, &checker, s, g, &p).unwrap();
                println!(
                    "{name} seed {seed} {label}: {} {:.2} ms, {} iterations, {} {}",
                    res.success,
                    t.elapsed().as_secs_f64() * 1e3,
                    res.stats.iterations,
                    res.stats.ended_by,
                    res.stats.solver
                );
            }
        }
    }
}

#[test]
fn one_distance_transform_serves_every_plan_and_lattice_on_a_map() {
    // A stalled tree's lattice (the zig map), a turn-infeasible answer (the L-pocket)
    // and the open lattice, each planned on one shared `Distances` after other plans
    // used it: the same results as planning afresh.
    use crrt_core::planner::{
        Distances, OpenCosts, open_lattice, open_lattice_with, plan_with_distances,
    };
    let zig = stall_maps().swap_remove(0);
    let cases = [
        (zig.1, zig.2, zig.3),
        (l_pocket(), v2(100.0, 700.0), v2(650.0, 120.0)),
    ];
    for (map, s, g) in cases {
        let checker = CollisionChecker::new(&map);
        let shared = Distances::new();
        for seed in 0..2 {
            let alone = plan_with_checker(&map, &checker, s, g, &params(seed)).unwrap();
            let with = plan_with_distances(&map, &checker, s, g, &params(seed), &|| false, &shared)
                .unwrap();
            assert_eq!(alone.to_json(false, false), with.to_json(false, false));
        }
        let room = |p: Vec2| checker.clearance(p, 1e3);
        let costs = OpenCosts::default();
        let alone = open_lattice(&map, &checker, s, g, &params(0), &costs, &room).unwrap();
        let with =
            open_lattice_with(&map, &checker, s, g, &params(0), &costs, &room, &shared).unwrap();
        assert_eq!(alone.to_json(false, false), with.to_json(false, false));
    }
}

#[test]
fn generated_maps_with_a_turning_radius_admit_a_path_with_such_turns() {
    // 300 x 300 mm maps of 15 obstacles for a 10 mm body: seeds 5, 7 and 17 drawn for
    // the radius alone admit no path with turns of R_min (the planner says so), drawn
    // with `min_turn_radius` R_min they do, and the planner's path passes every check.
    let base = MapGenParams {
        width: 300,
        height: 300,
        obstacles: Some(15),
        radius: R,
        ..MapGenParams::default()
    };
    for seed in [5, 7, 17] {
        let radius_only = generate_map(&MapGenParams {
            seed,
            ..base.clone()
        })
        .unwrap();
        let map = &radius_only.map;
        let (s, g) = (map.start.unwrap(), map.goal.unwrap());
        let res = plan(map, s, g, &params(0)).unwrap();
        assert_eq!(res.stats.ended_by, "turn-infeasible", "seed {seed}");
        let turning = generate_map(&MapGenParams {
            seed,
            min_turn_radius: Some(DEFAULT_MIN_TURN_RADIUS),
            ..base.clone()
        })
        .unwrap();
        assert!(turning.attempts > radius_only.attempts, "seed {seed}");
        let map = &turning.map;
        assert_eq!((map.start, map.goal), (Some(s), Some(g)));
        for run in 0..2 {
            let res = plan(map, s, g, &params(run)).unwrap();
            assert_valid(map, &res, s, g, &format!("seed {seed}, planner seed {run}"));
        }
    }
    // A turning radius must be a positive number of mm.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = generate_map(&MapGenParams {
            min_turn_radius: Some(bad),
            ..base.clone()
        })
        .unwrap_err();
        assert!(err.to_string().contains("min_turn_radius"), "{err}");
    }
}
