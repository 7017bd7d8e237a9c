//! Iterated node optimisation (Fig. 11): greedy shortcutting until a pass changes
//! nothing, keeping collision-freedom and (beyond the paper) the turn test.

use serde::{Deserialize, Serialize};

use super::turn::{TurnConstraint, TurnTest};
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// Which later node a node-optimisation pass jumps to from each kept node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NodeScan {
    /// crrt's default: the farthest later node whose shortcut is valid, found by
    /// scanning back from the goal (it may skip over a blocked shortcut to a valid one
    /// beyond it).
    #[default]
    Farthest,
    /// The paper's Fig. 11, steps (2)–(3): scan forward from the next node and stop at
    /// the first shortcut that is not valid; jump to the node before it.
    Forward,
}

impl NodeScan {
    /// Whether this is [`NodeScan::Farthest`] (the default).
    pub fn is_farthest(&self) -> bool {
        *self == NodeScan::Farthest
    }
}

impl std::str::FromStr for NodeScan {
    type Err = crate::CrrtError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "farthest" => Ok(NodeScan::Farthest),
            "forward" => Ok(NodeScan::Forward),
            _ => Err(crate::CrrtError::param(
                "node_scan",
                format!("unknown `{s}` (expected farthest or forward)"),
            )),
        }
    }
}

/// Shortcuts `path` greedily: from each kept node, jump to the farthest later node whose
/// segment is collision-free (body radius `radius`) and keeps every corner within
/// `turn` (if given; `start_dir` is the optional start heading). Repeats until a pass
/// changes nothing. The result is never longer than `path`, starts and ends at the same
/// points, and passes the same tests as a valid input. [`optimize_path_with`] with
/// [`NodeScan::Farthest`].
pub fn optimize_path(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    turn: Option<&TurnTest>,
    start_dir: Option<Vec2>,
) -> Vec<Vec2> {
    optimize_path_with(path, checker, radius, turn, start_dir, NodeScan::Farthest)
}

/// [`optimize_path`] with the jump rule `scan`: [`NodeScan::Forward`] is the paper's
/// forward scan (a shortcut is valid under the same tests; the result has the same
/// guarantees).
pub fn optimize_path_with(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    turn: Option<&TurnTest>,
    start_dir: Option<Vec2>,
    scan: NodeScan,
) -> Vec<Vec2> {
    let mut cur = path.to_vec();
    loop {
        let next = pass(&cur, checker, radius, turn, start_dir, scan);
        if next.len() == cur.len() {
            return next;
        }
        cur = next;
    }
}

fn pass(
    a: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    turn: Option<&TurnTest>,
    start_dir: Option<Vec2>,
    scan: NodeScan,
) -> Vec<Vec2> {
    let n = a.len();
    if n <= 2 {
        return a.to_vec();
    }
    let mut out = vec![a[0]];
    // Tangent length taken at the previous kept node by the segment into the current one.
    let mut prev_tan = 0.0;
    let mut i = 0;
    while i < n - 1 {
        let incoming = if out.len() >= 2 {
            Some(a[i] - out[out.len() - 2])
        } else {
            start_dir
        };
        let valid = |j: usize| {
            turn.is_none_or(|t| shortcut_turns(a, i, j, incoming, prev_tan, out.len(), t).is_some())
                && checker.segment_free(a[i], a[j], radius)
                && turn.is_none_or(|t| {
                    shortcut_fillets_free(a, i, j, incoming, out.len(), t, checker, radius)
                })
        };
        let chosen = match scan {
            NodeScan::Farthest => (i + 2..n).rev().find(|&j| valid(j)),
            NodeScan::Forward => (i + 2..n).take_while(|&j| valid(j)).last(),
        };
        let j = chosen.unwrap_or(i + 1);
        if let Some(t) = turn {
            prev_tan = t.corner(incoming, a[j] - a[i]).unwrap_or(0.0);
        }
        out.push(a[j]);
        i = j;
    }
    out
}

/// Checks the corners touched by replacing a[i..=j] with the segment a[i]→a[j].
fn shortcut_turns(
    a: &[Vec2],
    i: usize,
    j: usize,
    incoming: Option<Vec2>,
    prev_tan: f64,
    kept: usize,
    t: &TurnTest,
) -> Option<()> {
    let seg = a[j] - a[i];
    let tan_i = t.corner(incoming, seg)?;
    let tan_j = if j + 1 < a.len() {
        t.corner(Some(seg), a[j + 1] - a[j])?
    } else {
        0.0
    };
    if t.kind == TurnConstraint::Curvature {
        if kept >= 2 {
            let prev_len = incoming.map_or(0.0, |v| v.norm());
            if prev_tan + tan_i > prev_len {
                return None;
            }
        }
        if tan_i + tan_j > seg.norm() {
            return None;
        }
        if j + 1 < a.len() {
            let next = a[j + 1] - a[j];
            let tan_next = if j + 2 < a.len() {
                t.corner(Some(next), a[j + 2] - a[j + 1])?
            } else {
                0.0
            };
            if tan_j + tan_next > next.norm() {
                return None;
            }
        }
    }
    Some(())
}

/// Whether the fillets at the two corners changed by the shortcut a[i]→a[j] (at a[i]
/// unless it is the start, and at a[j] unless it is the end) keep `radius` clear.
#[allow(clippy::too_many_arguments)]
fn shortcut_fillets_free(
    a: &[Vec2],
    i: usize,
    j: usize,
    incoming: Option<Vec2>,
    kept: usize,
    t: &TurnTest,
    checker: &CollisionChecker,
    radius: f64,
) -> bool {
    let seg = a[j] - a[i];
    let at_i = match incoming {
        Some(inc) if kept >= 2 => t.fillet_free(checker, radius, a[i], inc, seg),
        _ => true,
    };
    at_i && (j + 1 >= a.len() || t.fillet_free(checker, radius, a[j], seg, a[j + 1] - a[j]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;
    use crate::map::GridMap;

    /// 100 × 100 free map with one 4 × 4 mm block at x, y ∈ [28, 32).
    fn one_block() -> CollisionChecker {
        let (w, h) = (100, 100);
        let mut cells = vec![false; w * h];
        for y in 28..32 {
            for x in 28..32 {
                cells[(h - 1 - y) * w + x] = true;
            }
        }
        CollisionChecker::new(&GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap())
    }

    /// A0 → A1 → A2 → A3 → A4 around the block: the shortcuts A0→A2, A0→A4 and A1→A3
    /// cross it, A0→A3, A2→A4 and A1→A4 do not.
    fn zigzag() -> Vec<Vec2> {
        vec![
            v2(10.0, 10.0),
            v2(10.0, 50.0),
            v2(50.0, 50.0),
            v2(50.0, 10.0),
            v2(90.0, 90.0),
        ]
    }

    #[test]
    fn forward_scan_and_farthest_jump_differ_on_a_hand_made_map() {
        let c = one_block();
        let a = zigzag();
        // The set-up: which shortcuts are blocked.
        assert!(!c.segment_free(a[0], a[2], 0.0) && !c.segment_free(a[0], a[4], 0.0));
        assert!(!c.segment_free(a[1], a[3], 0.0));
        assert!(c.segment_free(a[0], a[3], 0.0) && c.segment_free(a[2], a[4], 0.0));
        assert!(c.segment_free(a[1], a[4], 0.0));
        // Farthest jump: from A0 past the blocked A0→A4 to A3, then A4.
        let far = optimize_path_with(&a, &c, 0.0, None, None, NodeScan::Farthest);
        assert_eq!(far, vec![a[0], a[3], a[4]]);
        assert_eq!(far, optimize_path(&a, &c, 0.0, None, None));
        // Forward scan: A0→A2 is blocked, so A0 keeps A1; A1→A3 is blocked, so A1 keeps
        // A2; A2 reaches A4. The second pass finds A1→A4; the third changes nothing.
        let one_pass = pass(&a, &c, 0.0, None, None, NodeScan::Forward);
        assert_eq!(one_pass, vec![a[0], a[1], a[2], a[4]]);
        let fwd = optimize_path_with(&a, &c, 0.0, None, None, NodeScan::Forward);
        assert_eq!(fwd, vec![a[0], a[1], a[4]]);
        for path in [&far, &fwd] {
            assert!(path.windows(2).all(|s| c.segment_free(s[0], s[1], 0.0)));
        }
    }

    #[test]
    fn forward_scan_takes_a_free_straight_line_in_one_jump() {
        let c = one_block();
        let a = vec![
            v2(60.0, 10.0),
            v2(70.0, 30.0),
            v2(80.0, 50.0),
            v2(90.0, 90.0),
        ];
        let fwd = optimize_path_with(&a, &c, 0.0, None, None, NodeScan::Forward);
        assert_eq!(fwd, vec![a[0], a[3]]);
    }
}
