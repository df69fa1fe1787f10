//! The JSON report of a solve: per-object area-weighted means and the solver's numbers.

use std::io::Write;
use std::path::Path;

use glam::DVec3;
use radiosity_solve::{OrientationReport, Solver};
use serde_json::json;

use crate::onto_gltf::OntoObject;

use crate::atomic::write_atomically;
use crate::error::{Error, Result};
use crate::groups::{GroupBooks, books_json, means_json};
use crate::solution::ObjectSummary;

/// The solver's side of a [`Report`].
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSummary {
    /// The form-factor method's name (`raycast`, `hemicube`, `analytic`).
    pub form_factors: String,
    /// Shots so far, lights included.
    pub shots: u64,
    /// Unshot power / emitted power.
    pub unshot_fraction: f64,
    /// Time spent shooting, seconds.
    pub seconds: f64,
    /// Number of patches (shooters).
    pub n_patches: usize,
    /// Number of leaf elements (receivers).
    pub n_elements: usize,
    /// Visibility rays traced.
    pub rays: u64,
    /// Emitted power, W per channel (scene in metres).
    pub emitted_power: [f64; 3],
    /// Absorbed power, W per channel.
    pub absorbed_power: [f64; 3],
    /// Power that left the scene (or was lost to form-factor error), W per channel.
    pub escaped_power: [f64; 3],
    /// Per channel, the fraction of the power surfaces shot that reached another surface
    /// ([`Solver::kept_fraction`]), which sizes the ambient term.
    pub kept_fraction: [f64; 3],
    /// The ambient radiosity the reported values include (W·m⁻², before each surface's
    /// reflectance; [`Solver::ambient`]), or `None` where they leave it out (a report made
    /// from a solver alone).
    pub ambient: Option<DVec3>,
    /// Each light group's energy books, in layer order (empty without layers).
    pub groups: Vec<GroupBooks>,
}

impl SolverSummary {
    /// The numbers of `solver`'s current state.
    pub fn from_solver(solver: &Solver) -> Self {
        let energy = solver.energy();
        Self {
            form_factors: solver.options().method.kind().name().to_owned(),
            shots: solver.shots(),
            unshot_fraction: solver.unshot_fraction(),
            seconds: solver.elapsed().as_secs_f64(),
            n_patches: solver.mesh().n_patches(),
            n_elements: solver.mesh().n_leaves(),
            rays: solver.rays(),
            emitted_power: energy.emitted.to_array(),
            absorbed_power: energy.absorbed.to_array(),
            escaped_power: energy.escaped.to_array(),
            kept_fraction: solver.kept_fraction().to_array(),
            ambient: None,
            groups: group_books(solver),
        }
    }
}

/// Each light group's energy books, in layer order.
fn group_books(solver: &Solver) -> Vec<GroupBooks> {
    solver
        .group_names()
        .iter()
        .enumerate()
        .map(|(g, name)| {
            let energy = solver.group_energy(g);
            GroupBooks {
                name: name.clone(),
                emitted_power: energy.emitted.to_array(),
                absorbed_power: energy.absorbed.to_array(),
                escaped_power: energy.escaped.to_array(),
                unshot_power: energy.unshot.to_array(),
            }
        })
        .collect()
}

/// Per-object means and the solver's numbers, as `radiosity --report` writes them.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// One entry per scene object, in scene order.
    pub objects: Vec<ObjectSummary>,
    /// The solver's numbers.
    pub solver: SolverSummary,
    /// What the orientation pass turned, when it turned anything or most of the direct light
    /// lands on backs (`None` otherwise, and in a report made from a solver alone).
    pub orientation: Option<OrientationReport>,
    /// After a bake onto the input's own mesh, how well each object's mesh holds the solution
    /// (`None` otherwise).
    pub onto_input: Option<Vec<OntoObject>>,
}

impl Report {
    /// The report as JSON: `{"objects": [{"name", "material", "area", "n_elements",
    /// "radiosity", "radiance"}...], "solver": {...}}`, radiosity in W·m⁻², radiance in
    /// W·sr⁻¹·m⁻².
    pub fn to_json(&self) -> serde_json::Value {
        let s = &self.solver;
        let mut report = json!({
            "objects": objects_json(&self.objects),
            "solver": {
                "form_factors": s.form_factors,
                "shots": s.shots,
                "unshot_fraction": s.unshot_fraction,
                "seconds": s.seconds,
                "n_patches": s.n_patches,
                "n_elements": s.n_elements,
                "rays": s.rays,
                "emitted_power": s.emitted_power,
                "absorbed_power": s.absorbed_power,
                "escaped_power": s.escaped_power,
                "kept_fraction": s.kept_fraction,
                "ambient": s.ambient.map(|a| a.to_array()),
            }
        });
        if !s.groups.is_empty() {
            report["solver"]["groups"] = books_json(&s.groups);
        }
        if let Some(o) = &self.orientation {
            report["orientation"] = orientation_json(o);
        }
        if let Some(objects) = &self.onto_input {
            let worst = objects.iter().map(|o| o.relative_rms).fold(0.0, f64::max);
            report["onto_input"] = json!({
                "worst_relative_rms": worst,
                "objects": objects.iter().map(|o| json!({
                    "name": o.name,
                    "vertices": o.vertices,
                    "triangles": o.triangles,
                    "relative_rms": o.relative_rms,
                    "coverage": o.coverage,
                })).collect::<Vec<_>>(),
            });
        }
        report
    }

    /// Writes the report as pretty JSON to `path`, whole or not at all.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let mut bytes = serde_json::to_vec_pretty(&self.to_json()).map_err(|e| Error::Encode {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        bytes.push(b'\n');
        write_atomically(path, |w| w.write_all(&bytes))
    }
}

/// The report's `objects`: per object `{"name", "material", "area", "n_elements",
/// "radiosity", "radiance"}` and, with layers, `"groups"`; also the `objects` a bake's extras
/// carry for relighting.
pub(crate) fn objects_json(objects: &[ObjectSummary]) -> serde_json::Value {
    serde_json::Value::Array(
        objects
            .iter()
            .map(|o| {
                let mut object = json!({
                    "name": o.name,
                    "material": o.materials.join(", "),
                    "area": o.area,
                    "n_elements": o.n_elements,
                    "radiosity": o.radiosity.to_array(),
                    "radiance": o.radiance.to_array(),
                });
                if !o.groups.is_empty() {
                    object["groups"] = means_json(&o.groups);
                }
                object
            })
            .collect(),
    )
}

/// The orientation pass's numbers: `{"mode", "pieces", "faces_flipped", "rays", "seconds",
/// "back_light_fraction", "objects": [{"name", "faces", "faces_flipped", "pieces_flipped"}]}`,
/// listing the objects that had faces turned.
fn orientation_json(o: &OrientationReport) -> serde_json::Value {
    json!({
        "mode": o.mode.name(),
        "pieces": o.n_pieces,
        "faces_flipped": o.faces_flipped(),
        "rays": o.rays,
        "seconds": o.seconds,
        "back_light_fraction": o.back_light.fraction,
        "objects": o.flipped_objects().map(|f| json!({
            "name": f.name,
            "faces": f.n_faces,
            "faces_flipped": f.faces_flipped,
            "pieces_flipped": f.pieces_flipped,
        })).collect::<Vec<_>>(),
    })
}
