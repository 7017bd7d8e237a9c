//! One feed step's optimisation problem: the targets Q_k and the cost of Eqs. 16–18.

use super::trajectory::Trajectory;
use crate::error::Result;
use crate::geom::Vec2;
use crate::kinematics::{BodyLayout, Pose2, Robot, SectionStart};

/// How often (in body points) [`StepProblem::cost_capped`] and
/// [`StepProblem::cost_plus_capped`] compare what they know of the cost with its cap.
const CAP_CHECK: usize = 8;

/// The targets of one step, computed once and shared (read-only) by every particle.
#[derive(Debug, Clone)]
pub(crate) struct StepProblem<'a> {
    layout: &'a BodyLayout,
    /// Arc length of the base along the trajectory, `s_t − ℓ`.
    base_s: f64,
    /// Base pose: the trajectory's pose at `base_s`.
    base: Pose2,
    /// Q_k = Q(base_s + d_k) for every body point k (the last one is Q(s_t)).
    targets: Vec<Vec2>,
    lambda: f64,
}

/// The errors of one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Errors {
    /// E_path (mm).
    pub e_path: f64,
    /// E_tip (mm).
    pub e_tip: f64,
    /// F = E_path + λ·E_tip (mm).
    pub cost: f64,
}

impl<'a> StepProblem<'a> {
    /// The problem for the tip at arc length `s_t` of `traj`.
    pub fn new(
        layout: &'a BodyLayout,
        traj: &Trajectory,
        s_t: f64,
        robot_length: f64,
        lambda: f64,
    ) -> Self {
        let base_s = s_t - robot_length;
        let d = layout.d();
        let mut targets: Vec<Vec2> = d.iter().map(|&dk| traj.eval(base_s + dk).0).collect();
        // d_tip = ℓ exactly, but (s_t − ℓ) + ℓ may round away from s_t.
        if let Some(tip) = targets.last_mut() {
            *tip = traj.eval(s_t).0;
        }
        StepProblem {
            layout,
            base_s,
            base: traj.pose(base_s),
            targets,
            lambda,
        }
    }

    /// The base pose.
    pub fn base(&self) -> Pose2 {
        self.base
    }

    /// Arc length along the trajectory of body point k's target.
    pub fn target_s(&self, k: usize) -> f64 {
        self.base_s + self.layout.d()[k]
    }

    /// E_path, E_tip and F of the planar bends `betas` (Eqs. 16–18). A wrong number of
    /// bends gives infinite errors. Pure and allocation-free.
    #[inline]
    pub fn errors(&self, betas: &[f64]) -> Errors {
        let targets = &self.targets;
        // Two accumulators (even and odd points) halve the dependency chain of the sum.
        let mut sum = [0.0; 2];
        let tip = self
            .layout
            .planar_visit(self.base, betas, |k, p| {
                sum[k & 1] += (p - targets[k]).norm_squared();
            })
            .map(|t| t.position());
        match tip {
            Ok(tip) => self.errors_of(sum, tip - targets[targets.len() - 1]),
            Err(_) => Errors {
                e_path: f64::INFINITY,
                e_tip: f64::INFINITY,
                cost: f64::INFINITY,
            },
        }
    }

    /// [`StepProblem::errors`] of `betas` and the body points they give, in one body
    /// pass: `out` is cleared and filled with the points (see
    /// [`BodyLayout::planar_into`]), the errors are bit-identical to
    /// [`StepProblem::errors`], and the tip is `out`'s last point.
    /// Errors: `betas.len() != sections`.
    pub fn errors_into(&self, betas: &[f64], out: &mut Vec<Vec2>) -> Result<(Errors, Vec2)> {
        let targets = &self.targets;
        out.clear();
        out.reserve(targets.len());
        let mut sum = [0.0; 2];
        let tip = self
            .layout
            .planar_visit(self.base, betas, |k, p| {
                sum[k & 1] += (p - targets[k]).norm_squared();
                out.push(p);
            })?
            .position();
        Ok((self.errors_of(sum, tip - targets[targets.len() - 1]), tip))
    }

    /// The errors of residuals `r` written by [`StepProblem::residuals`]: equal, bit
    /// for bit, to [`StepProblem::errors`] of the bends that wrote them.
    pub fn errors_of_residuals(&self, r: &[Vec2]) -> Errors {
        let mut sum = [0.0; 2];
        for (k, v) in r.iter().enumerate() {
            sum[k & 1] += v.norm_squared();
        }
        self.errors_of(sum, r[r.len() - 1])
    }

    /// The errors from the even and odd points' sums of squared residuals and the
    /// tip's residual.
    #[inline]
    fn errors_of(&self, sum: [f64; 2], tip: Vec2) -> Errors {
        let e_path = ((sum[0] + sum[1]) / self.targets.len() as f64).sqrt();
        let e_tip = tip.norm();
        Errors {
            e_path,
            e_tip,
            cost: e_path + self.lambda * e_tip,
        }
    }

    /// F of `betas` plus `penalty(k, P_k)` summed over the body points, in one body
    /// pass (`+∞` for a wrong number of bends): the obstacle-aware swarm's objective.
    #[inline]
    pub fn cost_plus(&self, betas: &[f64], mut penalty: impl FnMut(usize, Vec2) -> f64) -> f64 {
        let targets = &self.targets;
        let (mut sum, mut extra) = (0.0, 0.0);
        let tip = self.layout.planar_visit(self.base, betas, |k, p| {
            sum += (p - targets[k]).norm_squared();
            extra += penalty(k, p);
        });
        match tip {
            Ok(tip) => {
                let e_tip = (tip.position() - targets[targets.len() - 1]).norm();
                (sum / targets.len() as f64).sqrt() + self.lambda * e_tip + extra
            }
            Err(_) => f64::INFINITY,
        }
    }

    /// [`StepProblem::cost_plus`] for a swarm that tells each evaluation its
    /// particle's best so far ([`crate::pso::minimize_capped`]): once a part of F
    /// known so far exceeds `cap` — first the tip term `λ·E_tip` (from the section
    /// ends alone), then that plus `sqrt(Σ_{i≤k} |P_i − Q_i|² / N)` and the penalties
    /// so far, checked every [`CAP_CHECK`] points — the pass stops and returns that
    /// part, which the full cost is at least (its sums only grow, and so do its
    /// rounded additions). Below `cap` the value is `cost_plus`'s bit for bit, so a
    /// swarm's result is the same.
    #[inline]
    pub fn cost_plus_capped(
        &self,
        betas: &[f64],
        cap: f64,
        mut penalty: impl FnMut(usize, Vec2) -> f64,
    ) -> f64 {
        let targets = &self.targets;
        let n = targets.len() as f64;
        let tip_term = match self.tip_first(betas, cap) {
            Ok(t) => t,
            Err(value) => return value,
        };
        let (mut sum, mut extra, mut known) = (0.0, 0.0, 0.0);
        let tip = self.layout.planar_visit_while(self.base, betas, |k, p| {
            sum += (p - targets[k]).norm_squared();
            extra += penalty(k, p);
            if k % CAP_CHECK == CAP_CHECK - 1 {
                known = (sum / n).sqrt() + tip_term + extra;
                return known <= cap;
            }
            true
        });
        match tip {
            Ok(Some(tip)) => {
                let e_tip = (tip.position() - targets[targets.len() - 1]).norm();
                (sum / n).sqrt() + self.lambda * e_tip + extra
            }
            Ok(None) => known,
            Err(_) => f64::INFINITY,
        }
    }

    /// F's tip term `λ·E_tip` of `betas`, bit for bit as the full pass gives it (from
    /// [`BodyLayout::planar_tip`]), a lower bound on F known before any body point; or
    /// what a capped cost returns at once: that term where it exceeds `cap`, `+∞` for
    /// a wrong number of bends.
    #[inline]
    fn tip_first(&self, betas: &[f64], cap: f64) -> std::result::Result<f64, f64> {
        let tip = self
            .layout
            .planar_tip(self.base, betas)
            .map_err(|_| f64::INFINITY)?;
        let term = self.lambda * (tip.position() - self.targets[self.targets.len() - 1]).norm();
        if term > cap { Err(term) } else { Ok(term) }
    }

    /// The targets Q_k, base to tip.
    pub fn targets(&self) -> &[Vec2] {
        &self.targets
    }

    /// Number of body points N.
    pub fn points(&self) -> usize {
        self.targets.len()
    }

    /// Writes the residuals `P_k − Q_k` of `betas` into `out` (length N, base to tip;
    /// the last one is the tip's) and where each section starts into `starts` (as many
    /// as it holds; see [`BodyLayout::planar_visit_recording`]); returns false for a
    /// wrong number of bends.
    pub fn residuals(&self, betas: &[f64], out: &mut [Vec2], starts: &mut [SectionStart]) -> bool {
        let targets = &self.targets;
        self.layout
            .planar_visit_recording(self.base, betas, starts, |k, p| out[k] = p - targets[k])
            .is_ok()
    }

    /// The Jacobian of the residuals `r` (written by [`StepProblem::residuals`] for
    /// `betas`, with its `starts`) in closed form: `jac[j][k] = ∂r_k/∂β_j` for the
    /// points section j moves ([`BodyLayout::planar_jacobian`]; the residuals are the
    /// points less fixed targets).
    pub fn jacobian(
        &self,
        betas: &[f64],
        r: &[Vec2],
        starts: &[SectionStart],
        jac: &mut [Vec<Vec2>],
    ) {
        let targets = &self.targets;
        self.layout
            .planar_jacobian(betas, starts, |k| r[k] + targets[k], jac);
    }

    /// F from the residuals `P_k − Q_k` written by [`StepProblem::residuals`] (the same
    /// formula as [`StepProblem::errors`]).
    pub fn cost_of_residuals(&self, r: &[Vec2]) -> f64 {
        let a = r.iter().map(|v| v.norm_squared()).sum::<f64>() / r.len() as f64;
        a.sqrt() + self.lambda * r[r.len() - 1].norm()
    }

    /// F of `betas`, the swarm's objective.
    #[inline]
    pub fn cost(&self, betas: &[f64]) -> f64 {
        self.errors(betas).cost
    }

    /// [`StepProblem::cost`] that stops once it knows F exceeds `cap`, as
    /// [`StepProblem::cost_plus_capped`] does (there the part known past the tip term
    /// is E_path's over the points so far): below `cap` the value is `cost`'s bit for
    /// bit.
    #[inline]
    pub fn cost_capped(&self, betas: &[f64], cap: f64) -> f64 {
        let targets = &self.targets;
        let n = targets.len() as f64;
        let tip_term = match self.tip_first(betas, cap) {
            Ok(t) => t,
            Err(value) => return value,
        };
        let (mut sum, mut known) = ([0.0; 2], 0.0);
        let tip = self.layout.planar_visit_while(self.base, betas, |k, p| {
            sum[k & 1] += (p - targets[k]).norm_squared();
            if k % CAP_CHECK == CAP_CHECK - 1 {
                known = ((sum[0] + sum[1]) / n).sqrt() + tip_term;
                return known <= cap;
            }
            true
        });
        match tip {
            Ok(Some(tip)) => {
                self.errors_of(sum, tip.position() - targets[targets.len() - 1])
                    .cost
            }
            Ok(None) => known,
            Err(_) => f64::INFINITY,
        }
    }

    /// The bends read off the trajectory: for each section, the trajectory's heading
    /// change over its arc's target span, clamped to ±θmax. Exact when the trajectory is
    /// made of the sections' arcs.
    pub fn heading_guess(&self, traj: &Trajectory, robot: &Robot) -> Vec<f64> {
        let d = self.layout.d();
        self.layout
            .section_ends()
            .iter()
            .map(|&end| {
                let s1 = self.base_s + d[end];
                let s0 = s1 - robot.arc_length;
                let beta = traj.eval(s1).1 - traj.eval(s0).1;
                beta.clamp(-robot.max_bend, robot.max_bend)
            })
            .collect()
    }
}
