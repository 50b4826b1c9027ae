//! The problem an OpEn backend (`solver/open.rs`) solves: the paper's OCP ([`Ocp`], with the
//! row scales of `constraint_scaling`) or the K-plane OCP of `docs/ocp_planes.md`
//! ([`PlanesOcp`], unit row scales: the hover scales of the five axes do not carry over to
//! arbitrary planes), behind one dispatch. Both are built once; nothing here allocates.

use crate::ocp::planes::{PlanesOcp, PlanesParams};
use crate::ocp::{Ocp, OcpParams};

/// The parameters of one solve.
#[derive(Debug, Clone, Copy)]
pub(super) enum Params<'a> {
    /// The paper's OCP.
    Axes(&'a OcpParams),
    /// The K-plane OCP.
    Planes(&'a PlanesParams),
}

impl Params<'_> {
    /// Whether the start is already inside some row's safety distance (no feasible point).
    pub(super) fn starts_inside(&self) -> bool {
        match self {
            Params::Axes(p) => PlanesParams::from_axes(p).starts_inside(),
            Params::Planes(p) => p.starts_inside(),
        }
    }
}

/// Both OCPs with their rollout workspaces.
#[derive(Debug, Clone)]
pub(super) struct Problems {
    /// The paper's OCP (also the source of the settings, the hover guess, the row scales).
    pub(super) ocp: Ocp,
    /// The K-plane OCP.
    pub(super) planes: PlanesOcp,
}

impl Problems {
    /// `psi(u)` (see [`Ocp::augmented_cost`]).
    pub(super) fn augmented_cost(&mut self, p: Params, u: &[f64], c: f64, y: Option<&[f64]>) -> f64 {
        match p {
            Params::Axes(p) => self.ocp.augmented_cost(p, u, c, y),
            Params::Planes(p) => self.planes.augmented_cost(p, u, c, y),
        }
    }

    /// `psi(u)` and its gradient (see [`Ocp::augmented_cost_grad`]).
    pub(super) fn augmented_cost_grad(
        &mut self,
        p: Params,
        u: &[f64],
        c: f64,
        y: Option<&[f64]>,
        grad: &mut [f64],
    ) -> f64 {
        match p {
            Params::Axes(p) => self.ocp.augmented_cost_grad(p, u, c, y, grad),
            Params::Planes(p) => self.planes.augmented_cost_grad(p, u, c, y, grad),
        }
    }

    /// The constraint values into `g[..m]`; returns `m`.
    pub(super) fn constraints(&mut self, p: Params, u: &[f64], g: &mut [f64]) -> usize {
        match p {
            Params::Axes(p) => {
                let m = self.ocp.settings.n_constraints();
                self.ocp.constraints(p, u, &mut g[..m]);
                m
            }
            Params::Planes(p) => {
                let m = self.planes.n_constraints(p);
                self.planes.constraints(p, u, &mut g[..m]);
                m
            }
        }
    }

    /// Cost and maximum violation [m] of `u`.
    pub(super) fn cost_and_violation(&mut self, p: Params, u: &[f64]) -> (f64, f64) {
        match p {
            Params::Axes(p) => self.ocp.cost_and_violation(p, u),
            Params::Planes(p) => self.planes.cost_and_violation(p, u),
        }
    }
}
