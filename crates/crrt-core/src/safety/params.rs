//! The safety policy's parameters ([`SafetyParams`]) and their checks.

use super::*;

/// How the main job chooses the clearance it plans with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Strategy {
    /// Body radius + `margin` everywhere; if no path keeps it, the bare radius
    /// everywhere (the policy before whole-body safety). One round.
    Uniform,
    /// A [`ClearanceField`] ramped from the endpoints, raised near contacts over up to
    /// `rounds` further rounds.
    #[default]
    Ramped,
}

/// How far a `Ramped` run goes on a map whose first rounds leave the body touching
/// (`crrt run --effort`, Python's `effort=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Effort {
    /// Every step of the [module docs](super) (the default: the one that keeps the
    /// body clear on the most maps), steps 8–12 where
    /// [`SafetyParams::later_passes_max_touching`] lets them run.
    #[default]
    Full,
    /// Steps 1–7 only: the rounds at every turning radius, without the start
    /// headings, the longer ramp and the curve shaping (and the routes around the
    /// contacts and the lower tip weight, which are off by default). Where the first
    /// rounds find a track safe within the bound (most maps) the result is the same as
    /// `Full`'s; where they do not, the run ends sooner with fewer maps made safe
    /// (BENCHMARKS.md, "A quick effort").
    Quick,
    /// `Full` without giving up: steps 8–12 on every map whose rounds leave no good
    /// track, whatever that track touches ([`SafetyParams::later_passes_max_touching`]
    /// set to 1). On the bench's maps it made no more maps safe than `Full` and took
    /// 1.9–6.2 s where `Full` gives up in 0.4–2.0 s (BENCHMARKS.md, "Giving up sooner
    /// where the body touches along most of the curve").
    Exhaustive,
}

impl Effort {
    /// The CLI/JSON name (what [`FromStr`](std::str::FromStr) parses).
    pub fn name(self) -> &'static str {
        match self {
            Effort::Full => "full",
            Effort::Quick => "quick",
            Effort::Exhaustive => "exhaustive",
        }
    }

    /// `params` with the steps this effort leaves out turned off.
    pub fn apply(self, params: SafetyParams) -> SafetyParams {
        match self {
            Effort::Full => params,
            Effort::Quick => SafetyParams {
                // (Moot without the passes it gates; kept as given for the report.)
                later_passes_max_touching: params.later_passes_max_touching,
                ..params.without_later_passes()
            },
            Effort::Exhaustive => SafetyParams {
                later_passes_max_touching: 1.0,
                ..params
            },
        }
    }
}

impl std::str::FromStr for Effort {
    type Err = CrrtError;
    fn from_str(s: &str) -> Result<Self> {
        [Effort::Full, Effort::Quick, Effort::Exhaustive]
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| {
                CrrtError::param(
                    "effort",
                    format!("unknown `{s}` (expected full, quick or exhaustive)"),
                )
            })
    }
}

/// Parameters of [`plan_smooth_track`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SafetyParams {
    /// The policy.
    pub strategy: Strategy,
    /// Clearance (mm) asked beyond the body radius where the map has room.
    pub margin: f64,
    /// Distance (mm) from the start and the goal within which no margin is asked.
    pub hold: f64,
    /// Length (mm) over which the margin ramps up beyond `hold`.
    pub ramp: f64,
    /// Further plan–smooth–track rounds after touching tracks, at each turning radius
    /// of `turn_radii` (0: one round per radius). Default 1: on the three bench sets
    /// of BENCHMARKS.md, "Whole-body safety", 3 (the default before the turning
    /// radii) made no further map safe and cost time.
    pub rounds: usize,
    /// Path-error bound (% of the robot length) a track must keep to be accepted
    /// without looking further (the paper's best physical figure, 2.51 %).
    pub max_e_path_pct: f64,
    /// Clearance (mm) beyond the body radius toward which every `Ramped` round pushes
    /// the planned path's nodes where the map has room ([`widen_path`]); 0 turns it
    /// off.
    pub room: f64,
    /// Turning radii of the `Ramped` rounds as multiples (each at least 1) of the
    /// job's `min_turn_radius`, in the order tried while no round is safe within the
    /// path-error bound (the `curvature` turn test only; other tests plan with the
    /// first). Default [`TURN_RADIUS_FACTORS`].
    pub turn_radii: Vec<f64>,
    /// Whether each turning radius's first touching `Ramped` round is followed by a
    /// round on the [`open_lattice`](crate::planner::open_lattice)'s path (curvature
    /// test only). Default on: on the three bench sets of BENCHMARKS.md, "Whole-body
    /// safety", 55 safe runs of 60 with it, 51 without (at ba7d765).
    pub open_lattice: bool,
    /// Start headings for the planner (its first edge respects them), as turns (rad,
    /// counter-clockwise positive) of the start heading of the first round's curve,
    /// tried after every turning radius of `turn_radii` while no round is
    /// safe within the path-error bound: each a radius's ramped rounds of its own, at
    /// `start_heading_turn` (curvature test, and only when the job leaves the start
    /// heading free). Default [`START_HEADING_OFFSETS`]; empty turns them off.
    pub start_headings: Vec<f64>,
    /// Turning radius (a multiple, at least 1, of the job's `min_turn_radius`) of the
    /// `start_headings` rounds. Default 1.5.
    pub start_heading_turn: f64,
    /// Whether a `Ramped` run none of whose rounds is safe within the path-error bound
    /// plans once more around the kept track's contacts (step 9 of the [module
    /// docs](super)): its rounds again on the map with a disc of
    /// [`AROUND_DISC`](super::AROUND_DISC) body radii blocked at each touching body
    /// point, a source of other routes. Default off: on the 28 bench sets of
    /// BENCHMARKS.md, "Fewer passes, the same maps safe" (560 runs), turning it and
    /// `low_tip_weight` off left the same 535 runs safe within the bound and cut the
    /// time of the runs that reach them by about a fifth (the later turning radii, the
    /// longer ramp and the curve shaping now save the maps they once did).
    pub around_contacts: bool,
    /// Tip weight λ of a last pass: where the kept track is still not safe within the
    /// bound (after the routes around the contacts and the pass with a longer margin
    /// ramp, `long_ramp`), the rounds of steps 1–8 of the
    /// [module docs](super) again with the tracker's λ lowered to this (when below the
    /// job's), so the body may trade tip error for clearance within the path-error
    /// bound; kept only if its track is safe within the bound. `None` turns it off.
    /// Default `None` (off, as `around_contacts`);
    /// [`LOW_TIP_WEIGHT`](super::LOW_TIP_WEIGHT) is the weight it was measured with.
    pub low_tip_weight: Option<f64>,
    /// Ramp length (mm) of a pass before the low-tip-weight one: where the kept track
    /// is still not safe within the bound (after the routes around the contacts), the
    /// rounds of steps 1–7 of the [module docs](super) again with the margin ramped up
    /// from the start and the goal over this length instead of `ramp` (when longer),
    /// so paths may pass closer to obstacles within that distance of the endpoints
    /// (other routes and approaches); kept only if its track is safe within the bound.
    /// `None` turns it off. Default [`LONG_RAMP_MM`](super::LONG_RAMP_MM).
    pub long_ramp: Option<f64>,
    /// Whether a `Ramped` run whose kept track is still not safe within the bound after
    /// every pass reshapes the kept curve with the tracker in the loop (step 12 of the
    /// [module docs](super), [`SHAPE_CONTROL_POINTS`](super::SHAPE_CONTROL_POINTS)):
    /// kept only if its track is safe within the bound. Default on.
    pub shape: bool,
    /// Largest share (0 to 1) of its steps at which the best track of the turning
    /// radii's rounds (step 7 of the [module docs](super)), or the screen of one of
    /// those rounds, may touch for the passes after them (steps 8–12: start headings,
    /// routes around the contacts, longer ramp, lower tip weight, curve shaping) to be
    /// tried; where every one touches at more, the run keeps that track (not safe) and
    /// says so. 1 tries them on every map.
    /// Default [`LATER_PASSES_MAX_TOUCHING`](super::LATER_PASSES_MAX_TOUCHING). The
    /// passes that steps 9–11 run again never stop early.
    pub later_passes_max_touching: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        SafetyParams {
            strategy: Strategy::Ramped,
            margin: 10.0,
            hold: 5.0,
            ramp: 40.0,
            rounds: 1,
            max_e_path_pct: 2.51,
            room: 70.0,
            turn_radii: TURN_RADIUS_FACTORS.to_vec(),
            open_lattice: true,
            start_headings: START_HEADING_OFFSETS.to_vec(),
            start_heading_turn: 1.5,
            around_contacts: false,
            low_tip_weight: None,
            long_ramp: Some(super::LONG_RAMP_MM),
            shape: true,
            later_passes_max_touching: super::LATER_PASSES_MAX_TOUCHING,
        }
    }
}

impl SafetyParams {
    /// These parameters with every pass after step 8 of the [module docs](super) off
    /// (the routes around the contacts, the longer ramp, the lower tip weight): what a
    /// pass that runs steps 1–8 again runs with (its step 8 whatever its rounds touch).
    pub(super) fn rounds_only(&self) -> SafetyParams {
        SafetyParams {
            around_contacts: false,
            long_ramp: None,
            low_tip_weight: None,
            later_passes_max_touching: 1.0,
            ..self.clone()
        }
    }

    /// `self` with every pass after the turning radii's rounds (steps 8–12 of the
    /// [module docs](super)) off: those [`SafetyParams::later_passes_on`] looks at.
    pub(super) fn without_later_passes(&self) -> SafetyParams {
        SafetyParams {
            start_headings: Vec::new(),
            shape: false,
            ..self.rounds_only()
        }
    }

    /// Whether any pass after the turning radii's rounds (steps 8–12 of the [module
    /// docs](super)) is on.
    pub(super) fn later_passes_on(&self) -> bool {
        !self.start_headings.is_empty()
            || self.around_contacts
            || self.long_ramp.is_some()
            || self.low_tip_weight.is_some()
            || self.shape
    }

    /// The passes after the turning radii's rounds (steps 8–12 of the [module
    /// docs](super)) that are on, as the notes name them, in the order they run
    /// (`start headings, longer ramp, curve shaping` by default).
    pub(crate) fn later_passes_named(&self) -> String {
        [
            (!self.start_headings.is_empty(), "start headings"),
            (self.around_contacts, "routes around the contacts"),
            (self.long_ramp.is_some(), "longer ramp"),
            (self.low_tip_weight.is_some(), "lower tip weight"),
            (self.shape, "curve shaping"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect::<Vec<_>>()
        .join(", ")
    }

    /// Checks every field (finite, non-negative, bounded rounds, 1 to 8 turning radii
    /// of at least 1 × and at most 100 × the job's).
    pub fn validate(&self) -> Result<()> {
        if self.turn_radii.is_empty() || self.turn_radii.len() > 8 {
            return Err(CrrtError::param(
                "turn_radii",
                format!("needs 1 to 8 factors, got {}", self.turn_radii.len()),
            ));
        }
        if let Some(f) = self.turn_radii.iter().find(|f| !(1.0..=100.0).contains(*f)) {
            return Err(CrrtError::param(
                "turn_radii",
                format!(
                    "{f} is not a factor from 1 to 100 (a smaller turning radius than the \
                     job's is not trackable)"
                ),
            ));
        }
        if self.start_headings.len() > 8 {
            return Err(CrrtError::param(
                "start_headings",
                format!("at most 8 turns, got {}", self.start_headings.len()),
            ));
        }
        if let Some(d) = self
            .start_headings
            .iter()
            .find(|d| !(-PI..=PI).contains(*d))
        {
            return Err(CrrtError::param(
                "start_headings",
                format!("{d} is not a turn (rad) from -pi to pi"),
            ));
        }
        if !(1.0..=100.0).contains(&self.start_heading_turn) {
            return Err(CrrtError::param(
                "start_heading_turn",
                format!(
                    "{} is not a factor from 1 to 100 (a smaller turning radius than the \
                     job's is not trackable)",
                    self.start_heading_turn
                ),
            ));
        }
        check_non_negative("margin", self.margin)?;
        check_non_negative("hold", self.hold)?;
        check_non_negative("ramp", self.ramp)?;
        check_non_negative("max_e_path_pct", self.max_e_path_pct)?;
        check_non_negative("room", self.room)?;
        if let Some(l) = self.low_tip_weight {
            check_non_negative("low_tip_weight", l)?;
        }
        if let Some(l) = self.long_ramp {
            check_non_negative("long_ramp", l)?;
        }
        if !(0.0..=1.0).contains(&self.later_passes_max_touching) {
            return Err(CrrtError::param(
                "later_passes_max_touching",
                format!(
                    "{} is not a share of the steps from 0 to 1",
                    self.later_passes_max_touching
                ),
            ));
        }
        if self.rounds > 20 {
            return Err(CrrtError::param(
                "rounds",
                format!("{} is too many (at most 20)", self.rounds),
            ));
        }
        Ok(())
    }
}
