//! Orientation as exporters write it: which side of each one-sided surface is its front.
//!
//! Radiosity's surfaces are one-sided: a face receives and reflects light only on the side
//! from which its corners run counter-clockwise. Exporters do not all agree (game levels are
//! often wound clockwise from their playable space), so [`orient`] in
//! [`Orientation::Auto`] mode turns faces round before
//! meshing, in two steps:
//!
//! 1. **Consistency** (`pieces.rs`): faces that share an edge must run along it in opposite
//!    directions. Faces that agree across their two-face edges (edges of three or more faces
//!    link nothing) form components; a component wound against a neighbour along at least
//!    half of its boundary joins it, turned. The result is the connected pieces of one-sided
//!    faces, each turned to agree with the larger part (by area) of its piece.
//! 2. **Side** (`sides/`): each piece keeps its winding or is turned round as a whole, by the
//!    evidence of rays cast from points on its faces to both sides: the file's vertex normals
//!    where they agree strongly with one winding; else the light from point, spot and
//!    directional lights, skies and emitting surfaces' fronts each side passes on to the scene
//!    (weighted by how much of the scene that side sees); else, for a piece that emits, the side
//!    whose rays meet other geometry rather than escaping, and for one that does not, the side
//!    whose rays meet the fronts of pieces already decided. A piece no evidence decides
//!    clearly takes the side its weaker evidence favours, else the side facing the centre of
//!    the scene's bounds, else a fixed rule of its geometry.
//!
//! Nothing reads the winding a piece was given: faces are read in a canonical corner order
//! (the lesser of the corners as given and reversed), so `auto` on a scene and on a copy with
//! every face reversed gives the same faces.
//!
//! Two-sided materials are never turned. [`OrientationReport`] says what was turned, per
//! object, and how much of the light the surfaces' backs would catch ([`BackLight`]).

mod backs;
mod outlook;
mod pieces;
mod sides;

use std::time::Instant;

use glam::Vec3;
use radiosity_formfactor::sampling::{GOLDEN_GAMMA, mix64, unit_f32};
use radiosity_formfactor::{Visibility, VisibilityBuilder};
use radiosity_geom::newell;
use radiosity_scene::{Orientation, Polygon, Scene};

pub use backs::BackLight;

use crate::error::Result;

/// What one object's faces went through.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ObjectFlips {
    /// The object's name.
    pub name: String,
    /// Its faces (input polygons).
    pub n_faces: usize,
    /// Faces whose winding was reversed.
    pub faces_flipped: usize,
    /// Connected pieces with faces in this object that were turned round as a whole.
    pub pieces_flipped: usize,
}

/// What [`orient`] did to a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationReport {
    /// The mode it ran in.
    pub mode: Orientation,
    /// Connected pieces of one-sided faces found (0 unless the mode is `auto`).
    pub n_pieces: usize,
    /// Per scene object, in scene order.
    pub objects: Vec<ObjectFlips>,
    /// Rays cast to choose the pieces' sides and to measure [`OrientationReport::back_light`].
    pub rays: u64,
    /// Time the pass took, seconds.
    pub seconds: f64,
    /// How much of the lights' direct power lands on the backs of one-sided faces, after the
    /// pass.
    pub back_light: BackLight,
}

impl OrientationReport {
    /// Faces reversed in the whole scene.
    pub fn faces_flipped(&self) -> usize {
        self.objects.iter().map(|o| o.faces_flipped).sum()
    }

    /// Whether the scene was left as it was given.
    pub fn is_unchanged(&self) -> bool {
        self.faces_flipped() == 0 && self.mode != Orientation::TwoSided
    }

    /// The objects that had faces reversed.
    pub fn flipped_objects(&self) -> impl Iterator<Item = &ObjectFlips> + '_ {
        self.objects.iter().filter(|o| o.faces_flipped > 0)
    }
}

/// Brings the scene's fronts where its `mesh.orientation` setting says: `auto` turns faces
/// (see the module's documentation), `as-given` leaves them, `two-sided` makes every material
/// two-sided. Returns what it did; the scene stays valid.
pub fn orient(scene: &mut Scene) -> Result<OrientationReport> {
    let start = Instant::now();
    scene.validate()?;
    let mode = scene.mesh.orientation;
    if mode == Orientation::TwoSided {
        for material in &mut scene.materials {
            material.two_sided = true;
        }
    }
    let faces = Faces::new(scene);
    let visibility = faces.visibility()?;
    let mut flips = vec![false; faces.len()];
    let mut piece_flipped = Vec::new();
    let mut piece_of = Vec::new();
    let mut rays = 0;
    if mode == Orientation::Auto {
        let pieces = pieces::Pieces::new(scene, &faces);
        let sides = sides::choose(scene, &faces, &pieces, &visibility);
        rays += sides.rays;
        for (f, flip) in flips.iter_mut().enumerate() {
            let p = pieces.piece_of[f];
            if p != pieces::NONE {
                *flip = pieces.against[f] ^ sides.flip[p as usize];
            }
        }
        piece_flipped = sides.flip;
        piece_of = pieces.piece_of;
    }
    let mut objects: Vec<ObjectFlips> = scene
        .objects
        .iter()
        .map(|o| ObjectFlips {
            name: o.name.clone(),
            n_faces: o.polygons.len(),
            ..ObjectFlips::default()
        })
        .collect();
    let mut counted: Vec<(u32, u32)> = Vec::new();
    for (f, &(object, polygon)) in faces.ids.iter().enumerate() {
        let polygon = &mut scene.objects[object as usize].polygons[polygon as usize];
        if flips[f] {
            reverse(polygon);
            objects[object as usize].faces_flipped += 1;
        }
        if let Some(&p) = piece_of.get(f)
            && p != pieces::NONE
        {
            align_normals(polygon);
            if piece_flipped[p as usize] {
                counted.push((object, p));
            }
        }
    }
    counted.sort_unstable();
    counted.dedup();
    for (object, _) in counted {
        objects[object as usize].pieces_flipped += 1;
    }
    let back_light = backs::measure(scene, &faces, &visibility);
    rays += back_light.rays;
    Ok(OrientationReport {
        mode,
        n_pieces: piece_flipped.len(),
        objects,
        rays,
        seconds: start.elapsed().as_secs_f64(),
        back_light,
    })
}

/// Reverses a polygon's winding: its corners in the opposite order, with their normals and
/// texture coordinates.
fn reverse(polygon: &mut Polygon) {
    polygon.vertices.reverse();
    if let Some(uvs) = &mut polygon.uvs {
        uvs.reverse();
    }
    if let Some(normals) = &mut polygon.normals {
        normals.reverse();
    }
}

/// Turns a polygon's vertex normals round if they point, together, to its back: a face of a
/// piece then has the same normals whichever way the file wound it.
fn align_normals(polygon: &mut Polygon) {
    let normal = polygon.normal();
    if let Some(normals) = &mut polygon.normals
        && normals.iter().map(|n| n.dot(normal)).sum::<f32>() < 0.0
    {
        for n in normals.iter_mut() {
            *n = -*n;
        }
    }
}

/// Every polygon of the scene as a face, in scene order, with its triangles for rays.
pub(crate) struct Faces {
    /// (object, polygon within it) of each face.
    pub(crate) ids: Vec<(u32, u32)>,
    /// Whether each face's material is two-sided (never turned, and not in any piece).
    pub(crate) two_sided: Vec<bool>,
    /// Whether each face is given in its canonical winding (see [`canonical_order`]).
    pub(crate) canonical: Vec<bool>,
    /// Unit normal (as given), area and centroid of each face.
    pub(crate) normals: Vec<Vec3>,
    pub(crate) areas: Vec<f32>,
    pub(crate) centroids: Vec<Vec3>,
    /// Fan triangles of every face (from its corners in canonical order), and the face of
    /// each.
    pub(crate) triangles: Vec<[Vec3; 3]>,
    pub(crate) triangle_face: Vec<u32>,
    /// Range of each face's triangles in `triangles`.
    pub(crate) first_triangle: Vec<u32>,
}

impl Faces {
    fn new(scene: &Scene) -> Self {
        let n = scene.n_polygons();
        let mut faces = Faces {
            ids: Vec::with_capacity(n),
            two_sided: Vec::with_capacity(n),
            canonical: Vec::with_capacity(n),
            normals: Vec::with_capacity(n),
            areas: Vec::with_capacity(n),
            centroids: Vec::with_capacity(n),
            triangles: Vec::new(),
            triangle_face: Vec::new(),
            first_triangle: Vec::with_capacity(n + 1),
        };
        for (o, object) in scene.objects.iter().enumerate() {
            for (k, polygon) in object.polygons.iter().enumerate() {
                let f = faces.ids.len() as u32;
                faces.ids.push((o as u32, k as u32));
                faces
                    .two_sided
                    .push(scene.material(polygon.material).two_sided);
                let canonical = is_canonical(&polygon.vertices);
                let v = canonical_order(&polygon.vertices, canonical);
                let newell = newell(v.iter().map(|c| c.as_dvec3())).as_vec3();
                let normal = newell.normalize_or_zero();
                faces.canonical.push(canonical);
                faces.normals.push(if canonical { normal } else { -normal });
                faces.areas.push(0.5 * newell.length());
                faces
                    .centroids
                    .push(v.iter().copied().sum::<Vec3>() / v.len() as f32);
                faces.first_triangle.push(faces.triangles.len() as u32);
                for i in 1..v.len() - 1 {
                    faces.triangles.push([v[0], v[i], v[i + 1]]);
                    faces.triangle_face.push(f);
                }
            }
        }
        faces.first_triangle.push(faces.triangles.len() as u32);
        faces
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    /// The polygon of face `f`.
    pub(crate) fn polygon<'s>(&self, scene: &'s Scene, f: usize) -> &'s Polygon {
        let (o, k) = self.ids[f];
        &scene.objects[o as usize].polygons[k as usize]
    }

    /// The corners of face `f` in its canonical order.
    pub(crate) fn canonical_vertices(&self, scene: &Scene, f: usize) -> Vec<Vec3> {
        canonical_order(&self.polygon(scene, f).vertices, self.canonical[f])
    }

    /// The triangles of face `f`.
    pub(crate) fn triangles_of(&self, f: usize) -> &[[Vec3; 3]] {
        let (a, b) = (self.first_triangle[f], self.first_triangle[f + 1]);
        &self.triangles[a as usize..b as usize]
    }

    /// Rays against every face, each triangle tagged with its face.
    fn visibility(&self) -> Result<Visibility> {
        Ok(VisibilityBuilder::from_triangles(&self.triangles, &self.triangle_face).build()?)
    }
}

/// Whether `vertices` read, in the order given, no later than reversed, comparing corner by
/// corner and coordinate by coordinate: of a face and its reverse exactly one is canonical
/// (both if they are the same), so a copy of the scene wound the other way has the same
/// canonical faces, and every ray and sample the pass draws from them is the same.
fn is_canonical(vertices: &[Vec3]) -> bool {
    let forward = vertices.iter().flat_map(|v| v.to_array());
    let backward = vertices.iter().rev().flat_map(|v| v.to_array());
    forward
        .zip(backward)
        .map(|(a, b)| a.total_cmp(&b))
        .find(|o| o.is_ne())
        .is_none_or(std::cmp::Ordering::is_lt)
}

/// `vertices` in canonical order: as given if `canonical`, else reversed.
fn canonical_order(vertices: &[Vec3], canonical: bool) -> Vec<Vec3> {
    if canonical {
        vertices.to_vec()
    } else {
        vertices.iter().rev().copied().collect()
    }
}

/// A hash of `(a, b, c)` as a number in [0, 1) ([`mix64`] of a weighted sum): the pass's one
/// source of randomness, the same on any number of threads.
pub(crate) fn unit_random(a: u64, b: u64, c: u64) -> f32 {
    unit_f32(mix64(
        a.wrapping_mul(GOLDEN_GAMMA)
            .wrapping_add(b.wrapping_mul(0xBF58_476D_1CE4_E5B9))
            .wrapping_add(c.wrapping_mul(0x94D0_49BB_1331_11EB))
            .wrapping_add(0x2545_F491_4F6C_DD1D),
    ))
}

/// A uniform point on face `f` from the hash stream `(stream, i)`.
pub(crate) fn point_in_face(faces: &Faces, f: usize, stream: u64, i: u64) -> Vec3 {
    let triangles = faces.triangles_of(f);
    let areas: Vec<f32> = triangles
        .iter()
        .map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length())
        .collect();
    let total: f32 = areas.iter().sum();
    let mut pick = unit_random(stream, i, 1) * total;
    let mut k = 0;
    while k + 1 < triangles.len() && pick >= areas[k] {
        pick -= areas[k];
        k += 1;
    }
    point_on_triangle(
        &triangles[k],
        unit_random(stream, i, 2),
        unit_random(stream, i, 3),
    )
}

/// A uniform point on triangle `t` from two numbers in [0, 1).
fn point_on_triangle(t: &[Vec3; 3], u: f32, v: f32) -> Vec3 {
    let (u, v) = if u + v > 1.0 {
        (1.0 - u, 1.0 - v)
    } else {
        (u, v)
    };
    t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v
}

/// A cosine-distributed unit direction about unit `n` from two numbers in [0, 1).
pub(crate) fn cosine_direction(n: Vec3, u: f32, v: f32) -> Vec3 {
    let (a, b) = n.any_orthonormal_pair();
    let r = u.sqrt();
    let phi = std::f32::consts::TAU * v;
    let z = (1.0 - u).max(0.0).sqrt();
    (a * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use glam::{Vec3, vec3};
    use radiosity_scene::{Light, Material, Orientation, Scene, SceneBuilder, SkyDistribution};

    use super::{Faces, orient, pieces::Pieces};

    /// The six faces of a cube of side `size` with its lowest corner at `at`, counter-clockwise
    /// seen from outside.
    fn cube_faces(at: Vec3, size: f32) -> Vec<[Vec3; 4]> {
        let mut faces = Vec::new();
        for axis in 0..3 {
            // u × v = the axis, so (o, o + u, o + u + v, o + v) runs counter-clockwise about it.
            let (u, v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
            for far in [false, true] {
                let o = at + Vec3::AXES[axis] * if far { size } else { 0.0 };
                let mut quad = [o, o + u * size, o + (u + v) * size, o + v * size];
                if !far {
                    quad.reverse();
                }
                faces.push(quad);
            }
        }
        faces
    }

    /// A room (the cube of side 4, fronts inside) lit by a point light, around a block (the
    /// unit cube, fronts outside); `reverse(object, face)` says which faces are wound the
    /// other way.
    fn room(reverse: impl Fn(&str, usize) -> bool) -> Scene {
        let mut b = SceneBuilder::new("room");
        let grey = b.material(Material::diffuse("grey", Vec3::splat(0.5)));
        for (name, faces, inside) in [
            ("room", cube_faces(Vec3::ZERO, 4.0), true),
            ("block", cube_faces(vec3(1.5, 0.0, 1.5), 1.0), false),
        ] {
            for (k, mut face) in faces.into_iter().enumerate() {
                if inside != reverse(name, k) {
                    face.reverse();
                }
                b.polygon(name, &face, grey).unwrap();
            }
        }
        b.light(Light::point("bulb", vec3(2.0, 3.0, 2.5), Vec3::ONE))
            .unwrap();
        b.build().unwrap()
    }

    #[test]
    fn a_face_wound_against_its_closed_mesh_is_the_one_its_piece_turns() {
        let scene = room(|name, k| name == "block" && k == 3);
        let faces = Faces::new(&scene);
        let pieces = Pieces::new(&scene, &faces);
        assert_eq!(pieces.len(), 2);
        let against: Vec<usize> = (0..faces.len()).filter(|&f| pieces.against[f]).collect();
        assert_eq!(against, [6 + 3]);
    }

    #[test]
    fn meshes_that_meet_along_a_little_of_their_boundary_stay_apart() {
        // Two strips of four squares, wound against each other, sharing one edge.
        let mut b = SceneBuilder::new("strips");
        let lamp = b.material(Material::diffuse("lamp", Vec3::ZERO).with_emission(Vec3::ONE));
        for k in 0..4 {
            let x = k as f32;
            let a = [
                vec3(x, 0., 0.),
                vec3(x + 1., 0., 0.),
                vec3(x + 1., 1., 0.),
                vec3(x, 1., 0.),
            ];
            b.polygon("a", &a, lamp).unwrap();
            let mut c = a.map(|v| vec3(v.x + 3.0, v.y + 1.0, 0.0));
            c.reverse();
            b.polygon("b", &c, lamp).unwrap();
        }
        let scene = b.build().unwrap();
        let faces = Faces::new(&scene);
        let pieces = Pieces::new(&scene, &faces);
        assert_eq!(pieces.len(), 2);
        assert!(pieces.against.iter().all(|&a| !a));
    }

    #[test]
    fn a_room_and_block_wound_inside_out_are_turned_to_face_the_light() {
        let shipped = room(|_, _| false);
        for reverse in [
            &(|_: &str, _: usize| true) as &dyn Fn(&str, usize) -> bool,
            &|name: &str, _: usize| name == "block",
            &|name: &str, k: usize| name == "room" && k == 2,
        ] {
            let mut scene = room(reverse);
            let report = orient(&mut scene).unwrap();
            assert_eq!(scene.objects, shipped.objects, "{report:?}");
            assert!(report.back_light.fraction < 1e-3, "{report:?}");
        }
        let mut scene = room(|_, _| true);
        scene.mesh.orientation = Orientation::AsGiven;
        let report = orient(&mut scene).unwrap();
        assert!(report.back_light.is_most(), "{report:?}");
        assert_eq!(report.faces_flipped(), 0);
        let mut scene = shipped.clone();
        assert_eq!(orient(&mut scene).unwrap().faces_flipped(), 0);
    }

    /// A closed box (the unit cube, fronts outside) under a CIE overcast sky, alone or above a
    /// ground (fronts up) with the sun beside the sky; every face wound the other way when
    /// `inside_out`.
    fn box_outdoors(ground: bool, inside_out: bool) -> Scene {
        let mut b = SceneBuilder::new("outdoors");
        let grey = b.material(Material::diffuse("grey", Vec3::splat(0.5)));
        let mut faces: Vec<(&str, [Vec3; 4])> = cube_faces(Vec3::ZERO, 1.0)
            .into_iter()
            .map(|f| ("box", f))
            .collect();
        if ground {
            let (lo, hi) = (-4.0, 5.0);
            let quad = [
                vec3(lo, -0.25, lo),
                vec3(lo, -0.25, hi),
                vec3(hi, -0.25, hi),
                vec3(hi, -0.25, lo),
            ];
            faces.push(("ground", quad));
        }
        for (name, mut face) in faces {
            if inside_out {
                face.reverse();
            }
            b.polygon(name, &face, grey).unwrap();
        }
        b.light(Light::sky("sky", Vec3::ONE, SkyDistribution::CieOvercast))
            .unwrap();
        if ground {
            b.light(Light::directional(
                "sun",
                vec3(0.35, -0.6, 0.72),
                Vec3::splat(2.0),
            ))
            .unwrap();
        }
        b.build().unwrap()
    }

    #[test]
    fn a_box_under_the_sky_keeps_its_fronts_outside_and_its_reverse_is_turned_back() {
        for ground in [false, true] {
            let shipped = box_outdoors(ground, false);
            let mut scene = shipped.clone();
            let report = orient(&mut scene).unwrap();
            assert_eq!(report.faces_flipped(), 0, "ground {ground}: {report:?}");
            assert!(report.back_light.fraction < 1e-3, "{report:?}");

            let mut scene = box_outdoors(ground, true);
            let report = orient(&mut scene).unwrap();
            assert_eq!(
                scene.objects, shipped.objects,
                "ground {ground}: {report:?}"
            );
            let mut scene = box_outdoors(ground, true);
            scene.mesh.orientation = Orientation::AsGiven;
            let report = orient(&mut scene).unwrap();
            assert!(report.back_light.is_most(), "ground {ground}: {report:?}");
        }
    }
}
