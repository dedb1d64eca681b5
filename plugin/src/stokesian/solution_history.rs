//! Starting guesses for the iterative solves of a sequence of nearby configurations (the
//! stages and steps of time stepping): the last few solutions, combined with the weights
//! that best rebuild the new configuration from theirs.
//!
//! With configurations `c_0` (the latest) ... `c_k` and their solutions `x_j = x(c_j)`, the
//! guess at `c` is
//!
//! ```text
//! x_0 + sum_j b_j (x_j - x_0),   b = argmin | (c - c_0) - sum_j b_j (c_j - c_0) |,
//! ```
//!
//! an affine combination (the weights `1 - sum b_j, b_1, ...` add up to one). For a
//! solution smooth in the configuration, `x(c) = x_0 + J (c - c_0) + O(|c - c_0|^2)`, so
//! the guess is exact to first order in the moves wherever `c - c_0` lies in the span of
//! the earlier moves, and never worse than `x_0` to first order elsewhere: its residual is
//! second order in the step where the last solution's alone is first order. Along a
//! trajectory the moves of successive Runge-Kutta stages span nearly the direction of
//! motion, which is what this captures. (The same idea predicts induced dipoles in
//! polarisable molecular dynamics from earlier steps; here the weights come from the
//! configurations themselves, so unequal stage times and steps need no special case.)
//!
//! A move nearly in the span of the later ones is dropped (its orthogonal part below
//! [`INDEPENDENT`] of its length), so no weight is large from a near-dependence and an
//! error `e` in a stored solution reaches the guess as at most about `e / INDEPENDENT`
//! times the move ratio. The guess only starts the iterations: the solve stops on the
//! same residual test whatever it started from.

use crate::dense::dot;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Solutions kept: the latest and two earlier ones (the moves of the last two stages or
/// steps).
pub(crate) const KEPT: usize = 3;

/// A move enters the least squares only if its part orthogonal to the later moves is at
/// least this share of its length.
pub(crate) const INDEPENDENT: f64 = 1e-3;

/// One solved configuration: its sphere centres and solution.
struct Solved {
    centres: Vec<Vector3<f64>>,
    solution: Vec<f64>,
}

/// The last [`KEPT`] solved configurations of a sequence, newest first.
#[derive(Default)]
pub(crate) struct SolutionHistory {
    solved: VecDeque<Solved>,
}

impl SolutionHistory {
    /// An empty history.
    pub(crate) fn new() -> Self {
        Self {
            solved: VecDeque::with_capacity(KEPT),
        }
    }

    /// Whether nothing is recorded.
    pub(crate) fn is_empty(&self) -> bool {
        self.solved.is_empty()
    }

    /// Records the solution at `centres`; a solution of another length (other spheres or
    /// bodies) or at other sphere counts starts the history afresh.
    pub(crate) fn push(&mut self, centres: &[Vector3<f64>], solution: &[f64]) {
        if self
            .solved
            .front()
            .is_some_and(|s| s.centres.len() != centres.len() || s.solution.len() != solution.len())
        {
            self.solved.clear();
        }
        if self.solved.len() == KEPT {
            self.solved.pop_back();
        }
        self.solved.push_front(Solved {
            centres: centres.to_vec(),
            solution: solution.to_vec(),
        });
    }

    /// Keeps the latest solution only (tests compare the extrapolated start with it).
    #[cfg(test)]
    pub(crate) fn keep_latest_only(&mut self) {
        self.solved.truncate(1);
    }

    /// The guess at `centres` (module doc) for a solution of length `len`; `difference(p,
    /// q)` is `p - q` (in a periodic cell its minimum image: a body wrapped into the cell
    /// has not moved). `None` when nothing recorded fits.
    pub(crate) fn guess(
        &self,
        centres: &[Vector3<f64>],
        len: usize,
        difference: impl Fn(&Vector3<f64>, &Vector3<f64>) -> Vector3<f64>,
    ) -> Option<Vec<f64>> {
        let latest = self.solved.front()?;
        if latest.centres.len() != centres.len() || latest.solution.len() != len {
            return None;
        }
        let moved = |c: &[Vector3<f64>]| -> Vec<f64> {
            c.iter()
                .zip(&latest.centres)
                .flat_map(|(p, q)| {
                    let d = difference(p, q);
                    [d.x, d.y, d.z]
                })
                .collect()
        };
        let target = moved(centres);
        // Gram-Schmidt of the earlier moves, newest first; `basis` orthonormal, `weights[k]`
        // the coefficients of basis vector k in the moves kept.
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let mut weights: Vec<Vec<f64>> = Vec::new();
        let mut kept: Vec<&Solved> = Vec::new();
        for earlier in self.solved.iter().skip(1) {
            let mut v = moved(&earlier.centres);
            let length = norm(&v);
            let mut w = vec![0.0; kept.len() + 1];
            for (q, wq) in basis.iter().zip(&weights) {
                let along = dot(q, &v);
                for (vi, qi) in v.iter_mut().zip(q) {
                    *vi -= along * qi;
                }
                for (wi, qi) in w.iter_mut().zip(wq) {
                    *wi -= along * qi;
                }
            }
            let orthogonal = norm(&v);
            if length == 0.0 || orthogonal < INDEPENDENT * length {
                continue;
            }
            v.iter_mut().for_each(|x| *x /= orthogonal);
            w.iter_mut().for_each(|x| *x /= orthogonal);
            w[kept.len()] = 1.0 / orthogonal;
            basis.push(v);
            weights.push(w);
            kept.push(earlier);
        }
        let mut b = vec![0.0; kept.len()];
        for (q, wq) in basis.iter().zip(&weights) {
            let along = dot(q, &target);
            for (bi, wi) in b.iter_mut().zip(wq) {
                *bi += along * wi;
            }
        }
        let mut guess = latest.solution.clone();
        for (earlier, bj) in kept.iter().zip(&b) {
            for ((g, x), x0) in guess
                .iter_mut()
                .zip(&earlier.solution)
                .zip(&latest.solution)
            {
                *g += bj * (x - x0);
            }
        }
        Some(guess)
    }
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    impl SolutionHistory {
        fn latest(&self) -> Option<&[f64]> {
            self.solved.front().map(|s| s.solution.as_slice())
        }
    }

    fn plain(p: &Vector3<f64>, q: &Vector3<f64>) -> Vector3<f64> {
        p - q
    }

    /// Two spheres at `s` along a fixed line and its normal, and a solution affine in
    /// their centres plus a quadratic term of size `curvature`.
    fn at(s: f64, t: f64) -> Vec<Vector3<f64>> {
        vec![
            Vector3::new(s, 0.3 * t, 0.0),
            Vector3::new(2.5 - 0.5 * s, 1.0 + t, 0.2 * s),
        ]
    }

    fn solution(c: &[Vector3<f64>], curvature: f64) -> Vec<f64> {
        let (p, q) = (c[0], c[1]);
        vec![
            1.0 + 2.0 * p.x - q.y + curvature * p.x * p.x,
            -0.5 + p.y + 3.0 * q.z + curvature * q.y * q.y,
            0.25 * q.x - p.x + curvature * p.x * q.x,
        ]
    }

    fn distance(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn an_affine_solution_is_guessed_exactly_within_the_span_of_the_moves() {
        // Three configurations on a plane through the moves, the fourth in that plane: the
        // guess of an affine solution is exact (to rounding), where the last solution is
        // off by the first-order change.
        let mut history = SolutionHistory::new();
        for (s, t) in [(0.0, 0.0), (0.1, 0.02), (0.25, 0.01)] {
            history.push(&at(s, t), &solution(&at(s, t), 0.0));
        }
        let new = at(0.4, 0.05);
        let exact = solution(&new, 0.0);
        let guess = history.guess(&new, 3, plain).unwrap();
        assert!(distance(&guess, &exact) < 1e-13, "{guess:?} {exact:?}");
        assert!(distance(history.latest().unwrap(), &exact) > 0.1);
    }

    #[test]
    fn the_guess_error_is_second_order_in_the_step() {
        // Along a curved solution, halving the step divides the guess's error by about
        // four (second order) and the last solution's by about two (first order).
        let errors = |h: f64| {
            let mut history = SolutionHistory::new();
            for k in 0..3 {
                let s = h * k as f64;
                history.push(&at(s, 0.0), &solution(&at(s, 0.0), 1.0));
            }
            let new = at(3.0 * h, 0.0);
            let exact = solution(&new, 1.0);
            let guess = history.guess(&new, 3, plain).unwrap();
            (
                distance(&guess, &exact),
                distance(history.latest().unwrap(), &exact),
            )
        };
        // The solution's second differences are exact for a quadratic: the ratio is 4 to
        // rounding; the last solution's error is `h x' + O(h^2)`, so about 2.
        let (g1, l1) = errors(0.01);
        let (g2, l2) = errors(0.005);
        assert!((g1 / g2 - 4.0).abs() < 0.01, "guess ratio {}", g1 / g2);
        assert!((l1 / l2 - 2.0).abs() < 0.05, "latest ratio {}", l1 / l2);
        assert!(g1 < 0.2 * l1, "guess {g1:e}, latest {l1:e}");
    }

    #[test]
    fn a_move_along_the_later_ones_gets_no_weight_and_a_repeat_is_the_latest() {
        // The second configuration equals the newest: its move is zero and dropped; the
        // guess uses the other move only, and a repeat of the newest configuration returns
        // its solution unchanged.
        let mut history = SolutionHistory::new();
        for s in [0.0, 0.2, 0.2] {
            history.push(&at(s, 0.0), &solution(&at(s, 0.0), 0.0));
        }
        let new = at(0.5, 0.0);
        let guess = history.guess(&new, 3, plain).unwrap();
        assert!(distance(&guess, &solution(&new, 0.0)) < 1e-13);
        let again = history.guess(&at(0.2, 0.0), 3, plain).unwrap();
        assert_eq!(again, history.latest().unwrap());
    }

    #[test]
    fn a_periodic_wrap_is_no_move() {
        // The newest configuration has its first sphere wrapped by the cell side 10: with
        // the minimum image the guess is the one from the unwrapped history.
        let side = 10.0;
        let image =
            |p: &Vector3<f64>, q: &Vector3<f64>| (p - q).map(|d| d - side * (d / side).round());
        let mut wrapped = SolutionHistory::new();
        let mut unwrapped = SolutionHistory::new();
        for s in [0.0, 0.1, 0.2] {
            let c = at(s, 0.05 * s * s);
            let x = solution(&c, 1.0);
            unwrapped.push(&c, &x);
            let mut w = c.clone();
            if s == 0.2 {
                w[0].y += side;
            }
            wrapped.push(&w, &x);
        }
        let new = at(0.3, 0.0045);
        let guess = wrapped.guess(&new, 3, image).unwrap();
        let reference = unwrapped.guess(&new, 3, plain).unwrap();
        assert!(distance(&guess, &reference) < 1e-12);
        assert!(
            distance(&guess, &solution(&new, 1.0))
                < 0.1 * distance(unwrapped.latest().unwrap(), &solution(&new, 1.0))
        );
    }

    #[test]
    fn other_sizes_give_no_guess_and_restart_the_history() {
        let mut history = SolutionHistory::new();
        assert!(history.guess(&at(0.0, 0.0), 3, plain).is_none());
        history.push(&at(0.0, 0.0), &[1.0, 2.0, 3.0]);
        assert!(history.guess(&at(0.1, 0.0), 4, plain).is_none());
        assert!(history.guess(&at(0.1, 0.0)[..1], 3, plain).is_none());
        history.push(&at(0.1, 0.0), &[1.0, 2.0]);
        assert_eq!(history.solved.len(), 1);
        assert_eq!(history.latest().unwrap(), [1.0, 2.0]);
    }
}
