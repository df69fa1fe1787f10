//! Test and benchmark fixtures: closed-form form factors, subdivided quads and discs, and the
//! surface-to-surface form factor integrated over receiver elements through the public API.
#![allow(dead_code)]

use std::f64::consts::PI;
use std::ops::Range;

use glam::{Vec3, vec3};
use radiosity_formfactor::{
    FormFactors, GroupLinks, Method, MethodKind, NO_ELEMENT, Receivers, Shooter, Visibility,
    VisibilityBuilder,
};

/// Every method at every preset, named: the set each test runs over.
pub fn presets() -> Vec<(&'static str, Method)> {
    MethodKind::ALL
        .into_iter()
        .flat_map(|k| {
            [
                ("draft", Method::draft(k)),
                ("default", Method::new(k)),
                ("high", Method::high(k)),
            ]
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Closed forms (J. R. Howell, "A catalog of radiation heat transfer configuration factors").

/// Parallel, directly opposed equal rectangles a×b at distance c (Howell):
/// F = 2/(πXY)·{ln√[(1+X²)(1+Y²)/(1+X²+Y²)] + X√(1+Y²)atan(X/√(1+Y²)) + Y√(1+X²)atan(Y/√(1+X²))
///     − X·atan X − Y·atan Y}, X = a/c, Y = b/c.
pub fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (x2, y2) = (x * x, y * y);
    let log = (((1.0 + x2) * (1.0 + y2)) / (1.0 + x2 + y2)).sqrt().ln();
    2.0 / (PI * x * y)
        * (log
            + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
            + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
            - x * x.atan()
            - y * y.atan())
}

/// Perpendicular rectangles with a common edge of length l; surface 1 is l×w, surface 2 is l×h
/// (Howell), F₁₂ with W = w/l, H = h/l.
pub fn perpendicular_rectangles(l: f64, w: f64, h: f64) -> f64 {
    let (w, h) = (w / l, h / l);
    let (w2, h2) = (w * w, h * h);
    let s = (h2 + w2).sqrt();
    let a = (1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2);
    let b = (w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2))).powf(w2);
    let c = (h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2))).powf(h2);
    1.0 / (PI * w)
        * (w * (1.0 / w).atan() + h * (1.0 / h).atan() - s * (1.0 / s).atan()
            + 0.25 * (a * b * c).ln())
}

/// Coaxial parallel discs, radii r₁ → r₂ at distance h (Howell):
/// F₁₂ = ½[X − √(X² − 4(R₂/R₁)²)], R = r/h, X = 1 + (1+R₂²)/R₁².
pub fn coaxial_discs(r1: f64, r2: f64, h: f64) -> f64 {
    let (a, b) = (r1 / h, r2 / h);
    let x = 1.0 + (1.0 + b * b) / (a * a);
    0.5 * (x - (x * x - 4.0 * (b / a).powi(2)).sqrt())
}

/// Differential area parallel to an a×b rectangle at distance c below one corner (Howell):
/// F = (1/2π)[A/√(1+A²)·atan(B/√(1+A²)) + B/√(1+B²)·atan(A/√(1+B²))], A = a/c, B = b/c.
/// Signed in a and b, so that rectangles can be added and subtracted.
pub fn corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a.abs() / c, b.abs() / c);
    let sx = (1.0 + x * x).sqrt();
    let sy = (1.0 + y * y).sqrt();
    let f = (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI);
    f * a.signum() * b.signum()
}

/// Differential area at (x, y, 0) facing +z to the rectangle [x0, x1] × [y0, y1] at height c,
/// by superposition of [`corner`].
pub fn point_to_rectangle(x: f64, y: f64, x0: f64, x1: f64, y0: f64, y1: f64, c: f64) -> f64 {
    corner(x1 - x, y1 - y, c) - corner(x0 - x, y1 - y, c) - corner(x1 - x, y0 - y, c)
        + corner(x0 - x, y0 - y, c)
}

/// Mean of `f` over [x0, x1] × [y0, y1] by 8-point Gauss–Legendre in each direction.
pub fn mean_over_square(x0: f64, x1: f64, y0: f64, y1: f64, f: impl Fn(f64, f64) -> f64) -> f64 {
    const X: [f64; 4] = [
        0.183434642495650,
        0.525532409916329,
        0.796666477413627,
        0.960289856497536,
    ];
    const W: [f64; 4] = [
        0.362683783378362,
        0.313706645877887,
        0.222381034453374,
        0.101228536290376,
    ];
    let mut sum = 0.0;
    for (xi, wi) in X
        .iter()
        .flat_map(|&x| [-x, x])
        .zip(W.iter().flat_map(|&w| [w, w]))
    {
        for (yj, wj) in X
            .iter()
            .flat_map(|&x| [-x, x])
            .zip(W.iter().flat_map(|&w| [w, w]))
        {
            let x = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * xi;
            let y = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * yj;
            sum += wi * wj * f(x, y);
        }
    }
    sum / 4.0
}

// ---------------------------------------------------------------------------------------------
// Scenes of subdivided surfaces.

/// A surface's elements: polygons counter-clockwise about their front normal.
#[derive(Debug, Default)]
pub struct Scene {
    /// Element polygons.
    pub polys: Vec<Vec<Vec3>>,
    /// Element centroids.
    pub centres: Vec<Vec3>,
    /// Element unit normals.
    pub normals: Vec<Vec3>,
    /// Element areas.
    pub areas: Vec<f32>,
    /// Element range of each surface.
    pub surfaces: Vec<Range<usize>>,
    /// Each surface's outline (what rays meet, as the solver's patches are).
    pub outlines: Vec<Vec<Vec3>>,
    /// Triangles that only occlude.
    pub blockers: Vec<[Vec3; 3]>,
}

fn newell(poly: &[Vec3]) -> Vec3 {
    (0..poly.len())
        .map(|k| poly[k].cross(poly[(k + 1) % poly.len()]))
        .sum::<Vec3>()
}

impl Scene {
    pub fn new() -> Self {
        Self::default()
    }

    fn push_element(&mut self, poly: Vec<Vec3>) {
        let n = newell(&poly);
        let centre = if poly.len() == 3 {
            (poly[0] + poly[1] + poly[2]) / 3.0
        } else {
            // Centroid of a convex quad: area-weighted fan centroids.
            let mut c = Vec3::ZERO;
            let mut total = 0.0;
            for k in 1..poly.len() - 1 {
                let a = (poly[k] - poly[0]).cross(poly[k + 1] - poly[0]).length();
                c += a * (poly[0] + poly[k] + poly[k + 1]) / 3.0;
                total += a;
            }
            c / total
        };
        self.centres.push(centre);
        self.normals.push(n.normalize());
        self.areas.push(0.5 * n.length());
        self.polys.push(poly);
    }

    /// The parallelogram `origin + u·eu + v·ev`, u, v ∈ [0, 1], as nu × nv elements; its front
    /// normal is along eu × ev. Returns the surface index.
    pub fn add_rect(&mut self, origin: Vec3, eu: Vec3, ev: Vec3, nu: usize, nv: usize) -> usize {
        let start = self.polys.len();
        let p =
            |i: usize, j: usize| origin + eu * (i as f32 / nu as f32) + ev * (j as f32 / nv as f32);
        for j in 0..nv {
            for i in 0..nu {
                self.push_element(vec![p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
        self.surfaces.push(start..self.polys.len());
        self.outlines
            .push(vec![origin, origin + eu, origin + eu + ev, origin + ev]);
        self.surfaces.len() - 1
    }

    /// A regular `sides`-gon of circumradius `radius` about `centre`, front normal `normal`, as
    /// `rings` rings of trapezoids (triangles at the centre) that tile it exactly.
    pub fn add_disc(
        &mut self,
        centre: Vec3,
        normal: Vec3,
        radius: f32,
        sides: usize,
        rings: usize,
    ) -> usize {
        let start = self.polys.len();
        let (t, b) = normal.any_orthonormal_pair();
        let corner = |s: usize, ring: usize| {
            let a = std::f32::consts::TAU * (s % sides) as f32 / sides as f32;
            centre + (t * a.cos() + b * a.sin()) * (radius * ring as f32 / rings as f32)
        };
        for ring in 0..rings {
            for s in 0..sides {
                if ring == 0 {
                    self.push_element(vec![centre, corner(s, 1), corner(s + 1, 1)]);
                } else {
                    self.push_element(vec![
                        corner(s, ring),
                        corner(s, ring + 1),
                        corner(s + 1, ring + 1),
                        corner(s + 1, ring),
                    ]);
                }
            }
        }
        self.surfaces.push(start..self.polys.len());
        self.outlines
            .push((0..sides).map(|s| corner(s, rings)).collect());
        self.surfaces.len() - 1
    }

    /// A parallelogram that only occludes.
    pub fn add_blocker(&mut self, origin: Vec3, eu: Vec3, ev: Vec3) {
        let [a, b, c, d] = [origin, origin + eu, origin + eu + ev, origin + ev];
        self.blockers.push([a, b, c]);
        self.blockers.push([a, c, d]);
    }

    /// Area of a surface.
    pub fn surface_area(&self, surface: usize) -> f64 {
        self.areas[self.surfaces[surface].clone()]
            .iter()
            .map(|&a| a as f64)
            .sum()
    }

    /// The visibility structure over all elements (fan triangles) and blockers; rays meet the
    /// surfaces' outlines and the blockers, as the solver's meet its patches.
    pub fn visibility(&self) -> Visibility {
        let mut tris = Vec::new();
        let mut ids = Vec::new();
        for (e, poly) in self.polys.iter().enumerate() {
            for k in 1..poly.len() - 1 {
                tris.push([poly[0], poly[k], poly[k + 1]]);
                ids.push(e as u32);
            }
        }
        for t in &self.blockers {
            tris.push(*t);
            ids.push(NO_ELEMENT);
        }
        let mut occluders = Vec::new();
        for outline in &self.outlines {
            for k in 1..outline.len() - 1 {
                occluders.push([outline[0], outline[k], outline[k + 1]]);
            }
        }
        occluders.extend_from_slice(&self.blockers);
        let flags = vec![false; occluders.len()];
        VisibilityBuilder::from_triangles(&tris, &ids)
            .occluders(&occluders, &flags)
            .build()
            .expect("valid scene")
    }

    /// Receivers at every element centre.
    pub fn receivers(&self) -> Receivers<'_> {
        Receivers::at_element_centres(&self.centres, &self.normals, &self.areas)
    }

    /// The surfaces as groups of their elements: their outlines tagged with the surface,
    /// blockers with [`NO_ELEMENT`].
    pub fn groups(&self) -> Groups {
        let mut g = Groups::default();
        g.member_offsets.push(0);
        for (k, range) in self.surfaces.iter().enumerate() {
            g.element_groups.extend(range.clone().map(|_| k as u32));
            g.members.extend(range.clone().map(|j| j as u32));
            g.member_offsets.push(g.members.len() as u32);
        }
        for (k, outline) in self.outlines.iter().enumerate() {
            for v in 1..outline.len() - 1 {
                g.triangles.push([outline[0], outline[v], outline[v + 1]]);
                g.triangle_groups.push(k as u32);
            }
        }
        for t in &self.blockers {
            g.triangles.push(*t);
            g.triangle_groups.push(NO_ELEMENT);
        }
        g.back_to_back = vec![false; g.triangles.len()];
        g
    }

    /// Every element of `surface` shoots once; returns Σ over those shots of F_j→i for every
    /// element j, and the rays traced.
    pub fn gather_from(&self, method: Method, vis: &Visibility, surface: usize) -> (Vec<f64>, u64) {
        let receivers = self.receivers();
        receivers.validate().expect("valid receivers");
        let mut ff = FormFactors::new(method).expect("valid method");
        let mut out = vec![0.0f32; receivers.len()];
        let mut sum = vec![0.0f64; receivers.len()];
        let mut rays = 0;
        for i in self.surfaces[surface].clone() {
            let shooter = Shooter::new(i as u32, &self.polys[i], false).expect("valid shooter");
            rays += ff
                .shoot(vis, &shooter, &receivers, &mut out)
                .expect("shot")
                .n_rays;
            for (s, f) in sum.iter_mut().zip(&out) {
                *s += *f as f64;
            }
        }
        (sum, rays)
    }

    /// The surface-to-surface form factor F_{from→to}: the area-weighted mean over the elements
    /// j of `from` of F_j→to, where `to`'s elements are the shooters.
    pub fn form_factor(&self, method: Method, from: usize, to: usize) -> f64 {
        let vis = self.visibility();
        let (f, _) = self.gather_from(method, &vis, to);
        self.area_mean(&f, from)
    }

    /// Area-weighted mean of per-element values over a surface.
    pub fn area_mean(&self, values: &[f64], surface: usize) -> f64 {
        let range = self.surfaces[surface].clone();
        let weighted: f64 = range
            .clone()
            .map(|j| values[j] * self.areas[j] as f64)
            .sum();
        weighted / self.surface_area(surface)
    }
}

/// Unit squares at z = 0 (facing up) and z = d (facing down), centred on the z axis.
pub fn opposed_squares(d: f32, n: usize) -> (Scene, usize, usize) {
    let mut s = Scene::new();
    let bottom = s.add_rect(vec3(-0.5, -0.5, 0.0), Vec3::X, Vec3::Y, n, n);
    let top = s.add_rect(vec3(-0.5, -0.5, d), Vec3::Y, Vec3::X, n, n);
    (s, bottom, top)
}

/// Surface 1 (l×w, in z = 0, facing +z) and surface 2 (l×h, in y = 0, facing +y) sharing the
/// edge of length l along x, with `n` square elements per unit length.
pub fn perpendicular(l: f32, w: f32, h: f32, n: usize) -> (Scene, usize, usize) {
    let mut s = Scene::new();
    let k = |len: f32| ((len * n as f32).round() as usize).max(1);
    let one = s.add_rect(Vec3::ZERO, Vec3::X * l, Vec3::Y * w, k(l), k(w));
    let two = s.add_rect(Vec3::ZERO, Vec3::Z * h, Vec3::X * l, k(h), k(l));
    (s, one, two)
}

/// The inside of the unit cube, each face `n × n` elements; surfaces in the order floor,
/// ceiling, x = 0, x = 1, y = 0, y = 1.
pub fn closed_cube(n: usize) -> Scene {
    let mut s = Scene::new();
    s.add_rect(Vec3::ZERO, Vec3::X, Vec3::Y, n, n);
    s.add_rect(Vec3::Z, Vec3::Y, Vec3::X, n, n);
    s.add_rect(Vec3::ZERO, Vec3::Y, Vec3::Z, n, n);
    s.add_rect(Vec3::X, Vec3::Z, Vec3::Y, n, n);
    s.add_rect(Vec3::ZERO, Vec3::Z, Vec3::X, n, n);
    s.add_rect(Vec3::Y, Vec3::X, Vec3::Z, n, n);
    s
}

/// A 0.2 × 0.2 light just under the ceiling of [`cornell_room`], facing down.
pub const CEILING_LIGHT: [Vec3; 4] = [
    vec3(0.4, 0.4, 0.999),
    vec3(0.4, 0.6, 0.999),
    vec3(0.6, 0.6, 0.999),
    vec3(0.6, 0.4, 0.999),
];

/// A Cornell-box-like room: the inside of a closed unit cube with two boxes standing on the floor
/// (z up), every quad subdivided into elements of about `size` across.
pub fn cornell_room(size: f32) -> Scene {
    let mut s = Scene::new();
    let n = |len: f32| ((len / size).round() as usize).max(1);
    let rect = |s: &mut Scene, o: Vec3, eu: Vec3, ev: Vec3| {
        s.add_rect(o, eu, ev, n(eu.length()), n(ev.length()));
    };
    // The room, all faces looking in.
    rect(&mut s, Vec3::ZERO, Vec3::X, Vec3::Y);
    rect(&mut s, Vec3::Z, Vec3::Y, Vec3::X);
    rect(&mut s, Vec3::ZERO, Vec3::Y, Vec3::Z);
    rect(&mut s, Vec3::X, Vec3::Z, Vec3::Y);
    rect(&mut s, Vec3::ZERO, Vec3::Z, Vec3::X);
    rect(&mut s, Vec3::Y, Vec3::X, Vec3::Z);
    // Two boxes on the floor (z up), faces looking out.
    for (lo, hi) in [
        (vec3(0.15, 0.15, 0.0), vec3(0.45, 0.45, 0.3)),
        (vec3(0.55, 0.5, 0.0), vec3(0.85, 0.8, 0.6)),
    ] {
        let d = hi - lo;
        let (dx, dy, dz) = (Vec3::X * d.x, Vec3::Y * d.y, Vec3::Z * d.z);
        rect(&mut s, lo + dz, dx, dy); // top
        rect(&mut s, lo, dz, dy); // x = lo, facing -x: dz × dy = -x
        rect(&mut s, lo + dx, dy, dz); // x = hi, facing +x
        rect(&mut s, lo, dx, dz); // y = lo, facing -y: dx × dz = -y
        rect(&mut s, lo + dy, dz, dx); // y = hi, facing +y
    }
    s
}

/// The inside of the unit cube meshed the way the mesher does it: every face `patches ×
/// patches` square patches (one surface each, in face order floor, ceiling, x = 0, x = 1, y = 0,
/// y = 1), every patch `elements × elements` elements. Returns the scene and each patch's
/// polygon, counter-clockwise about its inward normal.
pub fn patched_cube(patches: usize, elements: usize) -> (Scene, Vec<[Vec3; 4]>) {
    let mut s = Scene::new();
    let mut polys = Vec::new();
    let faces = [
        (Vec3::ZERO, Vec3::X, Vec3::Y),
        (Vec3::Z, Vec3::Y, Vec3::X),
        (Vec3::ZERO, Vec3::Y, Vec3::Z),
        (Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::ZERO, Vec3::Z, Vec3::X),
        (Vec3::Y, Vec3::X, Vec3::Z),
    ];
    let step = 1.0 / patches as f32;
    for (origin, eu, ev) in faces {
        for b in 0..patches {
            for a in 0..patches {
                let o = origin + eu * (a as f32 * step) + ev * (b as f32 * step);
                let (du, dv) = (eu * step, ev * step);
                s.add_rect(o, du, dv, elements, elements);
                polys.push([o, o + du, o + du + dv, o + dv]);
            }
        }
    }
    (s, polys)
}

/// Every patch of [`patched_cube`] shoots once; returns, for every receiver in `receivers`,
/// Σ_i F_j→i over all shooters i (1 in a closed enclosure).
pub fn receiver_row_sums(
    method: Method,
    vis: &Visibility,
    patches: &[[Vec3; 4]],
    receivers: &Receivers<'_>,
) -> Vec<f64> {
    let mut ff = FormFactors::new(method).expect("valid method");
    let mut out = vec![0.0f32; receivers.len()];
    let mut sum = vec![0.0f64; receivers.len()];
    for (i, poly) in patches.iter().enumerate() {
        let shooter = Shooter::new(i as u32, poly, false).expect("valid shooter");
        ff.shoot(vis, &shooter, receivers, &mut out).expect("shot");
        for (s, f) in sum.iter_mut().zip(&out) {
            *s += *f as f64;
        }
    }
    sum
}

/// Owned [`GroupLinks`] (see [`Scene::groups`]).
#[derive(Debug, Default)]
pub struct Groups {
    pub element_groups: Vec<u32>,
    pub member_offsets: Vec<u32>,
    pub members: Vec<u32>,
    pub triangles: Vec<[Vec3; 3]>,
    pub triangle_groups: Vec<u32>,
    pub back_to_back: Vec<bool>,
}

impl Groups {
    pub fn links(&self) -> GroupLinks<'_> {
        GroupLinks {
            element_groups: &self.element_groups,
            member_offsets: &self.member_offsets,
            members: &self.members,
            triangles: &self.triangles,
            triangle_groups: &self.triangle_groups,
            back_to_back: &self.back_to_back,
        }
    }
}
