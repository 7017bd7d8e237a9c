//! [`TrackResult`]: the `track.json` document (SPEC §7).

use serde::{Deserialize, Serialize};

use super::params::TrackParams;
use crate::kinematics::Robot;

/// Depth (mm) up to which a body reaching into its clearance still counts as safe
/// (touching, not penetrating): 10 µm, for rounding and for the tip error of a few µm
/// the tracker leaves at a goal exactly one body radius from a wall (the tip cannot
/// back off along a straight body), far below any map resolution in use.
pub const CONTACT_TOLERANCE_MM: f64 = 0.01;

/// The outcome of [`track`](super::track), serialised as `track.json`: the stable keys
/// of SPEC §7 plus the extra keys documented here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackResult {
    /// Where the map came from (set by the caller that knows the map); the document's
    /// first key `map` when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::map::MapSource>,
    /// The robot tracked (`sections`, `arc_length`, `connector_length`, `max_bend`,
    /// `tendon_radius`, `body_radius`, `spacing`).
    pub robot: Robot,
    /// One entry per feed step, from the trajectory's start to its end.
    pub steps: Vec<TrackStep>,
    /// Errors and collisions over all steps.
    pub summary: TrackSummary,
    /// Every tracking parameter, as used.
    pub params: TrackParams,
}

impl TrackResult {
    /// Steps that touch beyond [`CONTACT_TOLERANCE_MM`] (the ones that make a track
    /// unsafe); `colliding_steps` also counts those touching only within it.
    pub fn touching_steps(&self) -> usize {
        self.steps.iter().filter(|st| st.touches()).count()
    }

    /// The safety verdict in a few words, as the CLI's summary line, the track
    /// picture's title and Python's `repr` show it: `safe`; `safe (N step(s) touching
    /// within the 0.01 mm contact tolerance)` when steps touch only within
    /// [`CONTACT_TOLERANCE_MM`] (a goal exactly one body radius from a wall leaves the
    /// tip there to rounding); else `NOT SAFE: n of N steps touch (deepest d mm)`,
    /// counting the steps beyond the tolerance. [`TrackResult::safety_message`] says
    /// where.
    ///
    /// ```
    /// # use crrt_core::track::TrackResult;
    /// # fn show(r: &TrackResult) {
    /// println!("track: {}", r.verdict());
    /// # }
    /// ```
    pub fn verdict(&self) -> String {
        let s = &self.summary;
        if s.safe {
            match s.colliding_steps {
                0 => "safe".to_string(),
                n => format!(
                    "safe ({n} step{} touching within the {CONTACT_TOLERANCE_MM} mm contact tolerance)",
                    if n == 1 { "" } else { "s" }
                ),
            }
        } else {
            format!(
                "NOT SAFE: {} of {} steps touch (deepest {:.2} mm)",
                self.touching_steps(),
                s.steps,
                s.max_penetration_mm
            )
        }
    }

    /// The `track.json` text (pretty JSON with a final newline).
    pub fn to_json(&self) -> String {
        crate::json::to_text(self)
    }

    /// Reads `track.json` text, naming what is wrong (as the input `track`).
    pub fn from_json(text: &str) -> crate::Result<Self> {
        crate::json::from_text(text, "track", "track")
    }
}

/// The robot's posture at one feed step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackStep {
    /// Arc length of the tip's target Q(s) along the trajectory (mm).
    pub s: f64,
    /// Base pose `[x, y, heading]` (mm, rad; heading in (−π, π]): the trajectory's pose
    /// at `s − ℓ`, on the feeder line while `s < ℓ`.
    pub base: [f64; 3],
    /// Signed planar bend β_j of each section, base to tip (rad, |β| ≤ θmax).
    pub bend: Vec<f64>,
    /// Bending angle θ_j = |β_j| of each section (rad).
    pub theta: Vec<f64>,
    /// Bending-plane angle φ_j of each section: 0 for β ≥ 0, π for β < 0 (rad).
    pub phi: Vec<f64>,
    /// Tendon lengths `L_ji` (Eq. 8) of each section's three tendons (mm): the commands
    /// for the servos.
    pub tendon_lengths: Vec<[f64; 3]>,
    /// Tip position `[x, y]` (mm).
    pub tip: [f64; 2],
    /// Path error E_path: RMS distance of the body points from their targets (mm, Eq. 16).
    pub e_path: f64,
    /// Tip error E_tip: distance of the tip from Q(s) (mm, Eq. 17).
    pub e_tip: f64,
    /// The minimized cost `F = E_path + λ·E_tip` (mm, Eq. 18).
    pub cost: f64,
    /// Whether the body (capsules of `body_radius` between consecutive body points)
    /// touches an obstacle or leaves the map, the part on the feeder line (targeting
    /// arc lengths before the trajectory's start) excepted unless `check_feeder` is
    /// set: a capsule reaching past the start is checked from the start on.
    pub collision: bool,
    /// How deep the body reaches into its clearance at this step (mm): the largest
    /// `body_radius − d` over the checked capsules, `d` the exact distance of a capsule's
    /// axis to the nearest obstacle (0 when it meets one) or its signed distance to the
    /// map border (negative outside); 0 when the step is free.
    #[serde(default)]
    pub penetration_mm: f64,
    /// Where the body reaches deepest at this step (see [`Contact`]); set exactly when
    /// `collision` is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<Contact>,
    /// The body points `[x, y]`, base to tip (mm); absent when `include_body` is off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<Vec<[f64; 2]>>,
}

/// Where a colliding step's body reaches deepest into its clearance: of the two body
/// points that bound the checked capsule reaching deepest (the one that sets
/// `penetration_mm`), the one nearer an obstacle or the border, within half a body-point
/// spacing of the deepest place along that capsule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The body point `[x, y]` (mm).
    pub point: [f64; 2],
    /// Its arc length along the body from the base (mm; d_k of Eqs. 13–15).
    pub along_mm: f64,
}

impl TrackStep {
    /// Arc length along the trajectory of the target of the body point `d` mm from the
    /// base (d_k of Eqs. 13–15; `Contact::along_mm`) for a robot `robot_length` mm long:
    /// `s − ℓ + d`, before the curve's start on the feeder line (as the tracker computes it).
    pub fn target_s(&self, robot_length: f64, d: f64) -> f64 {
        self.s - robot_length + d
    }

    /// Whether the body touches beyond [`CONTACT_TOLERANCE_MM`]: what makes a step, and
    /// so a track, unsafe (`collision` also flags a touch within the tolerance).
    pub fn touches(&self) -> bool {
        self.collision && self.penetration_mm > CONTACT_TOLERANCE_MM
    }
}

/// Summary of a tracking run (Table III's form: errors relative to the robot length ℓ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackSummary {
    /// Largest E_path over the steps (mm).
    pub max_e_path_mm: f64,
    /// Largest E_tip over the steps (mm).
    pub max_e_tip_mm: f64,
    /// Mean E_path over the steps (mm).
    pub mean_e_path_mm: f64,
    /// Mean E_tip over the steps (mm).
    pub mean_e_tip_mm: f64,
    /// `max_e_path_mm` as a percentage of ℓ.
    pub max_e_path_pct: f64,
    /// `max_e_tip_mm` as a percentage of ℓ.
    pub max_e_tip_pct: f64,
    /// Number of steps whose `collision` flag is set.
    pub colliding_steps: usize,
    /// Whole-body safety (SPEC §6): every checked body point keeps the body radius from
    /// every obstacle and the map border (the body still on the feeder line behind the
    /// trajectory's start excepted, unless `check_feeder`), up
    /// to [`CONTACT_TOLERANCE_MM`]: `max_penetration_mm <= CONTACT_TOLERANCE_MM`. A step
    /// that touches within the tolerance still counts in `colliding_steps`. False when
    /// read from a file that lacks it.
    #[serde(default)]
    pub safe: bool,
    /// Largest `penetration_mm` over the steps (mm); 0 for a safe track.
    #[serde(default)]
    pub max_penetration_mm: f64,
    /// Number of steps.
    pub steps: usize,
    /// Robot length ℓ (mm).
    pub robot_length_mm: f64,
    /// Length of the tracked trajectory (mm).
    pub trajectory_length_mm: f64,
    /// Cost evaluations made (swarm and refinement).
    pub evaluations: usize,
    /// Steps whose swarm found a posture better than its warm start (the heading guess,
    /// descended locally), counting the steps whose posture the obstacle-aware swarm of
    /// the repair replaced; every step when `warm_start` is off. When 0, no posture
    /// depends on the swarm's settings (seed, particles, iterations, patience): the
    /// warm starts decided them all. Absent in files written before it existed
    /// (read as `None`).
    #[serde(default)]
    pub swarm_improved_steps: Option<usize>,
    /// Wall-clock time of the run (s); 0 when `timings` is off.
    pub time_s: f64,
}

impl TrackResult {
    /// Index of the colliding step that reaches deepest into its clearance (the last
    /// of equals), if any step collides: the one the safety message and the track
    /// picture show.
    pub fn deepest_step(&self) -> Option<usize> {
        (0..self.steps.len())
            .filter(|&i| self.steps[i].collision)
            .max_by(|&a, &b| {
                self.steps[a]
                    .penetration_mm
                    .total_cmp(&self.steps[b].penetration_mm)
            })
    }

    /// The safety verdict as one line: `None` for a safe track, else how many steps
    /// touch beyond [`CONTACT_TOLERANCE_MM`] (and how many more only within it, which
    /// `colliding_steps` also counts), where (the tip's arc-length ranges of the
    /// touching runs of steps) and how deep (the deepest step, its tip position and
    /// penetration).
    ///
    /// ```
    /// # use crrt_core::track::TrackResult;
    /// # fn show(r: &TrackResult) {
    /// match r.safety_message() {
    ///     None => println!("safe"),
    ///     Some(m) => eprintln!("{m}"),
    /// }
    /// # }
    /// ```
    pub fn safety_message(&self) -> Option<String> {
        let s = &self.summary;
        if s.safe {
            return None;
        }
        // Runs of consecutive touching steps, as tip arc-length ranges.
        let mut runs: Vec<(f64, f64)> = Vec::new();
        let mut previous = false;
        for step in &self.steps {
            let touches = step.touches();
            if touches {
                match runs.last_mut() {
                    Some(run) if previous => run.1 = step.s,
                    _ => runs.push((step.s, step.s)),
                }
            }
            previous = touches;
        }
        let count = self.touching_steps();
        let shown: Vec<String> = runs
            .iter()
            .take(4)
            .map(|&(a, b)| {
                if a == b {
                    format!("{a:.0}")
                } else {
                    format!("{a:.0}-{b:.0}")
                }
            })
            .collect();
        let more = if runs.len() > 4 {
            format!(" and {} more", runs.len() - 4)
        } else {
            String::new()
        };
        let depth = self.deepest_step().map_or(String::new(), |i| {
            let st = &self.steps[i];
            let at = st.contact.map_or(String::new(), |c| {
                format!(
                    ", at body point ({:.1}, {:.1}), {:.0} mm from the base",
                    c.point[0], c.point[1], c.along_mm
                )
            });
            format!(
                "; deepest {:.3} mm into the {} mm clearance at s = {:.0} mm (tip at ({:.1}, \
                 {:.1})){at}",
                st.penetration_mm, self.robot.body_radius, st.s, st.tip[0], st.tip[1]
            )
        });
        // Steps in `colliding_steps` that touch only within the tolerance: named, so
        // the count here and the summary's agree.
        let grazing = s.colliding_steps.saturating_sub(count);
        let grazing = match grazing {
            0 => String::new(),
            n => format!(" (and {n} more touching within the {CONTACT_TOLERANCE_MM} mm tolerance)"),
        };
        Some(format!(
            "unsafe: the body reaches into its clearance (obstacles, map border) at {} of {} \
             steps{grazing} (tip at s = {}{more} mm){depth}",
            count,
            s.steps,
            shown.join(", "),
        ))
    }
}
