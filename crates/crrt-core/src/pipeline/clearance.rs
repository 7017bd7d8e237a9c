//! [`PlanningClearance`]: what `crrt run` planned and smoothed with beyond the body
//! radius, recorded beside the radius in `plan.json` and `smooth.json`.

use serde::{Deserialize, Serialize};

/// The clearance a run of the main job ([`Pipeline::run`](super::Pipeline::run))
/// planned and smoothed with beyond the body radius. The documents' `radius` stays the
/// bare body radius (what tracking checks the body with); this records the rest, so a
/// reader can tell the two apart. Written as the key `planning_clearance` of
/// `plan.json` and `smooth.json` by `crrt run` and `crrt.run` only (`crrt plan` and
/// `crrt smooth` plan with the radius alone and leave it out).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningClearance {
    /// The tracking margin asked beyond the body radius where the map has room (mm;
    /// `--margin`, [`RunOptions::margin`](super::RunOptions::margin)).
    pub margin_mm: f64,
    /// The largest clearance beyond the body radius of the clearance field the kept
    /// round planned and smoothed on (mm): the margin (halved when no path kept it),
    /// raised near the contacts of earlier rounds; ramped down to 0 near the start and
    /// the goal. 0 when the run planned with the bare radius.
    pub max_extra_mm: f64,
}
