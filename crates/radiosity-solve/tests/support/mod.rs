//! Helpers shared by the solver's tests.

use glam::DVec3;
use radiosity_scene::Scene;
use radiosity_solve::Solver;

/// Each object's area-weighted mean radiosity over its leaves, W·m⁻².
pub fn object_means(scene: &Scene, solver: &Solver) -> Vec<DVec3> {
    let mesh = solver.mesh();
    let mut sums = vec![(DVec3::ZERO, 0.0); scene.objects.len()];
    for (k, e) in solver.leaves().iter().enumerate() {
        let a = f64::from(mesh.element_areas()[e.index()]);
        let o = mesh.element_object()[e.index()] as usize;
        sums[o].0 += solver.radiosity()[k] * a;
        sums[o].1 += a;
    }
    sums.into_iter().map(|(s, a)| s / a).collect()
}
