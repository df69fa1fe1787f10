//! Textured reflectance and emission: element and patch values against closed forms of the
//! bilinearly filtered texture's mean, merging of textured triangle pairs, and refinement.

mod support;

use std::sync::Arc;

use glam::{Vec2, Vec3};
use radiosity_mesh::{ElementId, Mesh, PatchId};
use radiosity_scene::{Material, Polygon, Scene, Texture, Wrap};
use support::{material, object, polygon, scene, sizes};

const RED: Vec3 = Vec3::new(1.0, 0.0, 0.0);
const GREEN: Vec3 = Vec3::new(0.0, 1.0, 0.0);

/// A texture of linear texels, row 0 at the top, both axes wrapped by `wrap`.
fn texture(width: u32, height: u32, texels: Vec<Vec3>, wrap: Wrap) -> Arc<Texture> {
    let mut t = Texture::from_linear("test", width, height, texels).unwrap();
    t.wrap_u = wrap;
    t.wrap_v = wrap;
    Arc::new(t)
}

/// The unit square in z = 0 facing +z, with uv = (x, y) · `repeat`.
fn square(material: u32, repeat: f32) -> Polygon {
    let mut p = polygon(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        material,
    );
    p.uvs = Some(
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
            .map(|uv| Vec2::from(uv) * repeat)
            .to_vec(),
    );
    p
}

fn textured(reflectance: Vec3, texture: Arc<Texture>) -> Material {
    let mut m = material("textured", reflectance, Vec3::ZERO);
    m.reflectance_texture = Some(texture);
    m
}

/// The square meshed as one patch of `n × n` elements, with a light material beside it so
/// that the scene emits.
fn mesh_square(m: Material, repeat: f32, n: u32) -> Mesh {
    let lamp = material("lamp", Vec3::splat(0.5), Vec3::ONE);
    let light = polygon(
        &[
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 1.0],
            [1.0, 1.0, 1.0],
            [1.0, 0.0, 1.0],
        ],
        1,
    );
    let s: Scene = scene(
        vec![
            object("square", vec![square(0, repeat)]),
            object("lamp", vec![light]),
        ],
        vec![m, lamp],
        sizes(1.0, 1.0 / n as f32),
    );
    Mesh::from_scene(&s).unwrap()
}

/// The elements of the square (object 0), by the x of their centres.
fn square_elements(mesh: &Mesh) -> Vec<ElementId> {
    let mut e: Vec<ElementId> = mesh
        .leaves()
        .iter()
        .copied()
        .filter(|e| mesh.element_object()[e.index()] == 0)
        .collect();
    e.sort_by(|a, b| {
        let (ca, cb) = (
            mesh.element_centres()[a.index()],
            mesh.element_centres()[b.index()],
        );
        (ca.x, ca.y).partial_cmp(&(cb.x, cb.y)).unwrap()
    });
    e
}

#[test]
fn a_constant_texture_gives_exactly_factor_times_colour() {
    let colour = Vec3::new(0.3, 0.55, 0.8);
    let factor = Vec3::new(0.9, 0.5, 0.7);
    let t = texture(1, 1, vec![colour], Wrap::Repeat);
    let mesh = mesh_square(textured(factor, t), 3.0, 4);
    for e in square_elements(&mesh) {
        assert_eq!(mesh.element_reflectance()[e.index()], factor * colour);
    }
    assert_eq!(mesh.patch_reflectance()[0], factor * colour);
    // The untextured lamp keeps its factors.
    let lamp = mesh.patch_elements(PatchId(1))[0];
    assert_eq!(mesh.element_reflectance()[lamp.index()], Vec3::splat(0.5));
}

/// The mean of the red channel of a 2 × 1 red | green texture, filtered bilinearly and
/// clamped, over u in [0, 1/2]: 1 up to the red texel's centre (u = 1/4), then falling
/// linearly to 1/2 at u = 1/2: (1/4 + 3/16) / (1/2) = 7/8.
const NEAR_HALF: f32 = 7.0 / 8.0;

#[test]
fn a_half_red_half_green_texture_gives_each_element_its_half() {
    let factor = Vec3::splat(0.8);
    let t = texture(2, 1, vec![RED, GREEN], Wrap::ClampToEdge);
    let mesh = mesh_square(textured(factor, t), 1.0, 2);
    let e = square_elements(&mesh);
    let by_column = |col: usize| -> Vec3 {
        let es: Vec<_> = e
            .iter()
            .filter(|e| (mesh.element_centres()[e.index()].x > 0.5) == (col == 1))
            .collect();
        assert_eq!(es.len(), 2);
        let v = mesh.element_reflectance()[es[0].index()];
        assert_eq!(v, mesh.element_reflectance()[es[1].index()]);
        v
    };
    let (left, right) = (by_column(0), by_column(1));
    let expected_left = factor * Vec3::new(NEAR_HALF, 1.0 - NEAR_HALF, 0.0);
    let expected_right = factor * Vec3::new(1.0 - NEAR_HALF, NEAR_HALF, 0.0);
    assert!(
        left.abs_diff_eq(expected_left, 2e-3),
        "{left} vs {expected_left}"
    );
    assert!(
        right.abs_diff_eq(expected_right, 2e-3),
        "{right} vs {expected_right}"
    );
    // The patch is the area-weighted mean of its elements: the texture's mean, half and half.
    let patch = mesh.patch_reflectance()[0];
    assert!(
        patch.abs_diff_eq(factor * 0.5 * (RED + GREEN), 1e-6),
        "{patch}"
    );
}

#[test]
fn wrap_modes_read_outside_the_unit_square_as_they_say() {
    let t = |wrap| texture(2, 1, vec![RED, GREEN], wrap);
    let mean = |wrap, repeat| {
        let mesh = mesh_square(textured(Vec3::splat(0.5), t(wrap)), repeat, 2);
        mesh.patch_reflectance()[0]
    };
    // Repeating twice (or mirroring) gives the same mean as once; clamping u in [0, 2] reads
    // mostly the right texel.
    let once = mean(Wrap::Repeat, 1.0);
    assert!(mean(Wrap::Repeat, 2.0).abs_diff_eq(once, 1e-3));
    assert!(mean(Wrap::MirroredRepeat, 2.0).abs_diff_eq(once, 1e-3));
    let clamped = mean(Wrap::ClampToEdge, 2.0);
    // u ∈ [0, 2]: red to 1/4, a ramp to 3/4, green beyond: red's mean (1/4 + 1/4) / 2.
    let expected = 0.5 * Vec3::new(0.25, 0.75, 0.0);
    assert!(
        clamped.abs_diff_eq(expected, 2e-3),
        "{clamped} vs {expected}"
    );
}

#[test]
fn emission_textures_give_elements_their_emission() {
    let mut m = material("lit", Vec3::splat(0.5), Vec3::splat(2.0));
    m.emission_texture = Some(texture(2, 1, vec![RED, GREEN], Wrap::ClampToEdge));
    let mesh = mesh_square(m, 1.0, 2);
    let e = square_elements(&mesh);
    let left = mesh.element_emission()[e[0].index()];
    let expected = 2.0 * Vec3::new(NEAR_HALF, 1.0 - NEAR_HALF, 0.0);
    assert!(left.abs_diff_eq(expected, 4e-3), "{left} vs {expected}");
    // Reflectance keeps its factor: only emission is textured.
    assert_eq!(mesh.element_reflectance()[e[0].index()], Vec3::splat(0.5));
    assert!(
        mesh.patch_emission()[0].abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-5),
        "{}",
        mesh.patch_emission()[0]
    );
}

#[test]
fn bright_textures_keep_reflectance_below_one() {
    let t = texture(1, 1, vec![Vec3::splat(3.0)], Wrap::Repeat);
    let mesh = mesh_square(textured(Vec3::splat(0.9), t), 1.0, 2);
    for e in square_elements(&mesh) {
        let rho = mesh.element_reflectance()[e.index()];
        assert_eq!(rho, Vec3::splat(radiosity_scene::MAX_REFLECTANCE));
    }
    mesh.validate().unwrap();
}

#[test]
fn refined_children_take_their_own_averages_and_keep_the_parents() {
    let factor = Vec3::splat(0.8);
    let t = texture(2, 1, vec![RED, GREEN], Wrap::ClampToEdge);
    let mut mesh = mesh_square(textured(factor, t), 1.0, 1);
    let parent = square_elements(&mesh)[0];
    let before = mesh.element_reflectance()[parent.index()];
    assert!(
        before.abs_diff_eq(factor * 0.5 * (RED + GREEN), 5e-3),
        "{before}"
    );
    mesh.refine(&[parent]).unwrap();
    let children = mesh.element_children(parent).unwrap();
    let (mut sum, mut area) = (Vec3::ZERO, 0.0);
    for c in children {
        let a = mesh.element_areas()[c.index()];
        sum += mesh.element_reflectance()[c.index()] * a;
        area += a;
    }
    assert!((sum / area).abs_diff_eq(before, 1e-6));
    // The children on the left read more red than green, those on the right the reverse.
    for c in children {
        let rho = mesh.element_reflectance()[c.index()];
        let left = mesh.element_centres()[c.index()].x < 0.5;
        assert_eq!(rho.x > rho.y, left, "{rho}");
    }
    mesh.validate().unwrap();
}

/// Two triangles of the unit square, split along (0,0)–(1,1), with uvs from `uv`.
fn triangle_pair(uv: impl Fn([f32; 3]) -> Vec2) -> Vec<Polygon> {
    [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ]
    .iter()
    .map(|v| {
        let mut p = polygon(v, 0);
        p.uvs = Some(v.iter().map(|&x| uv(x)).collect());
        p
    })
    .collect()
}

fn n_polygons(triangles: Vec<Polygon>, textured_material: bool) -> usize {
    let t = texture(2, 1, vec![RED, GREEN], Wrap::Repeat);
    let mut m = material("m", Vec3::splat(0.5), Vec3::ONE);
    if textured_material {
        m.reflectance_texture = Some(t);
    }
    let s = scene(vec![object("pair", triangles)], vec![m], sizes(0.5, 0.25));
    Mesh::from_scene(&s).unwrap().n_polygons()
}

#[test]
fn textured_triangle_pairs_merge_only_under_one_uv_map() {
    let affine = |x: [f32; 3]| Vec2::new(2.0 * x[0] + 0.5 * x[1], x[1]);
    assert_eq!(n_polygons(triangle_pair(affine), true), 1);
    // A seam along the diagonal: the second triangle's uvs are shifted.
    let mut seam = triangle_pair(affine);
    for uv in seam[1].uvs.as_mut().unwrap() {
        *uv += Vec2::new(0.5, 0.0);
    }
    assert_eq!(n_polygons(seam.clone(), true), 2);
    // Untextured, the uvs do not matter.
    assert_eq!(n_polygons(seam, false), 1);
}
