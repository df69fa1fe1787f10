//! Textured materials in OBJ/MTL and JSON scenes: `vt` read with v flipped to glTF's
//! convention, `map_Kd`/`map_Ke` and their options, JSON texture keys, decoding (8- and 16-bit,
//! each file once), and the one warning for files that cannot be read.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};
use radiosity_scene::{Scene, Warning, Wrap};

/// A fresh folder under the target directory with `files` written into it.
fn folder(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

/// A 2 × 2 8-bit PNG: top row red, green; bottom row blue, white (each reads exactly 0 or 1
/// once sRGB-decoded).
fn write_asymmetric_png(path: &Path) {
    let px = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    let data: Vec<u8> = px.iter().flatten().copied().collect();
    image::RgbImage::from_raw(2, 2, data)
        .unwrap()
        .save(path)
        .unwrap();
}

const MTL: &str = "\
newmtl plain
Kd 0.5 0.5 0.5
map_Kd asym.png
newmtl also_plain
Kd 0.6 0.6 0.6
map_Kd asym.png
newmtl options
Kd 0.5 0.5 0.5
map_Kd -clamp on -o 0.25 0.5 -s 2 3 1 asym.png # a comment
newmtl lamp
Ke 2 2 2
map_Ke asym.png
newmtl missing
Kd 0.4 0.4 0.4
map_Kd nowhere.png
newmtl missing_too
map_Kd nowhere.png
map_Ke broken.png
";

const OBJ: &str = "\
mtllib t.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
o a
usemtl plain
f 1/1 2/2 3/3 4/4
o b
usemtl also_plain
f 1 2 3
o c
usemtl options
f 1/1 3/3 4/4
o d
usemtl lamp
f 2 3 4
o e
usemtl missing
f 1/4 2/3 4/2
o f
usemtl missing_too
f 2 5 3
";

fn load(test: &str) -> (Scene, PathBuf) {
    let dir = folder(
        test,
        &[("t.mtl", MTL), ("t.obj", OBJ), ("broken.png", "not a png")],
    );
    write_asymmetric_png(&dir.join("asym.png"));
    let scene = Scene::load(dir.join("t.obj")).unwrap();
    (scene, dir)
}

fn material<'a>(s: &'a Scene, name: &str) -> &'a radiosity_scene::Material {
    s.materials.iter().find(|m| m.name == name).unwrap()
}

#[test]
fn obj_texture_coordinates_read_with_v_flipped() {
    let (s, _) = load("obj_vt");
    let a = &s.objects[0].polygons[0];
    let expected: Vec<Vec2> = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]
        .map(Vec2::from)
        .to_vec();
    assert_eq!(a.uvs.as_ref(), Some(&expected));
    // A face without vt has none.
    assert_eq!(s.objects[1].polygons[0].uvs, None);
    assert_eq!(s.objects[3].polygons[0].uvs, None);
    // The asymmetric texture read at the corner vertex (0, 0, 0), vt (0, 0): the image's
    // bottom-left texel, blue, as OBJ means it.
    let t = material(&s, "plain").reflectance_texture.as_ref().unwrap();
    let corner = a.uvs.as_ref().unwrap()[0];
    assert_eq!(t.sample(corner * 0.5 + Vec2::splat(0.25)), Vec3::Z);
    // And vt (1, 1) at (1, 1, 0) reads the top-right texel, green.
    let far = a.uvs.as_ref().unwrap()[2];
    assert_eq!(t.sample(far * 0.5 + Vec2::splat(0.25)), Vec3::Y);
}

#[test]
fn maps_are_decoded_once_and_read_with_their_options() {
    let (s, _) = load("map_options");
    let plain = material(&s, "plain").reflectance_texture.clone().unwrap();
    let also = material(&s, "also_plain")
        .reflectance_texture
        .clone()
        .unwrap();
    assert!(Arc::ptr_eq(&plain, &also), "one file, one decode");
    assert_eq!((plain.width, plain.height), (2, 2));
    assert_eq!(
        plain.texels,
        vec![Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE],
        "row 0 is the image's top"
    );
    assert_eq!((plain.wrap_u, plain.wrap_v), (Wrap::Repeat, Wrap::Repeat));
    let options = material(&s, "options").reflectance_texture.clone().unwrap();
    assert_eq!(
        (options.wrap_u, options.wrap_v),
        (Wrap::ClampToEdge, Wrap::ClampToEdge)
    );
    assert_eq!(options.scale, Vec2::new(2.0, 3.0));
    // OBJ's v' = 3 v + 0.5 with v up is glTF's v' = 3 v + (1 − 3 − 0.5) with v down.
    assert_eq!(options.offset, Vec2::new(0.25, -2.5));
    assert_eq!(options.texels, plain.texels);
    let lamp = material(&s, "lamp");
    assert!(lamp.reflectance_texture.is_none());
    assert!(Arc::ptr_eq(lamp.emission_texture.as_ref().unwrap(), &plain));
}

#[test]
fn unreadable_texture_files_are_one_warning_and_the_factor_alone() {
    let (s, dir) = load("missing_maps");
    let missing: Vec<&Warning> = s
        .warnings
        .iter()
        .filter(|w| matches!(w, Warning::MissingTextures { .. }))
        .collect();
    assert_eq!(missing.len(), 1, "{:?}", s.warnings);
    let Warning::MissingTextures { files, first } = missing[0] else {
        unreachable!()
    };
    let names: Vec<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    assert_eq!(names, [dir.join("nowhere.png"), dir.join("broken.png")]);
    assert_eq!(&*first.file, dir.join("t.mtl").as_path());
    let m = material(&s, "missing");
    assert!(m.reflectance_texture.is_none());
    assert_eq!(m.reflectance, Vec3::splat(0.4));
    let text = missing[0].to_string();
    assert!(
        text.contains("2 texture(s)") && text.contains("nowhere.png"),
        "{text}"
    );
}

#[test]
fn json_materials_name_reflectance_and_emission_textures() {
    let dir = folder(
        "json_textures",
        &[(
            "s.json",
            r#"{
                "materials": {
                    "wall": {"reflectance": [0.5, 0.5, 0.5], "texture": "asym.png"},
                    "lamp": {"emission": [1, 1, 1], "emission_texture": "asym.png"}
                },
                "objects": [
                    {"name": "wall", "material": "wall", "polygons": [[[0,0,0],[1,0,0],[1,1,0]]]},
                    {"name": "lamp", "material": "lamp", "polygons": [[[0,0,1],[0,1,1],[1,1,1]]]}
                ]
            }"#,
        )],
    );
    write_asymmetric_png(&dir.join("asym.png"));
    let s = Scene::load(dir.join("s.json")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let wall = material(&s, "wall").reflectance_texture.clone().unwrap();
    let lamp = material(&s, "lamp").emission_texture.clone().unwrap();
    assert!(Arc::ptr_eq(&wall, &lamp));
}

#[test]
fn sixteen_bit_images_decode_as_srgb_at_full_precision() {
    let dir = folder(
        "sixteen_bit",
        &[
            (
                "d.mtl",
                "newmtl deep\nKd 0.5 0.5 0.5\nKe 1 1 1\nmap_Kd deep.png\n",
            ),
            (
                "d.obj",
                "mtllib d.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl deep\nf 1 2 3\n",
            ),
        ],
    );
    let path = dir.join("deep.png");
    let data: Vec<u16> = vec![65535, 0, 0, 32768, 0, 0];
    image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(2, 1, data)
        .unwrap()
        .save(&path)
        .unwrap();
    let s = Scene::load(dir.join("d.obj")).unwrap();
    let t = s.materials[0].reflectance_texture.clone().unwrap();
    assert_eq!(t.texels[0], Vec3::new(1.0, 0.0, 0.0));
    // sRGB 32768/65535 = 0.500008 decodes to 0.2140482 (8 bits would give 128/255: 0.2158605).
    let mid = t.texels[1].x;
    assert!((mid - 0.214_048_2).abs() < 1e-6, "{mid}");
}

#[test]
fn mirroring_transforms_keep_each_vertex_its_texture_coordinates() {
    let dir = folder(
        "mirrored",
        &[
            ("t.mtl", MTL),
            ("t.obj", OBJ),
            (
                "m.json",
                r#"{"objects": [
                    {"obj": "t.obj"},
                    {"obj": "t.obj", "transform": {"scale": [-1, 1, 1], "translate": [5, 0, 0]}}
                ]}"#,
            ),
        ],
    );
    write_asymmetric_png(&dir.join("asym.png"));
    let s = Scene::load(dir.join("m.json")).unwrap();
    let original = &s.objects[0].polygons[0];
    let mirrored = s
        .polygons()
        .find(|p| p.vertices.iter().all(|v| v.x > 3.0) && p.vertices.len() == 4)
        .unwrap();
    let uv_of = |p: &radiosity_scene::Polygon, x: Vec3| {
        let k = p
            .vertices
            .iter()
            .position(|v| v.abs_diff_eq(x, 1e-6))
            .unwrap();
        p.uvs.as_ref().unwrap()[k]
    };
    for (k, v) in original.vertices.iter().enumerate() {
        let image = Vec3::new(5.0 - v.x, v.y, v.z);
        assert_eq!(uv_of(mirrored, image), original.uvs.as_ref().unwrap()[k]);
    }
}

#[test]
fn jpeg_is_srgb_and_exr_is_linear() {
    let dir = folder(
        "formats",
        &[
            (
                "f.mtl",
                "newmtl a\nKe 1 1 1\nmap_Kd grey.jpg\nnewmtl b\nKd 0.1 0.1 0.1\nmap_Kd bright.exr\n",
            ),
            (
                "f.obj",
                "mtllib f.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 2 4 3\n",
            ),
        ],
    );
    let grey = image::RgbImage::from_pixel(8, 8, image::Rgb([128, 128, 128]));
    grey.save(dir.join("grey.jpg")).unwrap();
    let bright = image::Rgb32FImage::from_pixel(2, 2, image::Rgb([2.5, 0.25, 0.0]));
    image::DynamicImage::from(bright)
        .save(dir.join("bright.exr"))
        .unwrap();
    let s = Scene::load(dir.join("f.obj")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let jpeg = s.materials[0].reflectance_texture.clone().unwrap();
    // sRGB 128/255 is 0.2158605 linear; JPEG's rounding moves a flat grey by a level at most.
    for t in &jpeg.texels {
        assert!((t.x - 0.215_860_5).abs() < 0.004, "{t}");
    }
    let exr = s.materials[1].reflectance_texture.clone().unwrap();
    assert_eq!(exr.texels, vec![Vec3::new(2.5, 0.25, 0.0); 4]);
}
