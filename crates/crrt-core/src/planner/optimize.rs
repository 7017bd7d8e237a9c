//! Iterated node optimisation (Fig. 11): greedy shortcutting until a pass changes
//! nothing, keeping collision-freedom and (beyond the paper) the turn test.

use super::turn::{TurnConstraint, TurnTest};
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// Shortcuts `path` greedily: from each kept node, jump to the farthest later node whose
/// segment is collision-free (body radius `radius`) and keeps every corner within
/// `turn` (if given; `start_dir` is the optional start heading). Repeats until a pass
/// changes nothing. The result is never longer than `path`, starts and ends at the same
/// points, and passes the same tests as a valid input.
pub fn optimize_path(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    turn: Option<&TurnTest>,
    start_dir: Option<Vec2>,
) -> Vec<Vec2> {
    let mut cur = path.to_vec();
    loop {
        let next = pass(&cur, checker, radius, turn, start_dir);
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
        let mut chosen = None;
        for j in (i + 2..n).rev() {
            if let Some(t) = turn
                && shortcut_turns(a, i, j, incoming, prev_tan, out.len(), t).is_none()
            {
                continue;
            }
            if checker.segment_free(a[i], a[j], radius)
                && turn.is_none_or(|t| {
                    shortcut_fillets_free(a, i, j, incoming, out.len(), t, checker, radius)
                })
            {
                chosen = Some(j);
                break;
            }
        }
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
