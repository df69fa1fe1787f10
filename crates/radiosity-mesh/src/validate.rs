//! `Mesh::validate`: the invariants the solver and the display rely on, checked from scratch.

use glam::{DVec3, Vec3};

use crate::error::{Error, Result};
use crate::ids::{ElementId, PatchId, VertexId};
use crate::mesh::{Mesh, edge_key};

/// Element and patch areas must add up to their polygon's area within this, relative.
pub const AREA_TOLERANCE: f64 = 1e-6;

fn invalid(check: &'static str, detail: String) -> Error {
    Error::Invalid { check, detail }
}

/// The named arrays of a mesh, each with its length, for [`check_lengths`].
macro_rules! lengths {
    ($mesh:expr; $($array:ident),+) => {
        [$((stringify!($array), $mesh.$array.len())),+]
    };
}

/// That every array in `lengths` (name, length) has `expected` entries (`what` says why).
fn check_lengths(what: &str, expected: usize, lengths: &[(&str, usize)]) -> Result<()> {
    match lengths.iter().find(|&&(_, n)| n != expected) {
        Some((name, n)) => Err(invalid(
            "array lengths",
            format!("{name} has {n} entries, expected {expected} ({what})"),
        )),
        None => Ok(()),
    }
}

impl Mesh {
    /// Checks the mesh's invariants:
    /// - array lengths agree, ids are in range, the hierarchy and the patch → leaves table are
    ///   consistent;
    /// - every element and patch has a finite positive area, children add up to their parent;
    /// - each polygon's leaf areas and patch areas add up to its area within
    ///   [`AREA_TOLERANCE`] (accumulated in f64);
    /// - every leaf lies in its patch (on its plane, inside its edges);
    /// - the [display triangulation](Mesh::display) covers each leaf's area and is conforming:
    ///   every edge inside a welded surface is used by exactly two triangles, with opposite
    ///   orientations, and an edge used once lies on a polygon edge that is not welded (a
    ///   surface boundary, a crease or a material boundary). A T-vertex shows as an edge used
    ///   once inside a surface.
    pub fn validate(&self) -> Result<()> {
        self.validate_structure()?;
        self.validate_areas()?;
        self.validate_containment()?;
        self.validate_display()
    }

    /// How far an area computed from element `e`'s f32 vertices may be off: `relative` of its
    /// area, plus its perimeter times the rounding of a coordinate (new midpoints are rounded
    /// to f32, which moves them off their edge by up to half an ulp of the coordinates).
    fn rounding_tolerance(&self, e: ElementId, relative: f64) -> f64 {
        let v = self.element_vertices(e);
        let magnitude = v
            .iter()
            .map(|x| self.positions[x.index()].abs().max_element())
            .fold(0.0, f32::max);
        let perimeter = 4.0 * self.element_longest_edge(e);
        relative * f64::from(self.element_areas[e.index()])
            + 2.0 * f64::from(perimeter * magnitude * f32::EPSILON)
    }

    fn validate_structure(&self) -> Result<()> {
        let ne = self.n_elements();
        let np = self.n_patches();
        check_lengths(
            "one per element",
            ne,
            &lengths!(self; element_vertices, element_centres, element_normals,
                element_reflectance, element_emission, element_two_sided, element_patch,
                element_polygon, element_object, element_parent, element_first_child,
                element_level),
        )?;
        check_lengths(
            "one per patch",
            np,
            &lengths!(self; patch_centres, patch_normals, patch_corners, patch_n_corners,
                patch_reflectance, patch_emission, patch_material, patch_polygon, patch_object),
        )?;
        check_lengths(
            "one more than patches",
            np + 1,
            &lengths!(self; patch_leaf_offsets),
        )?;
        check_lengths(
            "one per vertex",
            self.n_vertices(),
            &lengths!(self; vertex_normals),
        )?;
        for (e, v) in self.element_vertices.iter().enumerate() {
            let n = if v[3] == VertexId::NONE { 3 } else { 4 };
            if v[..n].iter().any(|x| x.index() >= self.n_vertices()) {
                return Err(invalid(
                    "vertex ids",
                    format!("element {e} has vertices {v:?}"),
                ));
            }
            if self.element_patch[e].index() >= np
                || self.element_polygon[e] as usize >= self.n_polygons()
            {
                return Err(invalid(
                    "ids",
                    format!(
                        "element {e} in patch {} polygon {}",
                        self.element_patch[e], self.element_polygon[e]
                    ),
                ));
            }
            if let Some(children) = self.element_children(ElementId(e as u32)) {
                for c in children {
                    if c.index() >= ne || self.element_parent[c.index()] != ElementId(e as u32) {
                        return Err(invalid(
                            "hierarchy",
                            format!("element {e} lists child {c} whose parent differs"),
                        ));
                    }
                }
            }
        }
        let mut n_leaves = 0;
        for p in 0..np {
            let list = self.patch_elements(PatchId(p as u32));
            for &e in list {
                if self.element_patch[e.index()] != PatchId(p as u32) || !self.is_leaf(e) {
                    return Err(invalid(
                        "patch elements",
                        format!("patch {p} lists element {e}, a non-leaf or in another patch"),
                    ));
                }
            }
            n_leaves += list.len();
        }
        let actual = (0..ne)
            .filter(|&e| self.element_first_child[e] == ElementId::NONE)
            .count();
        if n_leaves != actual {
            return Err(invalid(
                "patch elements",
                format!("patches list {n_leaves} leaves, the mesh has {actual}"),
            ));
        }
        Ok(())
    }

    fn validate_areas(&self) -> Result<()> {
        for (e, &a) in self.element_areas.iter().enumerate() {
            if !(a.is_finite() && a > 0.0) {
                return Err(invalid(
                    "positive areas",
                    format!("element {e} has area {a}"),
                ));
            }
            if let Some(children) = self.element_children(ElementId(e as u32)) {
                let sum: f64 = children
                    .iter()
                    .map(|c| f64::from(self.element_areas[c.index()]))
                    .sum();
                if (sum - f64::from(a)).abs() > self.rounding_tolerance(ElementId(e as u32), 1e-6) {
                    return Err(invalid(
                        "area conservation",
                        format!("children of element {e} have area {sum}, the element {a}"),
                    ));
                }
            }
        }
        for (p, &a) in self.patch_areas.iter().enumerate() {
            if !(a.is_finite() && a > 0.0) {
                return Err(invalid("positive areas", format!("patch {p} has area {a}")));
            }
        }
        let mut element_sum = vec![0.0f64; self.n_polygons()];
        for &e in &self.leaves {
            element_sum[self.element_polygon[e.index()] as usize] +=
                f64::from(self.element_areas[e.index()]);
        }
        let mut patch_sum = vec![0.0f64; self.n_polygons()];
        for (p, &a) in self.patch_areas.iter().enumerate() {
            patch_sum[self.patch_polygon[p] as usize] += f64::from(a);
        }
        for (i, &area) in self.polygon_area.iter().enumerate() {
            for (what, sum) in [("elements", element_sum[i]), ("patches", patch_sum[i])] {
                if (sum - area).abs() > AREA_TOLERANCE * area || sum.is_nan() {
                    return Err(invalid(
                        "area conservation",
                        format!(
                            "the {what} of polygon {i} add up to {sum}, the polygon's area is {area} (relative error {:.2e})",
                            (sum - area) / area
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate_containment(&self) -> Result<()> {
        for &e in &self.leaves {
            let p = self.element_patch[e.index()];
            let corners: Vec<DVec3> = self.patch_corners(p).iter().map(|c| c.as_dvec3()).collect();
            let normal = self.patch_normals[p.index()].as_dvec3();
            let diameter = corners
                .iter()
                .flat_map(|a| corners.iter().map(move |b| a.distance(*b)))
                .fold(0.0, f64::max);
            let magnitude = corners
                .iter()
                .map(|c| c.abs().max_element())
                .fold(0.0, f64::max);
            // Lattice vertices are rounded to f32: allow a few ulps of the coordinates.
            let tol = 1e-5 * diameter + 4.0 * f64::from(f32::EPSILON) * magnitude;
            for &v in self.element_vertices(e) {
                let x = self.positions[v.index()].as_dvec3();
                if (x - corners[0]).dot(normal).abs() > tol {
                    return Err(invalid(
                        "elements in patch",
                        format!("vertex {v} of element {e} is off the plane of patch {p}"),
                    ));
                }
                for k in 0..corners.len() {
                    let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
                    let inward = normal.cross(b - a).normalize_or_zero();
                    if (x - a).dot(inward) < -tol {
                        return Err(invalid(
                            "elements in patch",
                            format!("vertex {v} of element {e} lies outside edge {k} of patch {p}"),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether the segment `u`–`v` lies on a polygon edge that is not welded.
    fn on_free_polygon_edge(&self, polygon: usize, u: Vec3, v: Vec3) -> bool {
        let (a, b) = (
            self.polygon_first_corner[polygon] as usize,
            self.polygon_first_corner[polygon + 1] as usize,
        );
        let corners = &self.polygon_corners[a..b];
        let (u, v) = (u.as_dvec3(), v.as_dvec3());
        (0..corners.len()).any(|k| {
            if self.polygon_edge_welded[a + k] {
                return false;
            }
            let (p, q) = (
                corners[k].as_dvec3(),
                corners[(k + 1) % corners.len()].as_dvec3(),
            );
            let length = p.distance(q);
            let magnitude = p.abs().max_element().max(q.abs().max_element());
            let tol = 1e-5 * length + 4.0 * f64::from(f32::EPSILON) * magnitude;
            let dir = (q - p) / length;
            [u, v].iter().all(|&x| {
                let t = (x - p).dot(dir);
                t >= -tol && t <= length + tol && (x - p - dir * t).length() <= tol
            })
        })
    }

    fn validate_display(&self) -> Result<()> {
        let display = self.display();
        let mut covered = vec![0.0f64; self.n_elements()];
        let mut uses: Vec<(u64, bool, u32)> = Vec::with_capacity(3 * display.triangles.len());
        for (t, (tri, &e)) in display
            .triangles
            .iter()
            .zip(&display.triangle_element)
            .enumerate()
        {
            let [a, b, c] = tri.map(|v| self.positions[v.index()].as_dvec3());
            let area = 0.5
                * (b - a)
                    .cross(c - a)
                    .dot(self.element_normals[e.index()].as_dvec3());
            if area <= 0.0 || area.is_nan() {
                return Err(invalid(
                    "display triangles",
                    format!("triangle {t} {tri:?} of element {e} has signed area {area}"),
                ));
            }
            covered[e.index()] += area;
            for k in 0..3 {
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                uses.push((edge_key(u, v), u.0 < v.0, t as u32));
            }
        }
        for &e in &self.leaves {
            let (got, want) = (covered[e.index()], f64::from(self.element_areas[e.index()]));
            if (got - want).abs() > self.rounding_tolerance(e, 1e-5) {
                return Err(invalid(
                    "display triangles",
                    format!("element {e} has area {want}, its triangles cover {got}"),
                ));
            }
        }
        uses.sort_unstable_by_key(|u| u.0);
        let mut i = 0;
        while i < uses.len() {
            let mut j = i + 1;
            while j < uses.len() && uses[j].0 == uses[i].0 {
                j += 1;
            }
            let (u, v) = (
                VertexId((uses[i].0 >> 32) as u32),
                VertexId(uses[i].0 as u32),
            );
            match j - i {
                1 => {
                    let e = display.triangle_element[uses[i].2 as usize];
                    let polygon = self.element_polygon[e.index()] as usize;
                    if !self.on_free_polygon_edge(
                        polygon,
                        self.positions[u.index()],
                        self.positions[v.index()],
                    ) {
                        return Err(invalid(
                            "no t-vertex",
                            format!(
                                "edge {u}–{v} of element {e} is used by one display triangle but lies inside a surface"
                            ),
                        ));
                    }
                }
                2 if uses[i].1 != uses[i + 1].1 => {}
                2 => {
                    return Err(invalid(
                        "display triangles",
                        format!(
                            "edge {u}–{v} is used twice in the same direction (a flipped triangle)"
                        ),
                    ));
                }
                n => {
                    return Err(invalid(
                        "display triangles",
                        format!("edge {u}–{v} is used by {n} triangles"),
                    ));
                }
            }
            i = j;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::ElementId;

    /// A 4 × 4 grid on the unit square, built through the public path.
    fn grid() -> Mesh {
        use radiosity_scene::*;
        use std::sync::Arc;
        let at = SourceLocation::new(Arc::from(std::path::Path::new("t.json")), None);
        let mut material = Material::default_grey(at.clone());
        material.emission = Vec3::ONE;
        let polygon = Polygon {
            vertices: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            normals: None,
            uvs: None,
            material: MaterialId(0),
            smoothing_group: 0,
            source: at,
        };
        let scene = Scene {
            objects: vec![Object {
                name: "q".into(),
                polygons: vec![polygon],
            }],
            materials: vec![material],
            lights: vec![],
            camera: Camera::framing(Vec3::ZERO, Vec3::ONE),
            mesh: MeshSettings {
                patch_size: Some(0.5),
                element_size: Some(0.25),
                ..Default::default()
            },
            solver: SolverSettings::default(),
            warnings: vec![],
            source: "t.json".into(),
        };
        Mesh::from_scene(&scene).expect("meshes")
    }

    #[test]
    fn a_forgotten_hanging_vertex_is_a_t_vertex() {
        let mut mesh = grid();
        mesh.refine(&[ElementId(0)]).expect("refines");
        mesh.validate().expect("valid with the midpoints");
        // Without the midpoint table the neighbours ignore the new vertices: T-vertices.
        mesh.midpoints.clear();
        match mesh.validate() {
            Err(Error::Invalid {
                check: "no t-vertex",
                ..
            }) => {}
            other => panic!("expected a t-vertex, got {other:?}"),
        }
    }

    #[test]
    fn lost_area_and_stray_elements_are_found() {
        let mut mesh = grid();
        mesh.element_areas[3] *= 1.001;
        assert!(matches!(
            mesh.validate(),
            Err(Error::Invalid {
                check: "area conservation",
                ..
            })
        ));

        let mut mesh = grid();
        let last = mesh.n_vertices() - 1;
        mesh.positions[last] += Vec3::new(0.3, 0.0, 0.0);
        assert!(mesh.validate().is_err());

        let mut mesh = grid();
        mesh.element_patch[0] = crate::PatchId(3);
        assert!(matches!(
            mesh.validate(),
            Err(Error::Invalid {
                check: "patch elements",
                ..
            })
        ));
    }

    #[test]
    fn an_array_of_the_wrong_length_is_named() {
        let mut mesh = grid();
        mesh.patch_emission.pop();
        match mesh.validate() {
            Err(Error::Invalid {
                check: "array lengths",
                detail,
            }) => assert!(detail.starts_with("patch_emission has"), "{detail}"),
            other => panic!("expected an array length error, got {other:?}"),
        }
    }
}
