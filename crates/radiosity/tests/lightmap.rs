//! Lightmaps (`bake --lightmap SIZE`) read back as a viewer reads them, bilinearly through the
//! lightmap coordinates: per-object means against the element solution, and across the
//! Cornell box's block edges (where every face is a chart of its own) no jump the solution
//! does not have; the files (EXR atlas, glb with `TEXCOORD_1`) as written.

mod support;

use glam::{DVec3, Vec2, Vec3};
use radiosity::Session;
use radiosity::display::{AtlasLayout, Exposure, InputMesh, Lightmap, LightmappedPrimitive};
use radiosity::scene::Scene;

/// Bilinear lookup in the atlas at `uv` (glTF's convention), texel centres at half-integers,
/// clamped at the border, as a viewer's linear sampler with clamp-to-edge reads it.
fn bilinear(lightmap: &Lightmap, atlas: usize, uv: Vec2) -> Vec3 {
    let atlas = &lightmap.atlases[atlas].image;
    let (w, h) = (atlas.width() as i64, atlas.height() as i64);
    let (x, y) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |i: i64, j: i64| atlas.pixel(i.clamp(0, w - 1) as u32, j.clamp(0, h - 1) as u32);
    let (i, j) = (x0 as i64, y0 as i64);
    (at(i, j) * (1.0 - fx) + at(i + 1, j) * fx) * (1.0 - fy)
        + (at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx) * fy
}

fn cornell() -> (Session, InputMesh) {
    let scene = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    let input = InputMesh::from_scene(&scene);
    let mut session = Session::builder(scene).build().unwrap();
    session.solve().unwrap();
    (session, input)
}

/// The lightmap's mean over a triangle: uniform points (centroids of a regular split's upright
/// sub-triangles) looked up bilinearly.
fn triangle_mean(
    lightmap: &Lightmap,
    atlas: usize,
    p: &LightmappedPrimitive,
    t: [u32; 3],
) -> (DVec3, f64) {
    const N: usize = 128;
    let [a, b, c] = t.map(|i| p.positions[i as usize].as_dvec3());
    let area = 0.5 * (b - a).cross(c - a).length();
    let uv = t.map(|i| p.lightmap_uvs[i as usize]);
    let mut sum = DVec3::ZERO;
    let mut n = 0;
    for u in 0..N {
        for v in 0..N - u {
            let (s, r) = (
                (u as f32 + 1.0 / 3.0) / N as f32,
                (v as f32 + 1.0 / 3.0) / N as f32,
            );
            let q = uv[0] * (1.0 - s - r) + uv[1] * s + uv[2] * r;
            sum += bilinear(lightmap, atlas, q).as_dvec3();
            n += 1;
        }
    }
    (sum / n as f64, area)
}

/// Per object, the lightmap's area mean (read bilinearly) is the element solution's within 1%,
/// in one shared atlas and in one atlas per object; the EXRs hold the atlases; the glb carries
/// `TEXCOORD_1` and the atlases.
#[test]
fn lightmap_means_are_the_solutions_and_the_files_hold_them() {
    let (mut session, input) = cornell();
    let report = session.report();
    for layout in [AtlasLayout::Shared(512), AtlasLayout::PerObject(0.3)] {
        let lightmap = session.solution().lightmap(&input, layout).unwrap();
        let expected_atlases = match layout {
            AtlasLayout::Shared(_) => 1,
            AtlasLayout::PerObject(_) => 8,
        };
        assert_eq!(lightmap.atlases.len(), expected_atlases);
        for object in &lightmap.objects {
            let atlas = object.atlas.unwrap();
            let (mut sum, mut area) = (DVec3::ZERO, 0.0);
            for p in &object.primitives {
                for t in &p.triangles {
                    let (m, a) = triangle_mean(&lightmap, atlas, p, *t);
                    sum += m * a;
                    area += a;
                }
            }
            let mean = sum / area;
            let ours = report
                .objects
                .iter()
                .find(|o| o.name == object.name)
                .unwrap()
                .radiance;
            let e = ((mean - ours).abs() / ours.abs().max(DVec3::splat(1e-12))).max_element();
            eprintln!(
                "{layout:?} {}: lightmap {mean} vs {ours}: {:.3}%",
                object.name,
                100.0 * e
            );
            assert!(e < 0.01, "{}: {mean} vs {ours}", object.name);
        }
        let dir = support::write_files("lightmap_files", &[]);
        let glb = dir.join("cornell.glb");
        let (written, files) = session
            .save_lightmap(&glb, &input, layout, Exposure::Auto, false)
            .unwrap();
        assert_eq!(files.len(), expected_atlases);
        for (atlas, file) in written.atlases.iter().zip(&files) {
            let read = support::reference::read_exr(file);
            assert_eq!(
                (read.width, read.height),
                (atlas.image.width(), atlas.image.height())
            );
            assert!(read.pixels.iter().zip(atlas.image.pixels()).all(|(a, b)| {
                (*a - *b).abs().max_element() <= 1e-3 * b.max_element().max(1e-3)
            }));
        }
        let (document, _, images) = gltf::import(&glb).unwrap();
        assert_eq!(images.len(), expected_atlases);
        for mesh in document.meshes() {
            for primitive in mesh.primitives() {
                assert!(primitive.get(&gltf::Semantic::TexCoords(1)).is_some());
                let texture = primitive
                    .material()
                    .pbr_metallic_roughness()
                    .base_color_texture()
                    .unwrap();
                assert_eq!(texture.tex_coord(), 1);
                assert!(primitive.material().unlit());
            }
        }
    }
}

/// Across every edge where two charts meet on the Cornell box's blocks (each face is its own
/// chart), the lightmap read a quarter texel to either side jumps by no more than the solution
/// does at the same two points, beyond what a texel's averaging moves a value (1% of the
/// brighter side): the gutters hold each chart's own light.
#[test]
fn chart_seams_jump_no_more_than_the_solution() {
    let (session, input) = cornell();
    let solution = session.solution();
    let lightmap = solution.lightmap(&input, AtlasLayout::Shared(512)).unwrap();
    let delta = 0.25 / lightmap.atlases[0].texels_per_unit as f32;
    let mut seams = 0;
    let mut worst = 0.0f32;
    for (k, object) in lightmap.objects.iter().enumerate() {
        if !object.name.ends_with("block") {
            continue;
        }
        let onto = solution.onto(k);
        let p = &object.primitives[0];
        let key = |v: Vec3| v.to_array().map(f32::to_bits);
        for (a, ta) in p.triangles.iter().enumerate() {
            for tb in p.triangles.iter().skip(a + 1) {
                for ea in 0..3 {
                    let (pa, qa) = (ta[ea], ta[(ea + 1) % 3]);
                    let shared = (0..3).any(|eb| {
                        let (pb, qb) = (tb[eb], tb[(eb + 1) % 3]);
                        key(p.positions[pa as usize]) == key(p.positions[qb as usize])
                            && key(p.positions[qa as usize]) == key(p.positions[pb as usize])
                    });
                    if !shared {
                        continue;
                    }
                    let side = |t: &[u32; 3]| {
                        let c = t.map(|i| p.positions[i as usize]);
                        let normal = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
                        let (e0, e1) = (p.positions[pa as usize], p.positions[qa as usize]);
                        let mid = (e0 + e1) * 0.5;
                        let inward = normal.cross(e1 - e0).normalize();
                        let inward = if inward.dot((c[0] + c[1] + c[2]) / 3.0 - mid) < 0.0 {
                            -inward
                        } else {
                            inward
                        };
                        let x = mid + inward * delta;
                        // Barycentric coordinates of x in t, for its lightmap coordinates.
                        let d = (c[1] - c[0]).cross(c[2] - c[0]);
                        let l2 = d.length_squared();
                        let u = (c[2] - c[1]).cross(x - c[1]).dot(d) / l2;
                        let v = (c[0] - c[2]).cross(x - c[2]).dot(d) / l2;
                        let uv = t.map(|i| p.lightmap_uvs[i as usize]);
                        let q = uv[0] * u + uv[1] * v + uv[2] * (1.0 - u - v);
                        (
                            bilinear(&lightmap, 0, q),
                            onto.radiance_at(x, normal).expect("on the surface"),
                        )
                    };
                    let (map_a, sol_a) = side(ta);
                    let (map_b, sol_b) = side(tb);
                    let map_jump = (map_a - map_b).abs().max_element();
                    let sol_jump = (sol_a - sol_b).abs().max_element();
                    let level = sol_a.max(sol_b).max_element();
                    worst = worst.max((map_jump - sol_jump) / level);
                    assert!(
                        map_jump <= sol_jump + 0.01 * level,
                        "{}: lightmap jumps {map_jump} where the solution jumps {sol_jump} ({map_a} | {map_b} vs {sol_a} | {sol_b})",
                        object.name
                    );
                    seams += 1;
                }
            }
        }
    }
    eprintln!(
        "{seams} seam points, worst excess jump {:.3}% of the level",
        100.0 * worst
    );
    assert!(seams >= 16, "{seams}");
}

/// A glTF written here whose author made lightmap coordinates: a room node holding a unit
/// floor (`TEXCOORD_1` on the atlas's middle) and a black lamp of radiance 1 a unit above it.
fn floor_with_lightmap_uvs() -> std::path::PathBuf {
    let floor = [
        [0.0f32, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
    ];
    let lamp = [
        [0.0f32, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let floor_uv1 = [[0.25f32, 0.25], [0.25, 0.75], [0.75, 0.75], [0.75, 0.25]];
    let lamp_uv1 = [[0.05f32, 0.05], [0.2, 0.05], [0.2, 0.2], [0.05, 0.2]];
    let mut bin = Vec::new();
    for p in floor.iter().chain(&lamp) {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    for t in floor_uv1.iter().chain(&lamp_uv1) {
        bin.extend(t.iter().flat_map(|c| c.to_le_bytes()));
    }
    for i in [0u32, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "room", "children": [1, 2], "translation": [0.0, 0.0, 0.0]},
            {"name": "floor", "mesh": 0},
            {"name": "lamp", "mesh": 1}
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2, "TEXCOORD_1": 2}, "indices": 4, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": 1, "TEXCOORD_0": 3, "TEXCOORD_1": 3}, "indices": 4, "material": 1}]}
        ],
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}, "emissiveFactor": [1.0, 1.0, 1.0]}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 1.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 4, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48, "target": 34962},
            {"buffer": 0, "byteOffset": 96, "byteLength": 32, "target": 34962},
            {"buffer": 0, "byteOffset": 128, "byteLength": 32, "target": 34962},
            {"buffer": 0, "byteOffset": 160, "byteLength": 24, "target": 34963}
        ],
        "buffers": [{"uri": "room.bin", "byteLength": bin.len()}]
    });
    let json = serde_json::to_vec_pretty(&document).unwrap();
    support::write_files(
        "lightmap_own_uvs_input",
        &[("room.gltf", &json), ("room.bin", &bin)],
    )
    .join("room.gltf")
}

/// The author's own `TEXCOORD_1` holds the light and the document keeps its hierarchy: the
/// floor's region of the atlas, read bilinearly, is the closed form L = ρ · Le · F (F =
/// 0.19982 between parallel unit squares a unit apart) within 1%, and the output's nodes are
/// the input's, its floor's material unlit and reading the atlas through `TEXCOORD_1`.
#[test]
fn the_authors_lightmap_coordinates_are_used_and_the_document_kept() {
    let input = floor_with_lightmap_uvs();
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    assert!(asset.has_lightmap_uvs());
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let dir = support::write_files("lightmap_own_uvs", &[]);
    let glb = dir.join("room.glb");
    let (atlas, files) = session
        .save_lightmap_onto_gltf(&glb, &asset, 128, Exposure::Auto, true)
        .unwrap();
    assert_eq!(files.len(), 2);
    let lightmap = Lightmap {
        atlases: vec![atlas],
        objects: Vec::new(),
    };
    // The floor's square [0.25, 0.75]² of the atlas, a texel inside its edges.
    let mut sum = Vec3::ZERO;
    let n = 60;
    for i in 0..n {
        for j in 0..n {
            let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            sum += bilinear(&lightmap, 0, Vec2::new(0.25 + 0.5 * u, 0.25 + 0.5 * v));
        }
    }
    let mean = sum / (n * n) as f32;
    let expected = 0.5 * 0.19982;
    let e = (mean.x - expected).abs() / expected;
    eprintln!(
        "floor from its own lightmap coordinates {mean} against {expected}: {:.3}%",
        100.0 * e
    );
    assert!(e < 0.01, "{mean} vs {expected}");
    let (document, _, images) = gltf::import(&glb).unwrap();
    let names: Vec<_> = document
        .nodes()
        .map(|n| n.name().unwrap_or("").to_owned())
        .collect();
    assert_eq!(names, ["room", "floor", "lamp"]);
    assert_eq!(document.nodes().next().unwrap().children().count(), 2);
    assert_eq!(images.len(), 1);
    let floor = document
        .meshes()
        .next()
        .unwrap()
        .primitives()
        .next()
        .unwrap();
    let texture = floor
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .unwrap();
    assert_eq!(texture.tex_coord(), 1);
    assert!(floor.material().unlit());
    if let Some(report) = support::gltf_validator(&[glb.as_path()]) {
        let line = format!("{}: 0 error(s), 0 warning(s)", glb.display());
        assert!(report.contains(&line), "{line} not in\n{report}");
    }
}

/// Blender (Debian's package, headless) imports the lightmapped `.glb` with both UV maps on
/// every mesh, the atlas as an image, and materials whose image node reads the second UV map.
/// It runs where `blender` is on the path (`.ci/run` installs it); elsewhere it says so and
/// passes.
#[test]
fn blender_imports_the_lightmap_uvs_and_texture() {
    let (mut session, input) = cornell();
    let dir = support::write_files("lightmap_blender", &[]);
    let glb = dir.join("cornell.glb");
    session
        .save_lightmap(
            &glb,
            &input,
            AtlasLayout::Shared(256),
            Exposure::Auto,
            false,
        )
        .unwrap();
    let script = support::repo().join("tools/blender/check_gltf_import.py");
    let mut command = std::process::Command::new("blender");
    command
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&glb);
    // Blender's own Python may lack numpy: take the one the test's python3 has, if any.
    if let Ok(out) = std::process::Command::new("python3")
        .args([
            "-c",
            "import numpy, os; print(os.path.dirname(os.path.dirname(numpy.__file__)))",
        ])
        .output()
        && out.status.success()
    {
        command.env("NUMPY_SITE", String::from_utf8_lossy(&out.stdout).trim());
    }
    let out = match command.output() {
        Ok(out) => out,
        Err(e) => {
            eprintln!("blender not found ({e}): not run");
            return;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    let Some(line) = stdout.lines().find_map(|l| l.strip_prefix("RESULT ")) else {
        panic!(
            "blender printed no result:\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let result: serde_json::Value = serde_json::from_str(line).unwrap();
    let objects = result["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 8, "{line}");
    assert!(
        result["images"]
            .as_array()
            .unwrap()
            .iter()
            .any(|i| i == "lightmap0"),
        "{line}"
    );
    for o in objects {
        let layers = o["uv_layers"].as_array().unwrap();
        assert_eq!(layers.len(), 2, "{line}");
        for m in o["materials"].as_array().unwrap() {
            assert!(
                m["images"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|i| i == "lightmap0"),
                "{line}"
            );
            assert!(
                m["uv_maps"].as_array().unwrap().contains(&layers[1]),
                "{line}"
            );
        }
    }
}

/// A one-quad atlas's covered texels are the quad's area at the density: a unit square at 16
/// texels per unit lands on 16 × 16 whole texels, at 10.5 on 11 × 11 (the last row and
/// column partly), and in a shared atlas on ⌈d⌉² at the density d the packer found.
#[test]
fn a_quads_covered_texels_are_its_area_at_the_density() {
    let dir = support::write_files(
        "lightmap_covered_texels",
        &[
            ("square.obj", support::lit_square_obj("").as_bytes()),
            ("lit.mtl", support::LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("square.obj")).unwrap();
    let input = InputMesh::from_scene(&scene);
    let mut session = Session::builder(scene).build().unwrap();
    session.solve().unwrap();
    for (layout, expected) in [
        (AtlasLayout::PerObject(16.0), Some(256)),
        (AtlasLayout::PerObject(10.5), Some(121)),
        (AtlasLayout::Shared(64), None),
    ] {
        let lightmap = session.solution().lightmap(&input, layout).unwrap();
        let atlas = &lightmap.atlases[0];
        assert_eq!(atlas.n_charts, 1);
        let side = atlas.texels_per_unit.ceil() as u64;
        assert_eq!(
            atlas.covered_texels,
            expected.unwrap_or(side * side),
            "{layout:?}"
        );
    }
}
