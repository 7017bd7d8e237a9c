use super::*;
use crate::map::{MapGenParams, generate_map};
use crate::planner::PlannerParams;
use crate::smooth::{SmoothMethod, SmoothParams};
use crate::track::TrackParams;

/// `crrt bench safety --seed 1`'s map 8 (map seed 9, 20 obstacles), run as the bench
/// runs it, with `helpers` threads besides this one running turning radii.
fn bench_map_9(helpers: usize) -> SafeRun {
    let map = generate_map(&MapGenParams {
        width: 1000,
        height: 1000,
        resolution: 1.0,
        obstacles: Some(20),
        start: Some(v2(20.0, 20.0)),
        goal: Some(v2(990.0, 990.0)),
        radius: 10.0,
        seed: 9,
    })
    .unwrap()
    .map;
    let checker = CollisionChecker::new(&map);
    let job = Job {
        map: &map,
        checker: &checker,
        start: v2(20.0, 20.0),
        goal: v2(990.0, 990.0),
        planner: PlannerParams {
            radius: 10.0,
            seed: 9,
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
            timings: false,
            seed: 9,
            ..TrackParams::default()
        },
    };
    let safety = SafetyParams::default();
    let room = RoomMap::new(&map);
    let hooks = RoundHooks {
        on_stage: &|_| {},
        progress: &|_, _| true,
        cancel: &|| false,
        room: Some((&room, safety.room)),
    };
    ramped_on(&job, &safety, &hooks, helpers).unwrap()
}

#[test]
fn radii_taken_by_two_threads_give_the_result_of_trying_them_in_turn() {
    // Map seed 9: no round at R_min, 2 or 1.5 R_min is good, the first round at 3 R_min
    // is. With a helper the four radii are spread over two threads as each frees up
    // (which thread runs 3 R_min depends on the timing); the rounds must be appended
    // in the order of the factors all the same.
    let (alone, two) = (bench_map_9(0), bench_map_9(1));
    assert!(
        alone.notes.iter().any(|n| n.contains("(3 x the")),
        "{:?}",
        alone.notes
    );
    assert_eq!((alone.rounds, alone.chosen), (two.rounds, two.chosen));
    assert_eq!(alone.notes, two.notes);
    assert_eq!(
        alone.plan.to_json(false, false),
        two.plan.to_json(false, false)
    );
    let tracked = |r: &SafeRun| r.track.as_ref().unwrap().to_json();
    assert_eq!(tracked(&alone), tracked(&two));
    assert!(alone.track.as_ref().unwrap().summary.safe);
}
