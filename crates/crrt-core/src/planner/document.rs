//! `plan.json` (SPEC §7): the serde form of a [`PlanResult`], written and read by
//! [`PlanResult::to_json`] and [`PlanResult::from_json`], so that the CLI and Python
//! write the same text. (Formatting only: crrt-core does no file I/O here.)

use serde::{Deserialize, Serialize};

use super::{PlanResult, PlanStats, PlannerParams};
use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};

/// `plan.json`, field for field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Where the map came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::map::MapSource>,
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
    /// Every planner parameter, as used (`radius`: the body radius).
    pub params: PlannerParams,
    /// The clearance beyond the body radius `crrt run` planned with (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning_clearance: Option<crate::pipeline::PlanningClearance>,
    /// Tree edges [x0, y0, x1, y1] when requested.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tree: Vec<[f64; 4]>,
}

fn arr(p: Vec2) -> [f64; 2] {
    [p.x, p.y]
}

impl PlanFile {
    /// Builds the document for a result. `timings = false` zeroes the time fields, the
    /// only parts of the output that differ between identical runs; `tree = false`
    /// leaves the recorded tree out.
    pub fn new(result: &PlanResult, timings: bool, tree: bool) -> Self {
        let (start, goal, params) = (result.start, result.goal, &result.params);
        let mut stats = result.stats.clone();
        if !timings {
            stats.time_s = 0.0;
            stats.search_time_s = 0.0;
            stats.optimize_time_s = 0.0;
        }
        PlanFile {
            map: result.map.clone(),
            success: result.success,
            reason: result.reason.clone(),
            algorithm: params.algorithm.name().to_string(),
            start: arr(start),
            goal: arr(goal),
            path: result.path.iter().copied().map(arr).collect(),
            raw_path: result.raw_path.iter().copied().map(arr).collect(),
            stats,
            params: params.clone(),
            planning_clearance: result.planning_clearance,
            tree: if tree {
                result
                    .tree_edges
                    .iter()
                    .map(|(a, b)| [a.x, a.y, b.x, b.y])
                    .collect()
            } else {
                Vec::new()
            },
        }
    }

    /// The result this document describes.
    pub fn into_result(self) -> PlanResult {
        let pts = |v: &[[f64; 2]]| v.iter().map(|p| v2(p[0], p[1])).collect::<Vec<_>>();
        PlanResult {
            success: self.success,
            reason: self.reason,
            path: pts(&self.path),
            raw_path: pts(&self.raw_path),
            stats: self.stats,
            tree_edges: self
                .tree
                .iter()
                .map(|e| (v2(e[0], e[1]), v2(e[2], e[3])))
                .collect(),
            start: v2(self.start[0], self.start[1]),
            goal: v2(self.goal[0], self.goal[1]),
            params: self.params,
            map: self.map,
            planning_clearance: self.planning_clearance,
        }
    }

    /// Pretty JSON text (stable key order, shortest round-trip floats).
    pub fn to_json(&self) -> String {
        crate::json::to_text(self)
    }

    /// Parses `plan.json` text, naming what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        crate::json::from_text(text, "plan", "plan")
    }
}

impl PlanResult {
    /// The `plan.json` text (pretty JSON, stable key order, shortest round-trip floats,
    /// a final newline). `timings = false` writes 0 for every time field, so identical
    /// runs give byte-identical files; `tree = false` leaves the recorded tree out.
    pub fn to_json(&self, timings: bool, tree: bool) -> String {
        PlanFile::new(self, timings, tree).to_json()
    }

    /// Reads `plan.json` text, naming what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        Ok(PlanFile::from_json(text)?.into_result())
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
        check_path(&self.path)?;
        Ok(self.path.clone())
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
