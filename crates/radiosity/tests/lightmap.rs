//! Lightmaps (`bake --lightmap SIZE`) read back as a viewer reads them, bilinearly through the
//! lightmap coordinates: per-object means against the element solution, and across the
//! Cornell box's block edges (where every face is a chart of its own) no jump the solution
//! does not have; the files (EXR atlas, glb with `TEXCOORD_1`) as written.

mod support;

use glam::{DVec3, Vec2, Vec3};
use radiosity::Session;
use radiosity::display::{
    AtlasLayout, InputMesh, Lightmap, LightmapOptions, LightmappedObject, LightmappedPrimitive,
};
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

/// An object's lightmap mean over its surface, read bilinearly ([`triangle_mean`]).
fn object_mean(lightmap: &Lightmap, object: &LightmappedObject) -> DVec3 {
    let atlas = object.atlas.unwrap();
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    for p in &object.primitives {
        for t in &p.triangles {
            let (m, a) = triangle_mean(lightmap, atlas, p, *t);
            sum += m * a;
            area += a;
        }
    }
    sum / area
}

/// Every object's lightmap mean is its element solution's (`report`) within 1% per channel.
fn assert_means_within_one_percent(
    lightmap: &Lightmap,
    report: &radiosity::display::Report,
    layout: AtlasLayout,
) {
    for object in &lightmap.objects {
        let mean = object_mean(lightmap, object);
        let what = format!("{layout:?} lightmap");
        assert_within_one_percent(
            &object.name,
            &what,
            mean,
            report_radiance(report, &object.name),
        );
    }
}

/// The report's mean radiance of object `name`.
fn report_radiance(report: &radiosity::display::Report, name: &str) -> DVec3 {
    report
        .objects
        .iter()
        .find(|o| o.name == name)
        .unwrap()
        .radiance
}

/// `ours` (what `what` reads for object `name`) within 1% per channel of the solution's
/// `expected`.
fn assert_within_one_percent(name: &str, what: &str, ours: DVec3, expected: DVec3) {
    let e = ((ours - expected).abs() / expected.abs().max(DVec3::splat(1e-12))).max_element();
    eprintln!("{name}: {what} {ours} vs {expected}: {:.3}%", 100.0 * e);
    assert!(e < 0.01, "{name}: {what} {ours} vs {expected}");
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
        assert_means_within_one_percent(&lightmap, &report, layout);
        let dir = support::write_files("lightmap_files", &[]);
        let glb = dir.join("cornell.glb");
        let (written, files) = session
            .save_lightmap(&glb, &input, layout, &LightmapOptions::default())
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
    let floor = support::UNIT_FLOOR;
    let lamp = support::UNIT_LAMP;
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
        ]
    });
    support::write_gltf("lightmap_own_uvs_input", "room", document, &bin)
}

/// The mean of `atlas` over the floor's square [0.25, 0.75]² of [`floor_with_lightmap_uvs`],
/// read bilinearly at a regular grid of points.
fn floor_square_mean(atlas: radiosity::display::Atlas) -> Vec3 {
    let lightmap = Lightmap {
        atlases: vec![atlas],
        objects: Vec::new(),
    };
    let mut sum = Vec3::ZERO;
    let n = 60;
    for i in 0..n {
        for j in 0..n {
            let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            sum += bilinear(&lightmap, 0, Vec2::new(0.25 + 0.5 * u, 0.25 + 0.5 * v));
        }
    }
    sum / (n * n) as f32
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
        .save_lightmap_onto_gltf(
            &glb,
            &asset,
            128,
            &LightmapOptions {
                png: true,
                ..Default::default()
            },
        )
        .unwrap();
    assert_eq!(files.len(), 2);
    let mean = floor_square_mean(atlas);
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
            &LightmapOptions::default(),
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

/// A glTF written here without lightmap coordinates, in a hierarchy: a room node (moved by 5
/// along x) holding a unit floor placed twice (near, and far at x + 30, one mesh for both)
/// and a black lamp of radiance 1 a unit above the near one, drawn without indices. The floor
/// carries per-vertex colours (normalized u8) and an attribute of the author's own (`_TAG`,
/// u16 VEC3, strided), which the lightmap must keep for every split vertex.
fn rooms_without_lightmap_uvs() -> std::path::PathBuf {
    let floor = support::UNIT_FLOOR;
    let lamp = [
        [0.0f32, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let mut bin = Vec::new();
    for p in floor.iter().chain(&lamp) {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    // 120 bytes so far. Colours: 4 × 4 bytes.
    for k in 0..4u8 {
        bin.extend_from_slice(&[40 * k, 255 - 40 * k, 7, 255]);
    }
    // 136: tags, 3 × u16 in 8-byte strides.
    for k in 0..4u16 {
        for c in 0..3u16 {
            bin.extend_from_slice(&(1000 * k + c).to_le_bytes());
        }
        bin.extend_from_slice(&[0, 0]);
    }
    // 168: indices.
    for i in [0u32, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "room", "children": [1, 2, 3], "translation": [5.0, 0.0, 0.0]},
            {"name": "near", "mesh": 0},
            {"name": "far", "mesh": 0, "translation": [30.0, 0.0, 0.0]},
            {"name": "lamp", "mesh": 1}
        ],
        "meshes": [
            {"name": "floor", "primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 2, "_TAG": 3}, "indices": 4, "material": 0}]},
            {"name": "lamp", "primitives": [{"attributes": {"POSITION": 1}, "material": 1}]}
        ],
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}, "emissiveFactor": [1.0, 1.0, 1.0]}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 6, "type": "VEC3", "min": [0.0, 1.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5123, "count": 4, "type": "VEC3"},
            {"bufferView": 3, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 120, "target": 34962},
            {"buffer": 0, "byteOffset": 120, "byteLength": 16, "target": 34962},
            {"buffer": 0, "byteOffset": 136, "byteLength": 32, "byteStride": 8, "target": 34962},
            {"buffer": 0, "byteOffset": 168, "byteLength": 24, "target": 34963}
        ]
    });
    support::write_gltf("lightmap_charts_input", "rooms", document, &bin)
}

/// The `_TAG` attribute of `primitive`, read from the glb's own bytes.
fn tags(primitive: &gltf::Primitive<'_>, blob: &[u8]) -> Vec<[u16; 3]> {
    let (_, accessor) = primitive
        .attributes()
        .find(|(s, _)| *s == gltf::Semantic::Extras("TAG".into()))
        .expect("the author's attribute is kept");
    let view = accessor.view().unwrap();
    let stride = view.stride().unwrap_or(6);
    (0..accessor.count())
        .map(|k| {
            let at = view.offset() + accessor.offset() + k * stride;
            [0, 1, 2].map(|c| u16::from_le_bytes([blob[at + 2 * c], blob[at + 2 * c + 1]]))
        })
        .collect()
}

/// Charts made for a glTF without lightmap coordinates go into the author's own document:
/// the nodes, names, hierarchy and transforms are the input's (the second floor gets a copy of
/// the shared mesh), every split vertex carries the file's own position, colour and `_TAG` of
/// the vertex it copies, the near floor's light read through the lightmap is the closed form
/// L = ρ · Le · F (F = 0.19982) within 1%, and the file passes the Khronos validator.
#[test]
fn generated_charts_go_into_the_authors_document() {
    let input = rooms_without_lightmap_uvs();
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    assert!(!asset.has_lightmap_uvs());
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let dir = support::write_files("lightmap_charts", &[]);
    let glb = dir.join("rooms.glb");
    let (lightmap, files) = session
        .save_lightmap_into_gltf(
            &glb,
            &asset,
            AtlasLayout::Shared(128),
            &LightmapOptions::default(),
        )
        .unwrap();
    assert_eq!(files.len(), 1);
    let (before, _, _) = gltf::import(&input).unwrap();
    let (after, buffers, images) = gltf::import(&glb).unwrap();
    assert_eq!(images.len(), 1);
    let nodes = |d: &gltf::Document| -> Vec<_> {
        d.nodes()
            .map(|n| {
                let children: Vec<usize> = n.children().map(|c| c.index()).collect();
                (
                    n.name().map(str::to_owned),
                    children,
                    n.transform().matrix(),
                )
            })
            .collect()
    };
    assert_eq!(nodes(&before), nodes(&after));
    let mesh_of = |name: &str| {
        after
            .nodes()
            .find(|n| n.name() == Some(name))
            .and_then(|n| n.mesh())
            .unwrap()
    };
    assert_ne!(mesh_of("near").index(), mesh_of("far").index());
    let input_positions = support::UNIT_FLOOR;
    for name in ["near", "far"] {
        let object = lightmap.objects.iter().find(|o| o.name == name).unwrap();
        let split = &object.primitives[0];
        let primitive = mesh_of(name).primitives().next().unwrap();
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let colours: Vec<[u8; 4]> = reader.read_colors(0).unwrap().into_rgba_u8().collect();
        let uv1: Vec<[f32; 2]> = reader.read_tex_coords(1).unwrap().into_f32().collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(positions.len(), split.original.len());
        assert_eq!(indices.len(), 6);
        let tags = tags(&primitive, &buffers[0]);
        for (k, &i) in split.original.iter().enumerate() {
            let i = i as usize;
            assert_eq!(positions[k], input_positions[i]);
            assert_eq!(colours[k], [40 * i as u8, 255 - 40 * i as u8, 7, 255]);
            assert_eq!(tags[k], [0, 1, 2].map(|c| 1000 * i as u16 + c));
            assert_eq!(uv1[k], split.lightmap_uvs[k].to_array());
        }
        let material = primitive.material();
        assert!(material.unlit());
        let texture = material
            .pbr_metallic_roughness()
            .base_color_texture()
            .unwrap();
        assert_eq!(texture.tex_coord(), 1);
    }
    let near = lightmap.objects.iter().find(|o| o.name == "near").unwrap();
    let mean = object_mean(&lightmap, near);
    let expected = 0.5 * 0.19982;
    let e = (mean.x - expected).abs() / expected;
    eprintln!(
        "near floor through generated charts {mean} against {expected}: {:.3}%",
        100.0 * e
    );
    assert!(e < 0.01, "{mean} vs {expected}");
    if let Some(report) = support::gltf_validator(&[glb.as_path()]) {
        let line = format!("{}: 0 error(s), 0 warning(s)", glb.display());
        assert!(report.contains(&line), "{line} not in\n{report}");
    }
}

/// The Cornell box as a glTF file, lightmapped in charts made for its own primitives: every
/// object's lightmap mean is the element solution's within 1%, shared and per object.
#[test]
fn a_gltf_cornell_box_lightmapped_in_its_own_document_keeps_its_means() {
    let input = support::repo().join("tests/data/gltf/cornell_box_triangles.glb");
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let report = session.report();
    for layout in [AtlasLayout::Shared(512), AtlasLayout::PerObject(0.3)] {
        let lightmap = session.solution().lightmap_asset(&asset, layout).unwrap();
        assert_means_within_one_percent(&lightmap, &report, layout);
        let glb = support::write_files("lightmap_cornell_gltf", &[]).join("cornell.glb");
        session
            .save_lightmap_into_gltf(&glb, &asset, layout, &LightmapOptions::default())
            .unwrap();
        if let Some(report) = support::gltf_validator(&[glb.as_path()]) {
            let line = format!("{}: 0 error(s), 0 warning(s)", glb.display());
            assert!(report.contains(&line), "{line} not in\n{report}");
        }
    }
}

/// An 8-bit sRGB glTF image decoded to linear values × `intensity`, as an atlas.
fn decoded_atlas(image: &gltf::image::Data, intensity: f32) -> radiosity::display::Atlas {
    let channels = image.pixels.len() / (image.width * image.height) as usize;
    let decode = support::srgb_decode;
    let pixels = image
        .pixels
        .chunks(channels)
        .map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2])) * intensity)
        .collect();
    radiosity::display::Atlas {
        image: radiosity::display::Image::new(image.width, image.height, pixels).unwrap(),
        n_charts: 0,
        texels_per_unit: 0.0,
        covered_texels: 0,
    }
}

/// With `--lightmap-material moz` the author's lit materials stay and read the irradiance
/// through `MOZ_lightmap`: read back from the file alone (the PNG decoded, times the
/// extension's intensity, bilinearly through `TEXCOORD_1`), the near floor's ρ·E/π is the
/// closed form ρ · Le · F within 1%; through the author's own `TEXCOORD_1` too; both files pass
/// the Khronos validator with 0 errors and 0 warnings. On the Cornell box as glTF, every
/// object that does not emit has ρ·E/π from the irradiance atlas within 1% of its mean
/// radiance.
#[test]
fn moz_lightmaps_keep_the_materials_and_hold_the_irradiance() {
    let options = LightmapOptions {
        materials: radiosity::display::LightmapMaterials::MozLightmap,
        ..Default::default()
    };
    let expected = 0.5 * 0.19982;
    // Generated charts.
    let input = rooms_without_lightmap_uvs();
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let dir = support::write_files("lightmap_moz", &[]);
    let glb = dir.join("rooms.glb");
    let (lightmap, _) = session
        .save_lightmap_into_gltf(&glb, &asset, AtlasLayout::Shared(128), &options)
        .unwrap();
    // The document as written (the gltf crate drops extensions it does not know).
    let read = |glb: &std::path::Path| {
        let (document, _, images) = gltf::import(glb).unwrap();
        let bytes = std::fs::read(glb).unwrap();
        let length = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + length]).unwrap();
        (document, images, json)
    };
    let (document, images, json) = read(&glb);
    let floor = json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "floor")
        .unwrap()
        .clone();
    assert!(
        floor["extensions"]["KHR_materials_unlit"].is_null(),
        "{floor}"
    );
    assert_eq!(floor["pbrMetallicRoughness"]["baseColorFactor"][0], 0.5);
    let moz = &floor["extensions"]["MOZ_lightmap"];
    assert_eq!(moz["texCoord"], 1, "{floor}");
    let texture = document
        .textures()
        .nth(moz["index"].as_u64().unwrap() as usize)
        .unwrap();
    let image = &images[texture.source().index()];
    let atlas = decoded_atlas(image, moz["intensity"].as_f64().unwrap() as f32);
    let read_back = Lightmap {
        atlases: vec![atlas],
        objects: Vec::new(),
    };
    let near = lightmap.objects.iter().find(|o| o.name == "near").unwrap();
    let e = object_mean(&read_back, near);
    let l = 0.5 * e.x / std::f64::consts::PI;
    let error = (l - expected).abs() / expected;
    eprintln!(
        "near floor from MOZ_lightmap: E {e}, rho E / pi {l} against {expected}: {:.3}%",
        100.0 * error
    );
    assert!(error < 0.01, "{l} vs {expected}");
    // The author's own coordinates.
    let own = floor_with_lightmap_uvs();
    let own_asset = radiosity::scene::GltfAsset::read(&own).unwrap();
    let mut own_session = Session::builder(Scene::load(&own).unwrap())
        .build()
        .unwrap();
    own_session.solve().unwrap();
    let own_glb = dir.join("room.glb");
    own_session
        .save_lightmap_onto_gltf(&own_glb, &own_asset, 128, &options)
        .unwrap();
    let (own_document, own_images, own_json) = read(&own_glb);
    let own_floor = &own_json["materials"][0];
    let moz = &own_floor["extensions"]["MOZ_lightmap"];
    assert_eq!(moz["texCoord"], 1, "{own_floor}");
    let texture = own_document
        .textures()
        .nth(moz["index"].as_u64().unwrap() as usize)
        .unwrap();
    let atlas = decoded_atlas(
        &own_images[texture.source().index()],
        moz["intensity"].as_f64().unwrap() as f32,
    );
    let l = 0.5 * f64::from(floor_square_mean(atlas).x) / std::f64::consts::PI;
    let error = (l - expected).abs() / expected;
    eprintln!(
        "floor from its own TEXCOORD_1 through MOZ_lightmap: {l} against {expected}: {:.3}%",
        100.0 * error
    );
    assert!(error < 0.01, "{l} vs {expected}");
    if let Some(report) = support::gltf_validator(&[glb.as_path(), own_glb.as_path()]) {
        for file in [&glb, &own_glb] {
            let line = format!("{}: 0 error(s), 0 warning(s)", file.display());
            assert!(report.contains(&line), "{line} not in\n{report}");
        }
    }
    // The Cornell box: ρ·E/π per object against its mean radiance.
    let cornell = support::repo().join("tests/data/gltf/cornell_box_triangles.glb");
    let cornell_asset = radiosity::scene::GltfAsset::read(&cornell).unwrap();
    let mut session = Session::builder(Scene::load(&cornell).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let report = session.report();
    let solution = session.solution();
    let mut lightmap = solution
        .lightmap_asset(&cornell_asset, AtlasLayout::Shared(512))
        .unwrap();
    let irradiance = solution.irradiance_atlases(&lightmap).unwrap();
    lightmap.atlases[0].image = irradiance.into_iter().next().unwrap();
    let scene = session.scene();
    for object in &lightmap.objects {
        let o = scene
            .objects
            .iter()
            .find(|o| o.name == object.name)
            .unwrap();
        let material = scene.material(o.polygons[0].material);
        if material.emission.max_element() > 0.0 {
            continue;
        }
        let e = object_mean(&lightmap, object);
        let l = material.reflectance.as_dvec3() * e / std::f64::consts::PI;
        assert_within_one_percent(
            &object.name,
            "rho E / pi",
            l,
            report_radiance(&report, &object.name),
        );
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

/// A unit cube of 8 shared corners (its charts split every corner three ways), placed by two
/// nodes, with a LINES primitive along one edge sharing the cube's material; a lamp above.
fn two_cubes_and_a_line() -> std::path::PathBuf {
    let corners: Vec<[f32; 3]> = (0..8)
        .map(|k| [(k & 1) as f32, ((k >> 1) & 1) as f32, ((k >> 2) & 1) as f32])
        .collect();
    // Outward, counter-clockwise: -x, +x, -y, +y, -z, +z.
    let quads = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut bin = Vec::new();
    for p in corners
        .iter()
        .chain(&support::UNIT_LAMP.map(|p| [p[0] - 2.0, p[1] + 2.0, p[2] - 2.0]))
    {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    // 144 bytes: the cube's 36 indices, then the lamp's 6, then the line's 2.
    for q in quads {
        for i in [q[0], q[1], q[2], q[0], q[2], q[3]] {
            bin.extend_from_slice(&(i as u32).to_le_bytes());
        }
    }
    for i in [0u32, 1, 2, 0, 2, 3, 0, 1] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let lamp_min = [-2.0f32, 3.0, -2.0];
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "a", "mesh": 0},
            {"name": "b", "mesh": 0, "translation": [3.0, 0.0, 0.0]},
            {"name": "lamp", "mesh": 1}
        ],
        "meshes": [
            {"primitives": [
                {"attributes": {"POSITION": 0}, "indices": 2, "material": 0},
                {"attributes": {"POSITION": 0}, "indices": 4, "material": 0, "mode": 1}
            ]},
            {"primitives": [{"attributes": {"POSITION": 1}, "indices": 3, "material": 1}]}
        ],
        "materials": [
            {"name": "cube", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}, "emissiveFactor": [1.0, 1.0, 1.0]}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 0, "byteOffset": 96, "componentType": 5126, "count": 4, "type": "VEC3", "min": lamp_min, "max": [-1.0, 3.0, -1.0]},
            {"bufferView": 1, "componentType": 5125, "count": 36, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": 144, "componentType": 5125, "count": 6, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": 168, "componentType": 5125, "count": 2, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 144, "target": 34962},
            {"buffer": 0, "byteOffset": 144, "byteLength": 176, "target": 34963}
        ]
    });
    support::write_gltf("lightmap_two_cubes_input", "cubes", document, &bin)
}

/// Both placements of a shared mesh whose charts split its corners keep the input's geometry
/// (each triangle the input's triangle, by position: the second copy is made from the mesh as
/// written), and a LINES primitive sharing the cube's material keeps that material as written
/// while the cubes get copies showing the atlas; the file passes the validator.
#[test]
fn shared_meshes_and_unbaked_primitives_keep_what_they_were() {
    let input = two_cubes_and_a_line();
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .elements(468)
        .build()
        .unwrap();
    session.solve().unwrap();
    let glb = support::write_files("lightmap_two_cubes", &[]).join("cubes.glb");
    session
        .save_lightmap_into_gltf(
            &glb,
            &asset,
            AtlasLayout::Shared(256),
            &LightmapOptions::default(),
        )
        .unwrap();
    let (document, buffers, _) = gltf::import(&glb).unwrap();
    let (before, before_buffers, _) = gltf::import(&input).unwrap();
    let triangles = |p: &gltf::Primitive<'_>, buffers: &[gltf::buffer::Data]| {
        let reader = p.reader(|b| Some(&buffers[b.index()]));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        let mut list: Vec<[[u32; 3]; 3]> = indices
            .chunks(3)
            .map(|t| {
                t.iter()
                    .map(|&i| positions[i as usize].map(f32::to_bits))
                    .collect::<Vec<_>>()
                    .try_into()
                    .unwrap()
            })
            .collect();
        list.sort();
        list
    };
    let cube = before.meshes().next().unwrap().primitives().next().unwrap();
    let expected = triangles(&cube, &before_buffers);
    assert_eq!(expected.len(), 12);
    for name in ["a", "b"] {
        let mesh = document
            .nodes()
            .find(|n| n.name() == Some(name))
            .unwrap()
            .mesh()
            .unwrap();
        let primitives: Vec<_> = mesh.primitives().collect();
        assert_eq!(triangles(&primitives[0], &buffers), expected, "{name}");
        assert!(primitives[0].material().unlit(), "{name}");
        let line = &primitives[1];
        assert_eq!(line.mode(), gltf::mesh::Mode::Lines);
        assert!(
            !line.material().unlit(),
            "{name}: the line keeps its material"
        );
        assert!(
            line.material()
                .pbr_metallic_roughness()
                .base_color_texture()
                .is_none()
        );
        assert_ne!(line.material().index(), primitives[0].material().index());
    }
    if let Some(report) = support::gltf_validator(&[glb.as_path()]) {
        let line = format!("{}: 0 error(s), 0 warning(s)", glb.display());
        assert!(report.contains(&line), "{line} not in\n{report}");
    }
}

/// A glTF the loader accepts whose author attribute claims far more elements than its buffer
/// holds (a MAT4 accessor of 2³⁴ elements on a 96-byte view): the lightmap into its document is
/// refused with the accessor named, before anything of that size is allocated.
#[test]
fn an_accessor_past_its_buffer_is_refused_not_allocated() {
    let mut bin = Vec::new();
    for p in support::UNIT_FLOOR.iter().chain(&support::UNIT_LAMP) {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    for i in [0u32, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let document = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "floor", "mesh": 0}, {"name": "lamp", "mesh": 1}],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "_HUGE": 3}, "indices": 2, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": 1}, "indices": 2, "material": 1}]}
        ],
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}},
            {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}, "emissiveFactor": [1.0, 1.0, 1.0]}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 1.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"},
            {"bufferView": 0, "componentType": 5126, "count": 17_179_869_184u64, "type": "MAT4"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24}
        ]
    });
    let input = support::write_gltf("lightmap_huge_accessor_input", "huge", document, &bin);
    let asset = radiosity::scene::GltfAsset::read(&input).unwrap();
    let mut session = Session::builder(Scene::load(&input).unwrap())
        .build()
        .unwrap();
    session.solve().unwrap();
    let glb = support::write_files("lightmap_huge_accessor", &[]).join("huge.glb");
    let e = session
        .save_lightmap_into_gltf(
            &glb,
            &asset,
            AtlasLayout::Shared(64),
            &LightmapOptions::default(),
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("accessor 3") && e.contains("past its buffer"),
        "{e}"
    );
    assert!(!glb.exists());
}
