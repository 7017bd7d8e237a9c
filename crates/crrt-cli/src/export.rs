//! Exports for other tools: a path or trajectory as CSV (in the units of `--units`) and
//! as a `nav_msgs/Path`-like YAML document (always metres and quaternions, as ROS has
//! them, in frame `map`).

use std::fmt::Write as _;

use crrt_core::geom::Vec2;
use crrt_core::smooth::SmoothResult;

use crate::args::Units;

/// One pose of an export: position (mm) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, world mm.
    pub p: Vec2,
    /// Heading, rad counter-clockwise from +x.
    pub heading: f64,
}

/// The poses of a polyline path: each node with the heading of the segment leaving it
/// (the last node keeps the last segment's heading).
pub fn path_poses(path: &[Vec2]) -> Vec<Pose> {
    let mut heading = 0.0;
    path.iter()
        .enumerate()
        .map(|(i, &p)| {
            if let Some(&q) = path.get(i + 1) {
                let d = q - p;
                if d.norm() > 0.0 {
                    heading = d.y.atan2(d.x);
                }
            }
            Pose { p, heading }
        })
        .collect()
}

/// The poses of a trajectory's samples.
pub fn trajectory_poses(r: &SmoothResult) -> Vec<Pose> {
    r.samples
        .iter()
        .map(|s| Pose {
            p: Vec2::new(s[1], s[2]),
            heading: s[3],
        })
        .collect()
}

/// A plan's path as CSV: `x,y,heading` per node (coordinates in `units`, heading in rad).
pub fn path_csv(path: &[Vec2], units: Units) -> String {
    let (u, k) = (units.symbol(), units.mm_per_unit());
    let mut out = format!("x_{u},y_{u},heading_rad\n");
    for pose in path_poses(path) {
        let _ = writeln!(out, "{},{},{}", pose.p.x / k, pose.p.y / k, pose.heading);
    }
    out
}

/// A trajectory as CSV: `s,x,y,heading,curvature` per sample (lengths in `units`,
/// heading in rad, curvature per `units`).
pub fn trajectory_csv(r: &SmoothResult, units: Units) -> String {
    let (u, k) = (units.symbol(), units.mm_per_unit());
    let mut out = format!("s_{u},x_{u},y_{u},heading_rad,curvature_per_{u}\n");
    for s in &r.samples {
        let _ = writeln!(
            out,
            "{},{},{},{},{}",
            s[0] / k,
            s[1] / k,
            s[2] / k,
            s[3],
            s[4] * k
        );
    }
    out
}

/// Poses as a `nav_msgs/Path`-like YAML document: `header.frame_id: map` and one
/// `pose.position` (m) and `pose.orientation` (quaternion about z) per pose.
pub fn path_yaml(poses: &[Pose]) -> String {
    let mut out = String::from("header:\n  frame_id: map\nposes:\n");
    for pose in poses {
        let (z, w) = ((0.5 * pose.heading).sin(), (0.5 * pose.heading).cos());
        let _ = write!(
            out,
            "  - header:\n      frame_id: map\n    pose:\n      position: {{x: {}, y: {}, z: 0.0}}\n      orientation: {{x: 0.0, y: 0.0, z: {z}, w: {w}}}\n",
            pose.p.x / 1000.0,
            pose.p.y / 1000.0,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_poses_take_the_heading_of_the_leaving_segment() {
        let path = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1000.0),
            Vec2::new(1000.0, 1000.0),
        ];
        let poses = path_poses(&path);
        let h: Vec<f64> = poses.iter().map(|p| p.heading).collect();
        assert_eq!(h, [std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        assert_eq!(
            path_csv(&path, Units::M),
            format!(
                "x_m,y_m,heading_rad\n0,0,{}\n0,1,0\n1,1,0\n",
                std::f64::consts::FRAC_PI_2
            )
        );
        let yaml = path_yaml(&poses[1..2]);
        assert!(yaml.contains("position: {x: 0, y: 1, z: 0.0}"), "{yaml}");
        assert!(
            yaml.contains("orientation: {x: 0.0, y: 0.0, z: 0, w: 1}"),
            "{yaml}"
        );
    }
}
