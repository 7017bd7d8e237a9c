use super::*;
use crate::map::{MapGenParams, generate_map};
use crate::planner::PlannerParams;
use crate::smooth::{SmoothMethod, SmoothParams};
use crate::track::TrackParams;

/// `crrt bench safety --seed 1`'s map of seed `seed` (with `obstacles` obstacles), run
/// as the bench runs it with `safety`, with `helpers` threads besides this one running
/// the jobs, calling `on_stage` as the caller's thread's rounds' stages start.
fn bench_map_with(
    seed: u64,
    obstacles: usize,
    helpers: usize,
    safety: &SafetyParams,
    on_stage: &dyn Fn(Stage),
) -> SafeRun {
    let map = generate_map(&MapGenParams {
        width: 1000,
        height: 1000,
        resolution: 1.0,
        obstacles: Some(obstacles),
        start: Some(v2(20.0, 20.0)),
        goal: Some(v2(990.0, 990.0)),
        radius: 10.0,
        min_turn_radius: None,
        seed,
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
            timings: false,
            seed,
            ..TrackParams::default()
        },
    };
    let room = RoomMap::new(&map);
    let hooks = RoundHooks {
        on_stage,
        progress: &|_, _| true,
        cancel: &|| false,
        room: Some((&room, safety.room)),
    };
    ramped_on(&job, safety, &hooks, helpers, Choice::Full)
        .unwrap()
        .0
}

#[test]
fn radii_taken_by_two_threads_or_on_a_pool_worker_give_the_result_of_trying_them_in_turn() {
    // Map seed 14 (39 obstacles): no round at any turning radius is good, so every
    // radius runs and then every start heading (two calls of `Radii::run`). With a
    // helper the jobs are spread over two threads as each frees up (which thread runs
    // which depends on the timing); the rounds must be appended in the order of the
    // jobs all the same.
    //
    // On a rayon worker (as `crrt bench tracking` runs whole runs, several at once) no
    // helper is spawned: the worker would block until its helper ends, while the
    // helper's tracks wait for the pool's workers (it hung so with both workers
    // blocked). Every job then runs on the caller's thread, whose stages the caller's
    // hook sees: as many as with no helper, more than with one off the pool.
    use std::sync::atomic::AtomicUsize;
    let run = |helpers: usize| {
        let stages = AtomicUsize::new(0);
        let count = |_: Stage| {
            stages.fetch_add(1, Ordering::Relaxed);
        };
        let run = bench_map_with(14, 39, helpers, &SafetyParams::default(), &count);
        (run, stages.into_inner())
    };
    let ((alone, stages_alone), (two, stages_two)) = (run(0), run(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (pooled, stages_pooled) = pool.install(|| run(1));
    assert_eq!(stages_pooled, stages_alone);
    assert!(stages_two < stages_alone, "{stages_two} of {stages_alone}");
    assert_eq!(pooled.notes, alone.notes);
    // The kept round is a start heading's, after the four radii's rounds.
    assert!(
        alone
            .notes
            .iter()
            .any(|n| n.contains("plans with start heading")),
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
    assert_eq!(tracked(&alone), tracked(&pooled));
}

#[test]
fn no_start_heading_is_tried_at_a_radius_that_planned_no_round_with_the_heading_free() {
    // `crrt bench safety --seed 401`'s map 7 (map seed 408, 28 obstacles): no round at
    // any radius is good, and at 1.5 × R_min (the start headings' radius) no path keeps
    // the field even with the heading free, so the start headings' rounds, which could
    // only plan fewer paths, are not run: the same plans as without them. Map seed 14
    // (see above), whose 1.5 × R_min rounds did plan, runs them: more plans.
    use std::cell::Cell;
    let plans = |seed: u64, obstacles: usize, safety: &SafetyParams| {
        let n = Cell::new(0);
        let run = bench_map_with(seed, obstacles, 0, safety, &|s| {
            if s == Stage::Plan {
                n.set(n.get() + 1);
            }
        });
        (run, n.get())
    };
    // (Every later pass is tried here whatever the track touches: map 408's best
    // track touches along most of the curve, see the next test.)
    let all = SafetyParams {
        later_passes_max_touching: 1.0,
        ..SafetyParams::default()
    };
    let none = SafetyParams {
        start_headings: vec![],
        ..all.clone()
    };
    let (with, n_with) = plans(408, 28, &all);
    let (without, n_without) = plans(408, 28, &none);
    assert_eq!(n_with, n_without);
    assert_eq!((with.rounds, with.chosen), (without.rounds, without.chosen));
    assert!(!with.track.as_ref().unwrap().summary.safe);
    // The default gives up after the turning radii's rounds there: it plans as the
    // quick effort does, fewer times than trying every pass, and keeps the same track.
    let (cut, n_cut) = plans(408, 28, &SafetyParams::default());
    let (quick, n_quick) = plans(408, 28, &Effort::Quick.apply(SafetyParams::default()));
    let t = &cut.track.as_ref().unwrap().summary;
    assert!(
        10 * t.colliding_steps > 4 * t.steps,
        "{} of {}",
        t.colliding_steps,
        t.steps
    );
    assert!(
        n_cut == n_quick && n_cut < n_with,
        "{n_cut} {n_quick} {n_with}"
    );
    let tracked = |r: &SafeRun| r.track.as_ref().unwrap().to_json();
    assert_eq!(tracked(&cut), tracked(&quick));
    let note = format!(
        "touches at {} of its {} steps, and every round's at more than 40 % of them; the \
         later passes",
        t.colliding_steps, t.steps
    );
    assert!(
        cut.notes.iter().any(|n| n.contains(&note)),
        "{:?}",
        cut.notes
    );
    assert!(!quick.notes.iter().any(|n| n.contains("later passes")));
    // A share of exactly its touching steps' would try them.
    let share = t.colliding_steps as f64 / t.steps as f64;
    assert!(later_passes_may_help(t, share) && !later_passes_may_help(t, share - 1e-9));
    let (_, n_with) = plans(14, 39, &SafetyParams::default());
    let (_, n_without) = plans(14, 39, &none);
    assert!(n_with > n_without, "{n_with} {n_without}");
}

#[test]
fn shares_of_touching_steps_outside_0_to_1_are_refused() {
    for bad in [-0.1, 1.5, f64::NAN] {
        let e = SafetyParams {
            later_passes_max_touching: bad,
            ..SafetyParams::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("`later_passes_max_touching`"), "{bad}: {e}");
    }
    for ok in [0.0, 0.5, 1.0] {
        SafetyParams {
            later_passes_max_touching: ok,
            ..SafetyParams::default()
        }
        .validate()
        .unwrap();
    }
}

#[test]
fn the_quick_effort_turns_off_every_pass_after_the_turning_radii_and_full_none() {
    let d = SafetyParams::default();
    assert_eq!(Effort::Full.apply(d.clone()), d);
    let quick = Effort::Quick.apply(d.clone());
    assert!(quick.start_headings.is_empty() && !quick.around_contacts && !quick.shape);
    assert_eq!((quick.long_ramp, quick.low_tip_weight), (None, None));
    // The rounds themselves are the full effort's.
    let rounds = SafetyParams {
        start_headings: d.start_headings.clone(),
        around_contacts: d.around_contacts,
        long_ramp: d.long_ramp,
        low_tip_weight: d.low_tip_weight,
        shape: true,
        ..quick.clone()
    };
    assert_eq!(rounds, d);
    // The exhaustive effort is the full one without giving up.
    let all = Effort::Exhaustive.apply(d.clone());
    assert_eq!(all.later_passes_max_touching, 1.0);
    assert_eq!(
        SafetyParams {
            later_passes_max_touching: d.later_passes_max_touching,
            ..all
        },
        d
    );
    for e in [Effort::Full, Effort::Quick, Effort::Exhaustive] {
        assert_eq!(e.name().parse::<Effort>().unwrap(), e);
    }
    let err = "fast".parse::<Effort>().unwrap_err().to_string();
    assert!(
        err.contains("effort") && err.contains("fast") && err.contains("exhaustive"),
        "{err}"
    );
}

#[test]
fn the_notes_name_the_later_passes_that_are_on() {
    let d = SafetyParams::default();
    assert_eq!(
        d.later_passes_named(),
        "start headings, longer ramp, curve shaping"
    );
    let all = SafetyParams {
        around_contacts: true,
        low_tip_weight: Some(LOW_TIP_WEIGHT),
        ..d.clone()
    };
    assert_eq!(
        all.later_passes_named(),
        "start headings, routes around the contacts, longer ramp, lower tip weight, \
         curve shaping"
    );
    assert_eq!(Effort::Quick.apply(d).later_passes_named(), "");
}
