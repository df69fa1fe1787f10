//! Light groups kept as layers. Radiosity is linear in the emitters: the solution of a scene
//! is the sum of the solutions for each group of emitters alone. So one solve keeps, beside the
//! total, each group's radiosity and unshot radiosity, and every shot moves each group's share
//! of the shooter's unshot power with the total, over the same form factors.

use glam::DVec3;

use super::Solution;
use super::report::Energy;

/// Per light group: its share of the solution.
#[derive(Debug)]
pub(super) struct Layers {
    /// The groups' names, in layer order.
    pub(super) names: Vec<String>,
    /// Per leaf and group, leaf-major (`k · n + g`): radiosity B, W·m⁻².
    pub(super) radiosity: Vec<DVec3>,
    /// Per group: the power books.
    pub(super) energy: Vec<Energy>,
}

impl Layers {
    /// The number of groups.
    pub(super) fn n(&self) -> usize {
        self.names.len()
    }

    /// Group `g`'s radiosity per leaf.
    pub(super) fn radiosity_of(&self, g: usize) -> Vec<DVec3> {
        let n = self.n();
        assert!(g < n, "group {g} of {n}");
        self.radiosity.iter().skip(g).step_by(n).copied().collect()
    }

    /// Each group's share of the ambient term `total`.
    pub(super) fn ambient_shares(&self, total: DVec3, _solution: &Solution) -> Vec<DVec3> {
        vec![total / self.n() as f64; self.n()]
    }
}
