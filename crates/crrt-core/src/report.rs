//! The JSON documents of SPEC §7 as serde types, shared by the CLI and Python so that
//! both write the same text. (Formatting only: crrt-core does no file I/O here.)

use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};
use crate::planner::{PlanResult, PlanStats, PlannerParams};

/// `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Whether a path was found.
    pub success: bool,
    /// Why not (on failure).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Planner name.
    pub algorithm: String,
    /// Start [x, y] mm.
    pub start: [f64; 2],
    /// Goal [x, y] mm.
    pub goal: [f64; 2],
    /// Optimised path [[x, y], …] mm.
    pub path: Vec<[f64; 2]>,
    /// Tree path before optimisation.
    pub raw_path: Vec<[f64; 2]>,
    /// Run statistics.
    pub stats: PlanStats,
    /// Every planner parameter, as used.
    pub params: PlannerParams,
    /// Tree edges [x0, y0, x1, y1] when requested.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tree: Vec<[f64; 4]>,
}

fn arr(p: Vec2) -> [f64; 2] {
    [p.x, p.y]
}

impl PlanFile {
    /// Builds the document for a result. `timings = false` zeroes the time fields, the
    /// only parts of the output that differ between identical runs.
    pub fn new(
        result: &PlanResult,
        start: Vec2,
        goal: Vec2,
        params: &PlannerParams,
        timings: bool,
    ) -> Self {
        let mut stats = result.stats.clone();
        if !timings {
            stats.time_s = 0.0;
            stats.search_time_s = 0.0;
            stats.optimize_time_s = 0.0;
        }
        PlanFile {
            success: result.success,
            reason: result.reason.clone(),
            algorithm: params.algorithm.name().to_string(),
            start: arr(start),
            goal: arr(goal),
            path: result.path.iter().copied().map(arr).collect(),
            raw_path: result.raw_path.iter().copied().map(arr).collect(),
            stats,
            params: params.clone(),
            tree: result
                .tree_edges
                .iter()
                .map(|(a, b)| [a.x, a.y, b.x, b.y])
                .collect(),
        }
    }

    /// Pretty JSON text (stable key order, shortest round-trip floats).
    pub fn to_json(&self) -> String {
        // Serialising plain data with finite floats cannot fail.
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Parses `plan.json` text, naming what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        serde_json::from_str(text)
            .map_err(|e| CrrtError::input("plan", format!("malformed plan JSON: {e}")))
    }

    /// The optimised path as points, refusing a failed plan or an unusable path
    /// (fewer than two points, non-finite or duplicate consecutive points).
    pub fn usable_path(&self) -> Result<Vec<Vec2>> {
        if !self.success {
            return Err(CrrtError::input(
                "plan",
                format!(
                    "the plan failed ({})",
                    self.reason.as_deref().unwrap_or("no path")
                ),
            ));
        }
        let pts: Vec<Vec2> = self.path.iter().map(|p| v2(p[0], p[1])).collect();
        check_path(&pts)?;
        Ok(pts)
    }
}

/// Refuses paths with fewer than two points, non-finite or duplicate consecutive points.
pub fn check_path(pts: &[Vec2]) -> Result<()> {
    if pts.len() < 2 {
        return Err(CrrtError::input(
            "path",
            format!("needs at least two points, got {}", pts.len()),
        ));
    }
    if let Some(i) = pts
        .iter()
        .position(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(CrrtError::input("path", format!("point {i} is not finite")));
    }
    if let Some(i) = pts.windows(2).position(|w| w[0] == w[1]) {
        return Err(CrrtError::input(
            "path",
            format!("points {i} and {} are duplicates", i + 1),
        ));
    }
    Ok(())
}
