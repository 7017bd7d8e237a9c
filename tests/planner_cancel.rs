//! The planner's cancel hook (`plan_with_hooks`): a hook that never fires changes
//! nothing, one that fires stops the search at that poll with `CrrtError::Interrupted`.

use std::cell::Cell;

use crrt_core::CrrtError;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::map::GridMap;
use crrt_core::planner::{
    CANCEL_POLL_ITERATIONS, PlannerParams, plan_with_checker, plan_with_hooks,
};

/// A 600 x 300 mm map split by a wall at x in [280, 320) with one 80 mm gap at y in [200, 280).
fn gap_map() -> GridMap {
    let (w, h) = (600, 300);
    let mut occ = vec![false; w * h];
    for yb in (0..h).filter(|y| !(200..280).contains(y)) {
        for col in 280..320 {
            occ[(h - 1 - yb) * w + col] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
}

#[test]
fn a_hook_that_never_fires_changes_nothing() {
    let map = gap_map();
    let checker = CollisionChecker::new(&map);
    let (s, g) = (v2(50.0, 50.0), v2(550.0, 50.0));
    let polls = Cell::new(0usize);
    let hook = || {
        polls.set(polls.get() + 1);
        false
    };
    for refine_iterations in [0, 2000] {
        let params = PlannerParams {
            seed: 4,
            refine_iterations,
            ..Default::default()
        };
        let plain = plan_with_checker(&map, &checker, s, g, &params).unwrap();
        polls.set(0);
        let hooked = plan_with_hooks(&map, &checker, s, g, &params, &hook).unwrap();
        assert!(plain.success);
        assert_eq!(hooked.to_json(false, true), plain.to_json(false, true));
        // Polled before iterations 0, 256, 512, ... and once more at the end.
        let iterations = plain.stats.iterations;
        assert_eq!(
            polls.get(),
            iterations.div_ceil(CANCEL_POLL_ITERATIONS) + 1,
            "polls for {iterations} iterations"
        );
    }
}

#[test]
fn a_hook_that_fires_stops_the_search_at_that_poll() {
    // Refinement asks for 1e6 iterations after the first solution; the hook fires at
    // its fifth poll, i.e. after 4 * CANCEL_POLL_ITERATIONS iterations.
    let map = gap_map();
    let checker = CollisionChecker::new(&map);
    let params = PlannerParams {
        refine_iterations: 1_000_000,
        ..Default::default()
    };
    let polls = Cell::new(0usize);
    let fire_at = 5;
    let hook = || {
        polls.set(polls.get() + 1);
        polls.get() >= fire_at
    };
    let (s, g) = (v2(50.0, 50.0), v2(550.0, 50.0));
    let e = plan_with_hooks(&map, &checker, s, g, &params, &hook).unwrap_err();
    assert!(matches!(e, CrrtError::Interrupted), "{e}");
    assert_eq!(polls.get(), fire_at);
    // A hook that fires at once stops even a search that would need no iteration.
    let e = plan_with_hooks(&map, &checker, s, v2(60.0, 50.0), &params, &|| true).unwrap_err();
    assert!(matches!(e, CrrtError::Interrupted), "{e}");
}
