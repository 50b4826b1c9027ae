//! A change of variables that makes the OCP well conditioned for a first-order method.
//!
//! The cost Hessian `H` of the single-shooting OCP is badly conditioned: slow, smooth input
//! sequences move the predicted velocities and altitude a lot (eigenvalues ~1e4), sharp ones
//! are damped by the actuation weights (eigenvalues ~40). PANOC's L-BFGS cannot undo that,
//! and the collision penalty multiplies it. With the Cholesky factor `H_hover = L L^T` of the
//! Hessian at hover, the substitution `u = u_bar + L^{-T} w` gives a cost whose Hessian in
//! `w` is the identity at hover (and close to it elsewhere: the model is nonlinear only in
//! the thrust direction). Built once, at set-up.

use crate::ocp::{Ocp, OcpParams};

/// `u = u_bar + L^{-T} w` with `L L^T` the cost Hessian at hover.
#[derive(Debug, Clone)]
pub struct Preconditioner {
    n: usize,
    /// Lower-triangular `L`, row-major `n x n`.
    lower: Vec<f64>,
    /// `L^T`, row-major (upper triangular), for the back substitution.
    upper: Vec<f64>,
    /// Centre `u_bar` (hover).
    centre: Vec<f64>,
}

impl Preconditioner {
    /// Builds the preconditioner from the Hessian of `J` at hover (finite differences of the
    /// exact gradient), regularized by `1e-9 * max diag` before the Cholesky factorization.
    pub fn at_hover(ocp: &mut Ocp) -> Self {
        let n = ocp.settings.n_decision();
        let p = hover_params(ocp);
        let mut u = vec![0.0; n];
        ocp.hover_guess(&mut u);
        let centre = u.clone();
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut hess = vec![0.0; n * n];
        let h = 1e-5;
        for k in 0..n {
            let uk = u[k];
            u[k] = uk + h;
            ocp.augmented_cost_grad(&p, &u, 0.0, None, &mut gp);
            u[k] = uk - h;
            ocp.augmented_cost_grad(&p, &u, 0.0, None, &mut gm);
            u[k] = uk;
            for i in 0..n {
                hess[i * n + k] = (gp[i] - gm[i]) / (2.0 * h);
            }
        }
        for i in 0..n {
            for k in 0..i {
                let s = 0.5 * (hess[i * n + k] + hess[k * n + i]);
                hess[i * n + k] = s;
                hess[k * n + i] = s;
            }
        }
        let max_diag = (0..n).map(|i| hess[i * n + i]).fold(0.0f64, f64::max).max(1.0);
        for i in 0..n {
            hess[i * n + i] += 1e-9 * max_diag;
        }
        let lower = cholesky(&hess, n);
        let mut upper = vec![0.0; n * n];
        for i in 0..n {
            for k in 0..=i {
                upper[k * n + i] = lower[i * n + k];
            }
        }
        Preconditioner {
            n,
            lower,
            upper,
            centre,
        }
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no variables.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// `u = u_bar + L^{-T} w` (back substitution).
    pub fn to_u(&self, w: &[f64], u: &mut [f64]) {
        let n = self.n;
        for i in (0..n).rev() {
            let row = &self.upper[i * n..(i + 1) * n];
            let mut s = w[i];
            for k in i + 1..n {
                s -= row[k] * u[k];
            }
            u[i] = s / row[i];
        }
        for (ui, ci) in u.iter_mut().zip(self.centre.iter()) {
            *ui += ci;
        }
    }

    /// `w = L^T (u - u_bar)`.
    #[allow(clippy::needless_range_loop)]
    pub fn to_w(&self, u: &[f64], w: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let row = &self.upper[i * n..(i + 1) * n];
            w[i] = (i..n).map(|k| row[k] * (u[k] - self.centre[k])).sum();
        }
    }

    /// Gradient in `w` from the gradient in `u`: `grad_w = L^{-1} grad_u` (forward
    /// substitution), in place.
    pub fn gradient_to_w(&self, grad: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let row = &self.lower[i * n..(i + 1) * n];
            let mut s = grad[i];
            for k in 0..i {
                s -= row[k] * grad[k];
            }
            grad[i] = s / row[i];
        }
    }

    /// Norm of `d u_i / d w` for each `i` (the columns of `L^{-1}`): the size of a box row's
    /// gradient in `w`. Allocates (set-up only).
    pub fn input_gradient_norms(&self) -> Vec<f64> {
        let n = self.n;
        let mut norms = vec![0.0; n];
        let mut e = vec![0.0; n];
        for (i, norm) in norms.iter_mut().enumerate() {
            e.fill(0.0);
            e[i] = 1.0;
            self.gradient_to_w(&mut e);
            *norm = e.iter().map(|v| v * v).sum::<f64>().sqrt();
        }
        norms
    }
}

/// A hover state with walls far away, for set-up linearizations.
pub fn hover_params(ocp: &Ocp) -> OcpParams {
    let mut x0 = [0.0; crate::model::NX];
    x0[crate::model::idx::Z] = 1.0;
    for a in 0..crate::model::N_OBSTACLES {
        x0[crate::model::idx::D0 + a] = 5.0;
    }
    OcpParams {
        x0,
        z_ref_m: 1.0,
        vx_ref_mps: 0.0,
        vy_ref_mps: 0.0,
        u_prev: ocp.input_reference(),
        safety_distance_m: 1.0,
    }
}

/// Dense Cholesky `A = L L^T` of a symmetric positive definite row-major matrix.
fn cholesky(a: &[f64], n: usize) -> Vec<f64> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                l[i * n + i] = s.max(1e-12).sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Settings;

    #[test]
    fn round_trip_and_identity_hessian_at_hover() {
        let s = Settings::default();
        let mut ocp = Ocp::new(&s.model, &s.ocp);
        let pc = Preconditioner::at_hover(&mut ocp);
        let n = pc.len();
        let w: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 * 0.01 - 0.06).collect();
        let mut u = vec![0.0; n];
        pc.to_u(&w, &mut u);
        let mut w2 = vec![0.0; n];
        pc.to_w(&u, &mut w2);
        for i in 0..n {
            assert!((w[i] - w2[i]).abs() < 1e-9, "{i}: {} vs {}", w[i], w2[i]);
        }
        // J(w) near hover is quadratic with unit Hessian: J(w) - J(0) - g.w ~ |w|^2/2 ... check
        // the curvature along w by a second difference.
        let p = hover_params(&ocp);
        let f = |t: f64, ocp: &mut Ocp| {
            let wt: Vec<f64> = w.iter().map(|v| v * t).collect();
            let mut ut = vec![0.0; n];
            pc.to_u(&wt, &mut ut);
            ocp.cost(&p, &ut)
        };
        let t = 1e-3;
        let curv = (f(t, &mut ocp) - 2.0 * f(0.0, &mut ocp) + f(-t, &mut ocp)) / (t * t);
        let norm_sq: f64 = w.iter().map(|v| v * v).sum();
        assert!(
            (curv / norm_sq - 1.0).abs() < 1e-3,
            "curvature ratio {}",
            curv / norm_sq
        );
    }
}
