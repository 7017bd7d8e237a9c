//! One plan → smooth → track round: its planning map, the plan, the push, the smoothing
//! and the screening track.

use super::*;

#[derive(Clone, Copy)]
pub(super) struct RoundHooks<'a> {
    pub(super) on_stage: &'a dyn Fn(Stage),
    pub(super) progress: &'a dyn Fn(usize, usize) -> bool,
    pub(super) cancel: &'a dyn Fn() -> bool,
    /// The real map's room and the clearance beyond the radius to push the path toward.
    pub(super) room: Option<(&'a RoomMap, f64)>,
}

/// One plan → smooth → track round on a planning map (`grown`) and the real map.
pub(super) struct Round {
    pub(super) plan: PlanResult,
    pub(super) smooth: SmoothResult,
    pub(super) traj: Trajectory,
    /// The screening track ([`screen`]); [`finish`] tracks the kept round in full.
    pub(super) track: TrackResult,
    pub(super) extra: f64,
    /// Largest distance (mm) a path node was pushed ([`widen_path`]); 0 if none.
    pub(super) pushed: f64,
    /// The planned (optimised) path before any push.
    pub(super) planned: Vec<Vec2>,
    /// Its turning radius as a multiple of the job's ([`SafetyParams::turn_radii`]).
    pub(super) turn_factor: f64,
    /// The margin (mm) of the field it planned on, before any raise near contacts.
    pub(super) margin: f64,
}

/// How a round ended without a track.
pub(super) enum Missed {
    /// No path on the planning map.
    NoPath(PlanResult),
    /// A path, but no clear curve along it.
    NoCurve(PlanResult, String),
}

/// A planning map: the map a round plans and smooths on (the real map's obstacles and
/// border grown by a field), its checker, and its distance transform once computed.
pub(super) struct Grown {
    pub(super) map: GridMap,
    pub(super) checker: CollisionChecker,
    pub(super) distances: Distances,
}

/// Where a round plans: a planning map, its checker and its distances.
#[derive(Clone, Copy)]
pub(super) struct Planning<'a> {
    pub(super) map: &'a GridMap,
    pub(super) checker: &'a CollisionChecker,
    pub(super) distances: &'a Distances,
}

impl<'a> From<&'a Grown> for Planning<'a> {
    fn from(g: &'a Grown) -> Self {
        Planning {
            map: &g.map,
            checker: &g.checker,
            distances: &g.distances,
        }
    }
}

/// Which field a planning map was grown from, where several turning radii share it:
/// the initial field, or the initial field with another margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Pristine {
    Initial,
    Margin(f64),
}

/// The planning maps of the fields every turning radius starts from (the initial field
/// and its halved margins), grown once and shared by the radii that plan on them.
#[derive(Default)]
pub(super) struct SharedGrown {
    pub(super) slots: std::sync::Mutex<Vec<(Pristine, Arc<GrownSlot>)>>,
}

/// One shared planning map, grown by the first radius that asks for it.
pub(super) type GrownSlot = std::sync::Mutex<Option<Arc<Grown>>>;

impl SharedGrown {
    /// The planning map of `field` (grown from `key`): the shared one, grown here by
    /// the first radius that asks (another asking meanwhile waits for it).
    pub(super) fn get(
        &self,
        key: Pristine,
        field: &ClearanceField,
        map: &GridMap,
    ) -> Result<Arc<Grown>> {
        let slot = {
            let mut slots = self.slots.lock().unwrap_or_else(|e| e.into_inner());
            match slots.iter().find(|(k, _)| *k == key) {
                Some((_, s)) => Arc::clone(s),
                None => {
                    let s: Arc<GrownSlot> = Arc::default();
                    slots.push((key, Arc::clone(&s)));
                    s
                }
            }
        };
        let mut g = slot.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(g) = &*g {
            return Ok(Arc::clone(g));
        }
        let grown = Arc::new(grow(field, map)?);
        *g = Some(Arc::clone(&grown));
        Ok(grown)
    }
}

/// The planning map of `field` on `map`.
pub(super) fn grow(field: &ClearanceField, map: &GridMap) -> Result<Grown> {
    let grown = field.grow(map)?;
    let checker = CollisionChecker::new(&grown);
    Ok(Grown {
        map: grown,
        checker,
        distances: Distances::new(),
    })
}

pub(super) fn round(
    job: &Job<'_>,
    at: Planning<'_>,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
    again: Option<(&Round, &Deviations)>,
) -> Result<std::result::Result<Round, Missed>> {
    let plan = match again {
        Some((r, _)) => r.plan.clone(),
        None => {
            (hooks.on_stage)(Stage::Plan);
            plan_with_distances(
                at.map,
                at.checker,
                job.start,
                job.goal,
                &plan_params,
                hooks.cancel,
                at.distances,
            )?
        }
    };
    round_on(job, at.checker, plan_params, extra, hooks, again, plan)
}

/// A round on the [`open_lattice`](crate::planner::open_lattice)'s path
/// ([`OpenCosts::default`]) on the planning map (`at`), its clearance cost read from
/// the real map's room (`hooks.room`, without which there is no such round): the
/// lattice keeps to open space and changes curvature rarely where the tree's shortest
/// path may thread the body through clutter.
/// `None` when the lattice finds no path or no clear curve along it, and for paths of a
/// turn test other than `curvature` (the lattice plans only those).
pub(super) fn open_round(
    job: &Job<'_>,
    at: Planning<'_>,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
) -> Result<Option<Round>> {
    let curvature = plan_params
        .turn_test()
        .is_some_and(|t| t.kind == TurnConstraint::Curvature);
    let Some((room, _)) = hooks.room.filter(|_| curvature) else {
        return Ok(None);
    };
    (hooks.on_stage)(Stage::Plan);
    let plan = open_lattice_with(
        at.map,
        at.checker,
        job.start,
        job.goal,
        &plan_params,
        &OpenCosts::default(),
        &|p| room.clearance(p),
        at.distances,
    )?;
    Ok(round_on(job, at.checker, plan_params, extra, hooks, None, plan)?.ok())
}

/// The rest of a round from its plan: push, smooth, track.
pub(super) fn round_on(
    job: &Job<'_>,
    grown_checker: &CollisionChecker,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
    again: Option<(&Round, &Deviations)>,
    plan: PlanResult,
) -> Result<std::result::Result<Round, Missed>> {
    if !plan.success {
        return Ok(Err(Missed::NoPath(plan)));
    }
    let optimised = match again {
        Some((r, _)) => r.planned.clone(),
        None => plan.path.clone(),
    };
    let smooth_params = SmoothParams {
        radius: plan_params.radius,
        ..job.smooth.clone()
    };
    let mut plan = plan;
    let mut pushed = 0.0;
    let mut planned = None;
    // Only for the `curvature` test: its fillet curve is what widen_path's cost
    // measures (the B-spline the `angle` test's paths get rounds corners its own way).
    let turn = plan_params
        .turn_test()
        .filter(|t| t.kind == TurnConstraint::Curvature);
    if let (Some((room, target)), Some(turn)) = (hooks.room, turn) {
        let keep = Keep {
            checker: grown_checker,
            radius: plan_params.radius,
            turn: Some(turn),
            start_dir: plan_params.start_heading.map(|h| v2(h.cos(), h.sin())),
        };
        let target = plan_params.radius + target;
        match again {
            Some((r, dev)) => {
                // The same (pushed) path again, charged where the body touched.
                let body_target = job.planner.radius + SAFETY_MM;
                let w = widen_path_body(
                    &plan.path,
                    room,
                    target,
                    TURN_WEIGHT,
                    &keep,
                    dev,
                    body_target,
                );
                if w.max_move_mm <= 0.0 {
                    return Ok(Err(Missed::NoCurve(plan, "nothing to push".into())));
                }
                plan.path = w.path;
                pushed = plan
                    .path
                    .iter()
                    .zip(&r.planned)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max);
            }
            None => {
                let w = widen_path(&plan.path, room, target, TURN_WEIGHT, &keep);
                if w.max_move_mm > 0.0 {
                    pushed = w.max_move_mm;
                    planned = Some(std::mem::replace(&mut plan.path, w.path));
                }
            }
        }
    } else if again.is_some() {
        return Ok(Err(Missed::NoCurve(plan, "nothing to push".into())));
    }
    (hooks.on_stage)(Stage::Smooth);
    let smooth = loop {
        match smooth_path(&plan.path, grown_checker, &smooth_params) {
            Ok((_, s)) => break s,
            Err(e) if !e.is_input_error() && !matches!(e, CrrtError::Interrupted) => {
                // No clear curve along the pushed path: the planned one, if it was pushed.
                match planned.take() {
                    Some(p) => {
                        plan.path = p;
                        pushed = 0.0;
                    }
                    None => return Ok(Err(Missed::NoCurve(plan, e.to_string()))),
                }
            }
            Err(e) => return Err(e),
        }
    };
    if pushed > 0.0 {
        plan.stats.path_length_mm = polyline_length(&plan.path);
        plan.stats.max_turn_rad = max_turn(&plan.path);
    }
    let traj = Trajectory::from_smooth_result(&smooth)?;
    let robot = Robot {
        body_radius: job.planner.radius,
        ..job.robot.clone()
    };
    (hooks.on_stage)(Stage::Track);
    let track = screen(&traj, job.checker, &robot, &job.track, hooks.progress)?;
    Ok(Ok(Round {
        plan,
        smooth,
        traj,
        track,
        extra,
        pushed,
        planned: optimised,
        turn_factor: 1.0,
        margin: extra,
    }))
}
