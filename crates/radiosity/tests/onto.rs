//! `bake --onto input` (the solution on the user's own glTF meshes), checked from the written
//! file alone, read back with the gltf crate: the input's nodes, vertices, normals, UVs and
//! indices unchanged; per-object means of `_RADIANCE` over the input's own triangles against
//! the element solution, Mitsuba 3 (the Cornell box) and a closed form (a lamp over a floor);
//! instanced meshes given light of their own; and textured materials whose texture × `COLOR_0`
//! gives the radiance.

mod support;

use std::path::{Path, PathBuf};

use glam::{DVec3, Mat4, Vec2, Vec3};
use radiosity::Session;
use radiosity::display::{Colours, Exposure, OntoOptions, Quantity};
use radiosity::scene::{GltfAsset, Scene};
use support::reference as refs;

/// One primitive of a glTF file as a viewer sees it: world-space positions, per-vertex
/// attributes, triangles.
#[derive(Debug)]
struct Primitive {
    node: String,
    mesh: usize,
    positions: Vec<[f32; 3]>,
    world: Vec<Vec3>,
    normals: Option<Vec<[f32; 3]>>,
    uvs: Option<Vec<[f32; 2]>>,
    indices: Vec<u32>,
    colour: Option<Vec<Vec3>>,
    radiance: Option<Vec<Vec3>>,
    material: Option<usize>,
}

/// Every triangle primitive of the default scene's root nodes (the tests' files have no
/// children).
fn primitives(
    path: &Path,
) -> (
    gltf::Document,
    Vec<gltf::buffer::Data>,
    Vec<gltf::image::Data>,
    Vec<Primitive>,
) {
    let (document, buffers, images) = gltf::import(path).unwrap();
    let mut out = Vec::new();
    for node in document.default_scene().unwrap().nodes() {
        assert_eq!(node.children().count(), 0);
        let Some(mesh) = node.mesh() else { continue };
        let world = Mat4::from_cols_array_2d(&node.transform().matrix());
        for primitive in mesh.primitives() {
            let reader = primitive.reader(|b| Some(&buffers[b.index()]));
            let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
            let custom = |name: &str| -> Option<Vec<Vec3>> {
                support::vec3_attribute(&primitive, &buffers, name)
            };
            out.push(Primitive {
                node: node.name().unwrap_or_default().to_owned(),
                mesh: mesh.index(),
                world: positions
                    .iter()
                    .map(|&p| world.transform_point3(Vec3::from(p)))
                    .collect(),
                positions,
                normals: reader.read_normals().map(|n| n.collect()),
                uvs: reader.read_tex_coords(0).map(|t| t.into_f32().collect()),
                indices: reader.read_indices().unwrap().into_u32().collect(),
                colour: custom("COLOR_0"),
                radiance: custom("_RADIANCE"),
                material: primitive.material().index(),
            });
        }
    }
    (document, buffers, images, out)
}

/// Area-weighted mean of a per-vertex field interpolated linearly over the triangles, and the
/// area.
fn mean_over(p: &Primitive, values: &[Vec3]) -> (DVec3, f64) {
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    for t in p.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| p.world[t[k] as usize].as_dvec3());
        let w = 0.5 * (b - a).cross(c - a).length();
        let v: DVec3 = t
            .iter()
            .map(|&i| values[i as usize].as_dvec3())
            .sum::<DVec3>()
            / 3.0;
        sum += v * w;
        area += w;
    }
    (sum / area, area)
}

/// Solves `input` with its own settings and bakes onto it; the output's path and the session.
fn bake_onto(test: &str, input: &Path, options: &OntoOptions) -> (PathBuf, Session) {
    let scene = Scene::load(input).unwrap();
    let asset = GltfAsset::read(input).unwrap();
    let mut session = Session::builder(scene).build().unwrap();
    session.solve().unwrap();
    let dir = support::write_files(test, &[]);
    let out = dir.join("onto.glb");
    session.save_bake_onto_gltf(&out, &asset, options).unwrap();
    (out, session)
}

/// The area-weighted mean radiance of object `name` in an element bake (its Gouraud field).
fn element_mean(bake: &radiosity::display::Bake, name: &str) -> DVec3 {
    let object = bake.objects.iter().find(|o| o.name == name).unwrap();
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    for t in &object.triangles {
        let [p, q, r] = t.map(|i| object.positions[i as usize].as_dvec3());
        let a = 0.5 * (q - p).cross(r - p).length();
        let mean: DVec3 = t
            .iter()
            .map(|&i| object.radiance[i as usize].as_dvec3())
            .sum();
        sum += mean / 3.0 * a;
        area += a;
    }
    sum / area
}

fn relative(a: DVec3, b: DVec3) -> f64 {
    ((a - b).abs() / b.abs().max(DVec3::splat(1e-12))).max_element()
}

/// The Cornell box as Blender exports it: the output keeps every node, vertex, normal and
/// index of the input bit for bit; its per-object means from `_RADIANCE` over the input's
/// triangles equal the element solution's (the hat-weighted projection preserves means
/// exactly, up to rounding) and lie within 1% of Mitsuba's.
#[test]
fn cornell_onto_input_keeps_the_asset_and_its_means() {
    let input = support::repo().join("tests/data/gltf/cornell_box_triangles.glb");
    let (out, session) = bake_onto("onto_cornell", &input, &OntoOptions::default());
    let (_, _, _, before) = primitives(&input);
    let (document, _, _, after) = primitives(&out);
    assert_eq!(before.len(), after.len());
    let report = session.report();
    let reference = refs::reference("cornell_box");
    let elements = session.solution().bake();
    // The exposure the bakes onto the input take without making an element bake.
    assert_eq!(session.solution().auto_exposure(), elements.auto_exposure());
    for (b, a) in before.iter().zip(&after) {
        assert_eq!(b.node, a.node);
        assert_eq!(b.positions, a.positions, "{}", a.node);
        assert_eq!(b.normals, a.normals, "{}", a.node);
        assert_eq!(b.uvs, a.uvs, "{}", a.node);
        assert_eq!(b.indices, a.indices, "{}", a.node);
        let radiance = a.radiance.as_ref().expect("_RADIANCE");
        assert_eq!(radiance.len(), a.positions.len());
        assert_eq!(a.colour.as_ref().expect("COLOR_0").len(), a.positions.len());
        let (mean, _) = mean_over(a, radiance);
        let ours = report.objects.iter().find(|o| o.name == a.node).unwrap();
        let element_mean = element_mean(&elements, &a.node);
        let e = relative(mean, element_mean);
        assert!(
            e < 1e-4,
            "{}: {mean} vs the element bake's {element_mean}",
            a.node
        );
        if let Some(r) = reference.objects.iter().find(|r| r.name == a.node) {
            let e = relative(mean, r.radiosity / std::f64::consts::PI);
            eprintln!("{}: {:.3}% from Mitsuba", a.node, 100.0 * e);
            assert!(
                e < 0.01,
                "{}: {mean} vs Mitsuba {}",
                a.node,
                r.radiosity / std::f64::consts::PI
            );
        }
        assert!((relative(ours.radiance, element_mean)) < 0.01);
    }
    let onto = report
        .onto_input
        .expect("the report says how the input holds the light");
    assert_eq!(onto.len(), 8);
    // Four corners cannot hold a wall's shading: the report must say so.
    let floor = onto.iter().find(|o| o.name == "floor").unwrap();
    assert!(floor.relative_rms > 0.1, "{floor:?}");
    assert!(
        onto.iter().all(|o| (o.coverage - 1.0).abs() < 1e-6),
        "{onto:?}"
    );
    assert!(
        document
            .extensions_used()
            .any(|e| e == "KHR_materials_unlit")
    );
}

/// The closed box of uniform emission and reflectance: radiosity is the same everywhere
/// (B = E / (1 − ρ)), so every vertex of any mesh laid on its walls gets exactly that, and the
/// vertex representation has no error.
#[test]
fn a_uniform_solution_lands_exactly_on_any_mesh() {
    let scene = Scene::load(support::scene_path("furnace.json")).unwrap();
    let mut session = Session::builder(scene).elements(600).build().unwrap();
    session.solve().unwrap();
    let solution = session.solution();
    let expected = {
        let m = &session.scene().materials[0];
        m.emission.as_dvec3() / (DVec3::ONE - m.reflectance.as_dvec3())
    };
    for (k, object) in session.scene().objects.iter().enumerate() {
        let onto = solution.onto(k);
        for polygon in &object.polygons {
            // The polygon as a fan, and again split at an off-centre point, so that the user's
            // triangles cut across the elements.
            let n = polygon.vertices.len() as u32;
            let fan: Vec<[u32; 3]> = (1..n - 1).map(|i| [0, i, i + 1]).collect();
            let mut positions = polygon.vertices.clone();
            let c =
                polygon.vertices[0] * 0.3 + polygon.vertices[1] * 0.45 + polygon.vertices[2] * 0.25;
            positions.push(c);
            let star: Vec<[u32; 3]> = (0..n).map(|i| [i, (i + 1) % n, n]).collect();
            for (positions, triangles) in [(&polygon.vertices, &fan), (&positions, &star)] {
                let t = onto.transfer(positions, triangles, Quantity::Radiance);
                assert!(t.relative_rms() < 1e-3, "{}", t.relative_rms());
                assert!((t.covered_area / t.area - 1.0).abs() < 1e-6);
                for v in &t.values {
                    let e = relative(v.as_dvec3(), expected);
                    assert!(e < 2e-3, "{v} vs {expected}");
                }
            }
        }
    }
}

/// A glTF written here: one floor mesh instanced by two nodes, one under a black lamp of
/// radiance 1 (the lamp a unit square 1 above the unit floor, facing it), one far away.
fn instanced_floors() -> PathBuf {
    let floor = support::UNIT_FLOOR;
    let lamp = support::UNIT_LAMP;
    let mut bin = Vec::new();
    for p in floor.iter().chain(&lamp) {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u32, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "near", "mesh": 0},
            {"name": "far", "mesh": 0, "translation": [30.0, 0.0, 0.0]},
            {"name": "lamp", "mesh": 1}
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": 1}, "indices": 2, "material": 1}]}
        ],
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}, "emissiveFactor": [1.0, 1.0, 1.0]}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 1.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24}
        ]
    });
    support::write_gltf("onto_instanced_input", "floors", document, &bin)
}

/// Each instance of a shared mesh gets its own light (the output copies the mesh for the
/// second node), the one under the lamp the closed form: L = ρ · Le · F, F = 0.19982 between
/// parallel unit squares a unit apart (REFERENCE.md), the lamp reflecting nothing.
#[test]
fn instances_get_their_own_light_and_the_closed_form() {
    let input = instanced_floors();
    let (out, _) = bake_onto("onto_instanced", &input, &OntoOptions::default());
    let (_, _, _, after) = primitives(&out);
    let near = after.iter().find(|p| p.node == "near").unwrap();
    let far = after.iter().find(|p| p.node == "far").unwrap();
    assert_ne!(
        near.mesh, far.mesh,
        "the second instance gets a mesh of its own"
    );
    assert_eq!(near.positions, far.positions);
    let (near_mean, area) = mean_over(near, near.radiance.as_ref().unwrap());
    assert!((area - 1.0).abs() < 1e-6);
    let (far_mean, _) = mean_over(far, far.radiance.as_ref().unwrap());
    let expected = 0.5 * 0.19982;
    let e = (near_mean.x - expected).abs() / expected;
    eprintln!(
        "near floor {near_mean} against {expected}: {:.3}%",
        100.0 * e
    );
    assert!(e < 0.01, "{near_mean} vs {expected}");
    assert!(far_mean.max_element() < 1e-4 * expected, "{far_mean}");
}

/// Bilinear lookup of an 8-bit sRGB glTF image at `uv` (v down from the top row), repeating,
/// decoded to linear.
fn texel(image: &gltf::image::Data, uv: Vec2) -> Vec3 {
    let (w, h) = (image.width as usize, image.height as usize);
    let channels = image.pixels.len() / (w * h);
    let decode = support::srgb_decode;
    let at = |x: i64, y: i64| {
        let (x, y) = (
            x.rem_euclid(w as i64) as usize,
            y.rem_euclid(h as i64) as usize,
        );
        let p = &image.pixels[(y * w + x) * channels..];
        Vec3::new(decode(p[0]), decode(p[1]), decode(p[2]))
    };
    let (x, y) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    (at(x0, y0) * (1.0 - fx) + at(x0 + 1, y0) * fx) * (1.0 - fy)
        + (at(x0, y0 + 1) * (1.0 - fx) + at(x0 + 1, y0 + 1) * fx) * fy
}

/// The textured box as Blender exports it (`tests/data/gltf/textured_box.glb`): on the floor,
/// whose material reads the checker texture without a transform, what a viewer shows under
/// KHR_materials_unlit (texture × factor × `COLOR_0`, integrated over the floor from the file
/// alone) is the floor's mean radiance within 2%; the texture stays, and untextured walls get
/// radiance on white.
#[test]
fn textured_materials_keep_their_texture_and_show_the_radiance() {
    let input = support::repo().join("tests/data/gltf/textured_box.glb");
    let options = OntoOptions {
        exposure: Exposure::Ev(-4.0),
        colours: Colours::Auto,
    };
    let (out, session) = bake_onto("onto_textured", &input, &options);
    let (document, _, images, after) = primitives(&out);
    let report = session.report();
    let floor = after.iter().find(|p| p.node == "floor").unwrap();
    let material = document.materials().nth(floor.material.unwrap()).unwrap();
    let pbr = material.pbr_metallic_roughness();
    let texture = pbr
        .base_color_texture()
        .expect("the floor keeps its texture");
    let image = &images[texture.texture().source().index()];
    let factor = Vec3::from_slice(&pbr.base_color_factor()[..3]);
    let colour = floor.colour.as_ref().unwrap();
    let uvs = floor.uvs.as_ref().unwrap();
    assert!(
        colour.iter().all(|c| c.max_element() < 1.0),
        "COLOR_0 must not clip here"
    );
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    const N: usize = 64;
    for t in floor.indices.chunks_exact(3) {
        let i = [t[0], t[1], t[2]].map(|i| i as usize);
        let [a, b, c] = i.map(|i| floor.world[i].as_dvec3());
        let w = 0.5 * (b - a).cross(c - a).length() / (N * N) as f64;
        for u in 0..N {
            for v in 0..N - u {
                // Centroids of the sub-triangles of a regular split, upright ones only (half
                // the area, uniformly spread).
                let (s, r) = (
                    (u as f32 + 1.0 / 3.0) / N as f32,
                    (v as f32 + 1.0 / 3.0) / N as f32,
                );
                let l = [1.0 - s - r, s, r];
                let uv = Vec2::from(uvs[i[0]]) * l[0]
                    + Vec2::from(uvs[i[1]]) * l[1]
                    + Vec2::from(uvs[i[2]]) * l[2];
                let light = colour[i[0]] * l[0] + colour[i[1]] * l[1] + colour[i[2]] * l[2];
                sum += (texel(image, uv) * factor * light).as_dvec3() * w;
                area += w;
            }
        }
    }
    let shown = sum / area * 16.0;
    let ours = report
        .objects
        .iter()
        .find(|o| o.name == "floor")
        .unwrap()
        .radiance;
    let e = relative(shown, ours);
    eprintln!(
        "textured floor as shown {shown} vs {ours}: {:.2}%",
        100.0 * e
    );
    assert!(e < 0.02, "{shown} vs {ours}");
    let wall = after.iter().find(|p| p.node == "left_wall").unwrap();
    let material = document.materials().nth(wall.material.unwrap()).unwrap();
    assert!(
        material
            .pbr_metallic_roughness()
            .base_color_texture()
            .is_none()
    );
    assert_eq!(
        material.pbr_metallic_roughness().base_color_factor()[..3],
        [1.0, 1.0, 1.0]
    );
    assert!(material.unlit());
}

/// An OBJ written here: a unit floor of two triangles sharing `v/vt/vn` corners under a black
/// unit lamp a unit above it, and far away a cube without normals whose eight positions are
/// shared by its faces (flat shading splits them: 24 corners).
const FLOOR_OBJ: &str = "mtllib floor.mtl
o floor
usemtl grey
v 0 0 0
v 0 0 1
v 1 0 1
v 1 0 0
vt 0.125 0.25
vt 0.125 0.75
vt 0.625 0.75
vt 0.625 0.25
vn 0 1 0
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
o lamp
usemtl lamp
v 0 1 0
v 1 1 0
v 1 1 1
v 0 1 1
f 5 6 7 8
o cube
usemtl grey
v 10 0 0
v 11 0 0
v 11 1 0
v 10 1 0
v 10 0 1
v 11 0 1
v 11 1 1
v 10 1 1
f 9 12 11 10
f 13 14 15 16
f 9 10 14 13
f 12 16 15 11
f 9 13 16 12
f 10 11 15 14
";

const FLOOR_MTL: &str = "newmtl grey\nKd 0.5 0.5 0.5\nnewmtl lamp\nKd 0 0 0\nKe 1 1 1\n";

/// An OBJ scene onto its own corners: the floor keeps its four `v/vt/vn` corners (its normals
/// bit for bit, its texture coordinates with v turned to glTF's convention) and two
/// triangles, and reads the closed form; the cube's shared positions split at its creases.
#[test]
fn obj_onto_input_keeps_its_corners_and_reads_the_closed_form() {
    let dir = support::write_files(
        "onto_obj_input",
        &[
            ("floor.obj", FLOOR_OBJ.as_bytes()),
            ("floor.mtl", FLOOR_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("floor.obj")).unwrap();
    let input = radiosity::display::InputMesh::from_scene(&scene);
    let mut session = Session::builder(scene).build().unwrap();
    session.solve().unwrap();
    let out = dir.join("onto.glb");
    session
        .save_bake_onto_mesh(&out, &input, &OntoOptions::default())
        .unwrap();
    let (_, _, _, after) = primitives(&out);
    let floor = after.iter().find(|p| p.node == "floor").unwrap();
    assert_eq!((floor.positions.len(), floor.indices.len()), (4, 6));
    assert!(
        floor
            .normals
            .as_ref()
            .unwrap()
            .iter()
            .all(|n| *n == [0.0, 1.0, 0.0])
    );
    let uvs: Vec<[f32; 2]> = floor.uvs.clone().unwrap();
    assert_eq!(
        uvs,
        [
            [0.125, 1.0 - 0.25],
            [0.125, 1.0 - 0.75],
            [0.625, 1.0 - 0.75],
            [0.625, 1.0 - 0.25]
        ]
    );
    let (mean, _) = mean_over(floor, floor.radiance.as_ref().unwrap());
    let expected = 0.5 * 0.19982;
    let e = (mean.x - expected).abs() / expected;
    eprintln!("OBJ floor {mean} against {expected}: {:.3}%", 100.0 * e);
    assert!(e < 0.01, "{mean} vs {expected}");
    let cube = after.iter().find(|p| p.node == "cube").unwrap();
    assert_eq!((cube.positions.len(), cube.indices.len()), (24, 36));
    assert!(cube.normals.is_none());
    let lamp = after.iter().find(|p| p.node == "lamp").unwrap();
    assert_eq!((lamp.positions.len(), lamp.indices.len()), (4, 6));
    let onto = session.report().onto_input.unwrap();
    assert_eq!(
        onto.iter().map(|o| o.name.as_str()).collect::<Vec<_>>(),
        ["floor", "lamp", "cube"]
    );
}

/// The Khronos glTF-Validator finds no error and no warning in what `--onto input` and
/// `--lightmap` write: a glTF asset with its hierarchy and Blender's extensions, an OBJ scene
/// with textures embedded, and lightmaps in one atlas and in one per object. It runs where node
/// and the validator are installed (`.ci/run` installs them); elsewhere it says so and passes.
#[test]
fn outputs_pass_the_khronos_gltf_validator() {
    let dir = support::write_files("onto_validator", &[]);
    let input = support::repo().join("tests/data/gltf/cornell_box_triangles.glb");
    let scene = Scene::load(&input).unwrap();
    let asset = GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(scene).elements(2000).build().unwrap();
    session.solve().unwrap();
    let gltf_out = dir.join("gltf.glb");
    session
        .save_bake_onto_gltf(&gltf_out, &asset, &OntoOptions::default())
        .unwrap();
    let textured =
        Scene::load(support::repo().join("tests/data/textured_box/textured_box.json")).unwrap();
    let mesh = radiosity::display::InputMesh::from_scene(&textured);
    let mut session = Session::builder(textured).elements(2000).build().unwrap();
    session.solve().unwrap();
    let textured_out = dir.join("textured.glb");
    session
        .save_bake_onto_mesh(&textured_out, &mesh, &OntoOptions::default())
        .unwrap();
    let (shared, per) = (dir.join("shared.glb"), dir.join("per.glb"));
    for (path, layout) in [
        (&shared, radiosity::display::AtlasLayout::Shared(256)),
        (&per, radiosity::display::AtlasLayout::PerObject(32.0)),
    ] {
        session
            .save_lightmap(
                path,
                &mesh,
                layout,
                &radiosity::display::LightmapOptions::default(),
            )
            .unwrap();
    }
    let files = [&gltf_out, &textured_out, &shared, &per];
    let Some(report) = support::gltf_validator(&files.map(|f| f.as_path())) else {
        return;
    };
    for file in files {
        let line = format!("{}: 0 error(s), 0 warning(s)", file.display());
        assert!(report.contains(&line), "{line} not in\n{report}");
    }
}

/// A closed unit box written here as glTF, each face a grid of `n × n` quads with texture
/// coordinates, lit by a small ceiling lamp of radiance 10; the floor reads a smooth colour
/// gradient texture (`gradient.png` beside the file), the rest is grey.
fn gridded_box(n: usize) -> PathBuf {
    // Name, corner, the two edges (their cross product points into the box), material.
    type Face = (&'static str, [f32; 3], [f32; 3], [f32; 3], usize);
    let faces: [Face; 7] = [
        (
            "floor",
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            0,
        ),
        (
            "ceiling",
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            1,
        ),
        ("left", [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], 1),
        (
            "right",
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            1,
        ),
        ("back", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1),
        (
            "front",
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            1,
        ),
        (
            "lamp",
            [0.4, 0.99, 0.4],
            [0.2, 0.0, 0.0],
            [0.0, 0.0, 0.2],
            2,
        ),
    ];
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut meshes, mut nodes) = (vec![], vec![], vec![], vec![]);
    let mut push = |bin: &mut Vec<u8>, bytes: Vec<u8>, target: u32, accessor: serde_json::Value| {
        views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target}));
        bin.extend(bytes);
        let mut accessor = accessor;
        accessor["bufferView"] = serde_json::json!(views.len() - 1);
        accessors.push(accessor);
        accessors.len() - 1
    };
    for (name, o, a, b, material) in faces {
        let m = if name == "lamp" { 1 } else { n };
        let (o, a, b) = (Vec3::from(o), Vec3::from(a), Vec3::from(b));
        let mut positions = Vec::new();
        let mut uvs = Vec::new();
        for i in 0..=m {
            for j in 0..=m {
                let (s, t) = (i as f32 / m as f32, j as f32 / m as f32);
                positions.push(o + a * s + b * t);
                uvs.push([s, t]);
            }
        }
        let at = |i: usize, j: usize| (i * (m + 1) + j) as u32;
        let mut indices = Vec::new();
        for i in 0..m {
            for j in 0..m {
                indices.extend([
                    at(i, j),
                    at(i + 1, j),
                    at(i + 1, j + 1),
                    at(i, j),
                    at(i + 1, j + 1),
                    at(i, j + 1),
                ]);
            }
        }
        let (lo, hi) = positions
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), &p| {
                (l.min(p), h.max(p))
            });
        let p = push(
            &mut bin,
            positions
                .iter()
                .flat_map(|p| p.to_array())
                .flat_map(f32::to_le_bytes)
                .collect(),
            34962,
            serde_json::json!({"componentType": 5126, "count": positions.len(), "type": "VEC3", "min": lo.to_array(), "max": hi.to_array()}),
        );
        let t = push(
            &mut bin,
            uvs.iter().flatten().flat_map(|c| c.to_le_bytes()).collect(),
            34962,
            serde_json::json!({"componentType": 5126, "count": uvs.len(), "type": "VEC2"}),
        );
        let k = push(
            &mut bin,
            indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
            34963,
            serde_json::json!({"componentType": 5125, "count": indices.len(), "type": "SCALAR"}),
        );
        meshes.push(serde_json::json!({"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": t}, "indices": k, "material": material}]}));
        nodes.push(serde_json::json!({"name": name, "mesh": meshes.len() - 1}));
    }
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [
            {"name": "gradient", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
            {"name": "grey", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
             "emissiveFactor": [1.0, 1.0, 1.0], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 10.0}}}
        ],
        "textures": [{"source": 0}],
        "images": [{"uri": "gradient.png"}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": "box.bin", "byteLength": bin.len()}]
    });
    // A smooth 8 × 8 gradient: red across, blue down, green constant.
    let mut png = Vec::new();
    let pixels: Vec<u8> = (0..8u32)
        .flat_map(|y| (0..8u32).flat_map(move |x| [60 + 25 * x as u8, 150, 60 + 25 * y as u8]))
        .collect();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        &pixels,
        8,
        8,
        image::ExtendedColorType::Rgb8,
    )
    .unwrap();
    let json = serde_json::to_vec_pretty(&document).unwrap();
    support::write_files(
        "onto_gridded_box",
        &[
            ("box.gltf", &json),
            ("box.bin", &bin),
            ("gradient.png", &png),
        ],
    )
    .join("box.gltf")
}

/// The textured glb rendered by our rasterizer from the file alone (each fragment the base
/// colour, its texture read bilinearly through `TEXCOORD_0`, times `COLOR_0` interpolated over
/// the file's triangle) against our own render of the solution from the same camera: relative
/// RMSE within the issue's 2%, on a box whose faces are 12 × 12 grids, its floor textured.
#[test]
fn the_textured_glb_renders_as_the_solution_does() {
    let input = gridded_box(12);
    let scene = Scene::load(&input).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let asset = GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(scene).build().unwrap();
    session.solve().unwrap();
    let dir = support::write_files("onto_gridded_box_out", &[]);
    let out = dir.join("box.glb");
    let options = OntoOptions {
        exposure: Exposure::Ev(-4.0),
        colours: Colours::Auto,
    };
    session.save_bake_onto_gltf(&out, &asset, &options).unwrap();
    let camera = radiosity::scene::Camera {
        position: Vec3::new(0.5, 0.75, 0.97),
        target: Vec3::new(0.5, 0.1, 0.3),
        up: Vec3::Y,
        fov_y_deg: 70.0,
        width: 160,
        height: 120,
    };
    let render = radiosity::display::RenderOptions {
        supersampling: 2,
        ..radiosity::display::RenderOptions::new(camera)
    };
    let ours = session.render(&render).unwrap();

    let (document, _, images, primitives) = primitives(&out);
    let mut mesh = radiosity::display::RenderMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        vertex_radiance: Vec::new(),
        triangles: Vec::new(),
        triangle_radiance: Vec::new(),
        triangle_element: Vec::new(),
        triangle_object: Vec::new(),
        triangle_two_sided: Vec::new(),
        object_radiance: Vec::new(),
    };
    // Per file triangle: its corners, texture coordinates, COLOR_0 and base colour.
    type Shade = ([Vec3; 3], [Vec2; 3], [Vec3; 3], Vec3, Option<usize>);
    let mut shading: Vec<Shade> = Vec::new();
    for (k, p) in primitives.iter().enumerate() {
        let material = document.materials().nth(p.material.unwrap()).unwrap();
        let pbr = material.pbr_metallic_roughness();
        let factor = Vec3::from_slice(&pbr.base_color_factor()[..3]);
        let texture = pbr
            .base_color_texture()
            .map(|t| t.texture().source().index());
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(p.world.iter().copied());
        for t in p.indices.chunks_exact(3) {
            let c = [t[0], t[1], t[2]].map(|i| p.world[i as usize]);
            mesh.triangles.push([t[0], t[1], t[2]].map(|i| base + i));
            mesh.triangle_radiance.push(Vec3::ZERO);
            mesh.triangle_element
                .push(mesh.triangle_element.len() as u32);
            mesh.triangle_object.push(k as u32);
            mesh.triangle_two_sided.push(false);
            let uv = [t[0], t[1], t[2]].map(|i| Vec2::from(p.uvs.as_ref().unwrap()[i as usize]));
            let colour = [t[0], t[1], t[2]].map(|i| p.colour.as_ref().unwrap()[i as usize]);
            shading.push((c, uv, colour, factor, texture));
        }
        mesh.object_radiance.push(Vec3::ZERO);
    }
    mesh.vertex_radiance = vec![Vec3::ZERO; mesh.positions.len()];
    mesh.normals = vec![Vec3::Y; mesh.positions.len()];
    let file = radiosity::display::render(&mesh, &render, &|f| {
        let (c, uv, colour, factor, texture) = &shading[f.triangle as usize];
        let d = (c[1] - c[0]).cross(c[2] - c[0]);
        let l2 = d.length_squared();
        let a = (c[2] - c[1]).cross(f.position - c[1]).dot(d) / l2;
        let b = (c[0] - c[2]).cross(f.position - c[2]).dot(d) / l2;
        let w = [a, b, 1.0 - a - b];
        let q = uv[0] * w[0] + uv[1] * w[1] + uv[2] * w[2];
        let light = (colour[0] * w[0] + colour[1] * w[1] + colour[2] * w[2]) * 16.0;
        let base = match texture {
            Some(i) => *factor * texel(&images[*i], q),
            None => *factor,
        };
        base * light
    })
    .unwrap();
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (a, b) in file.pixels().iter().zip(ours.pixels()) {
        num += (*a - *b).as_dvec3().length_squared();
        den += b.as_dvec3().length_squared();
    }
    let rmse = (num / den).sqrt();
    eprintln!(
        "the file rendered alone against our render: relative RMSE {:.2}%",
        100.0 * rmse
    );
    assert!(rmse < 0.02, "{rmse}");
}

/// A JSON scene whose only object is a glTF file, placed by a transform: `--onto input` writes
/// the glTF document itself (its 8 nodes and their vertices as written, not moved), with every
/// object covered by the solution in the placed world and its means the element bake's.
#[test]
fn a_json_scene_of_one_gltf_bakes_onto_that_document() {
    let glb =
        std::fs::read(support::repo().join("tests/data/gltf/cornell_box_triangles.glb")).unwrap();
    let json = br#"{"objects": [{"gltf": "cornell.glb", "transform": {"scale": 0.002, "translate": [1, 2, 3]}}]}"#;
    let dir = support::write_files(
        "onto_json_gltf",
        &[("cornell.glb", &glb), ("scene.json", json)],
    );
    let scene_path = dir.join("scene.json");
    let asset = GltfAsset::of_json_scene(&scene_path)
        .unwrap()
        .expect("one glTF object");
    assert!(
        GltfAsset::of_json_scene(support::scene_path("cornell_box.json"))
            .unwrap()
            .is_none()
    );
    let mut session = Session::builder(Scene::load(&scene_path).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let out = dir.join("onto.glb");
    let objects = session
        .save_bake_onto_gltf(&out, &asset, &OntoOptions::default())
        .unwrap();
    assert_eq!(objects.len(), 8);
    assert!(
        objects.iter().all(|o| (o.coverage - 1.0).abs() < 1e-6),
        "{objects:?}"
    );
    let (_, _, _, before) = primitives(&dir.join("cornell.glb"));
    let (_, _, _, after) = primitives(&out);
    let elements = session.solution().bake();
    for (b, a) in before.iter().zip(&after) {
        assert_eq!(b.positions, a.positions, "{}", a.node);
        let (mean, _) = mean_over(a, a.radiance.as_ref().unwrap());
        let expected = element_mean(&elements, &a.node);
        assert!(
            relative(mean, expected) < 1e-4,
            "{}: {mean} vs {expected}",
            a.node
        );
    }
}
