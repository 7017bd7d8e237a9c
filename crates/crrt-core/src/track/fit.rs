//! A local descent of F by Gauss–Newton steps on a majorising weighted least-squares
//! problem (the cheap local refinement around the swarm).
//!
//! `F = √A + λ·√B` with `A = mean_k |r_k|²` and `B = |r_tip|²`. Around the current
//! bends, `√x ≤ √x₀ + (x − x₀)/(2√x₀)` turns F into a weighted sum of squares
//! `A/(2√A₀) + λ·B/(2√B₀)` (majorise–minimize), whose Gauss–Newton step with a
//! Levenberg–Marquardt damping is taken when it lowers the true F ([`minimize`]).
//! Bends held on a bound by the gradient are left out of the step; the others are
//! projected onto the bounds. The Jacobian is in closed form
//! ([`BodyLayout::planar_jacobian`](crate::kinematics::BodyLayout::planar_jacobian)) from
//! the point's own body pass (kept from the trial that was accepted there): no body
//! evaluation of its own.

use nalgebra::{DMatrix, DVector};

use super::cost::StepProblem;
use super::lm::{Model, WEIGHT_FLOOR, body_model, minimize};
use crate::geom::Vec2;
use crate::kinematics::SectionStart;

/// Largest number of accepted or rejected steps (of [`descend`] in [`track`](super::track)).
pub(crate) const MAX_ITERATIONS: usize = 20;

/// Improves `x` (with cost `fx`, F at `x`) inside `bounds` in at most `iterations`
/// accepted or rejected steps; returns the number of cost evaluations (body passes).
/// Never raises F; deterministic.
pub(crate) fn descend(
    problem: &StepProblem<'_>,
    lambda: f64,
    bounds: &[(f64, f64)],
    x: &mut [f64],
    fx: &mut f64,
    iterations: usize,
) -> usize {
    let (n, m) = (x.len(), problem.points());
    let mut model = Descent {
        problem,
        lambda,
        r: vec![Vec2::zeros(); m],
        jac: vec![vec![Vec2::zeros(); m]; n],
        starts: vec![SectionStart::default(); n],
        tried: vec![Vec2::zeros(); m],
        tried_starts: vec![SectionStart::default(); n],
        current: false,
    };
    minimize(&mut model, bounds, x, fx, iterations)
}

/// [`Model`] of F: residuals and their Jacobian at the current bends.
struct Descent<'a, 'p> {
    problem: &'a StepProblem<'p>,
    lambda: f64,
    r: Vec<Vec2>,
    jac: Vec<Vec<Vec2>>,
    /// Where each section starts at the current bends.
    starts: Vec<SectionStart>,
    /// Residuals and section starts of the last [`Model::value`].
    tried: Vec<Vec2>,
    tried_starts: Vec<SectionStart>,
    /// Whether `r` and `starts` are those of the last accepted point (moved there from
    /// `tried` on acceptance), so the next linearisation need not evaluate it again.
    current: bool,
}

impl Model for Descent<'_, '_> {
    fn linearise(
        &mut self,
        x: &[f64],
        _bounds: &[(f64, f64)],
        h: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
    ) -> Option<usize> {
        let fresh = !self.current;
        if fresh && !self.problem.residuals(x, &mut self.r, &mut self.starts) {
            return None;
        }
        // Points before section j do not move: their entries stay zero.
        self.problem
            .jacobian(x, &self.r, &self.starts, &mut self.jac);
        body_model(
            &self.jac,
            &self.starts,
            &self.r,
            self.lambda,
            WEIGHT_FLOOR,
            h,
            g,
        );
        Some(usize::from(fresh))
    }

    fn value(&mut self, x: &[f64]) -> Option<f64> {
        self.current = false;
        if !self
            .problem
            .residuals(x, &mut self.tried, &mut self.tried_starts)
        {
            return Some(f64::INFINITY);
        }
        Some(self.problem.errors_of_residuals(&self.tried).cost)
    }

    fn accepted(&mut self, f: f64, gain: f64) -> bool {
        std::mem::swap(&mut self.r, &mut self.tried);
        std::mem::swap(&mut self.starts, &mut self.tried_starts);
        self.current = true;
        gain <= 1e-12 * f.max(1e-12)
    }
}
