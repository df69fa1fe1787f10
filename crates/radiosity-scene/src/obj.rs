//! Wavefront OBJ/MTL loading through tobj, with a line-accurate pre-scan.
//!
//! tobj parses geometry and materials but reports errors without line numbers and forgets
//! which line each face came from, its group name and smoothing group. So a short pre-scan
//! walks the text first: it checks every `v`, `vt`, `vn` and `f` line (numbers, index ranges,
//! `w = 0`) and reports the first problem with its line; it records, per face, the line, the
//! `o`/`g` name, the `usemtl` name and the `s` group; and it hands tobj a cleaned copy (no BOM,
//! no `l`/`p` elements or faces of fewer than three vertices, no per-vertex colours, which tobj
//! rejects when only some vertices have them). tobj then keeps the faces in file order, so face
//! k of tobj's output is face k of the pre-scan.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, Vec3};

use crate::builder::{RawPolygon, SceneBuilder};
use crate::error::{Error, Result};
use crate::warning::Warning;
use crate::{Material, MaterialId, SourceLocation, Specular};

/// Reads a text file: refuses directories, devices, FIFOs and sockets (`/dev/zero` would fill
/// the memory, a FIFO block for ever), binary data and invalid UTF-8; drops a UTF-8 BOM.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    if path.is_dir() {
        return Err(Error::NotAFile {
            path: path.to_owned(),
        });
    }
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a device, FIFO or socket)",
        )));
    }
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    let line_of = |offset: usize| 1 + bytes[..offset].iter().filter(|&&b| b == b'\n').count();
    let not_text = |offset: usize| Error::NotText {
        at: SourceLocation::new(Arc::from(path), Some(line_of(offset) as u32)),
    };
    if let Some(nul) = bytes.iter().position(|&b| b == 0) {
        return Err(not_text(nul));
    }
    let text =
        String::from_utf8(bytes.clone()).map_err(|e| not_text(e.utf8_error().valid_up_to()))?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_owned(),
        None => text,
    })
}

/// What the pre-scan records about one face.
#[derive(Debug)]
struct FaceRecord {
    line: u32,
    object: u32,
    usemtl: Option<u32>,
    smoothing_group: u32,
    has_normals: bool,
}

/// The pre-scan's findings.
#[derive(Debug, Default)]
struct PreScan {
    cleaned: String,
    faces: Vec<FaceRecord>,
    object_names: Vec<String>,
    usemtl_names: Vec<String>,
    mtllib_lines: HashMap<String, u32>,
    n_ignored: usize,
    first_ignored: Option<u32>,
}

fn intern(names: &mut Vec<String>, name: &str) -> u32 {
    match names.iter().position(|n| n == name) {
        Some(i) => i as u32,
        None => {
            names.push(name.to_owned());
            (names.len() - 1) as u32
        }
    }
}

/// The text after a keyword, trimmed, keeping inner spaces (names may have them).
fn rest_of<'a>(line: &'a str, keyword: &str) -> &'a str {
    line[keyword.len()..].trim()
}

fn pre_scan(text: &str, file: &Arc<Path>, stem: &str) -> Result<PreScan> {
    let mut scan = PreScan {
        cleaned: String::with_capacity(text.len()),
        ..PreScan::default()
    };
    let (mut n_v, mut n_vt, mut n_vn) = (0usize, 0usize, 0usize);
    let mut object: Option<u32> = None;
    let mut n_unnamed = 0usize;
    let mut usemtl: Option<u32> = None;
    let mut smoothing_group = 0u32;
    for (i, raw_line) in text.split('\n').enumerate() {
        let line_no = (i + 1) as u32;
        let at = || SourceLocation::new(file.clone(), Some(line_no));
        let line = raw_line.trim_end_matches('\r').trim();
        let syntax = |message: String| Error::Syntax { at: at(), message };
        let keyword = line.split_whitespace().next().unwrap_or("");
        let mut keep = true;
        let mut rewritten: Option<String> = None;
        match keyword {
            "v" => {
                let nums = parse_floats(line, "v")
                    .map_err(|t| syntax(format!("vertex: '{t}' is not a number")))?;
                match nums.len() {
                    3 => {}
                    4 => {
                        if nums[3] == 0.0 {
                            return Err(syntax("vertex: w = 0 (cannot divide by zero)".into()));
                        }
                    }
                    // x y z r g b (vertex colours, a common extension): keep the position only.
                    6 | 7 => {
                        rewritten = Some(format!("v {} {} {}", nums[0], nums[1], nums[2]));
                    }
                    n => {
                        return Err(syntax(format!(
                            "vertex: expected x y z, optionally w or r g b, found {n} number(s)"
                        )));
                    }
                }
                n_v += 1;
            }
            "vt" => {
                let nums = parse_floats(line, "vt")
                    .map_err(|t| syntax(format!("texture coordinate: '{t}' is not a number")))?;
                if nums.is_empty() || nums.len() > 3 {
                    return Err(syntax(format!(
                        "texture coordinate: expected u [v [w]], found {} number(s)",
                        nums.len()
                    )));
                }
                if nums.len() == 1 {
                    // tobj wants two; a missing v is 0 by the format's definition.
                    rewritten = Some(format!("vt {} 0", nums[0]));
                }
                n_vt += 1;
            }
            "vn" => {
                let nums = parse_floats(line, "vn")
                    .map_err(|t| syntax(format!("normal: '{t}' is not a number")))?;
                if nums.len() != 3 {
                    return Err(syntax(format!(
                        "normal: expected 3 numbers, found {}",
                        nums.len()
                    )));
                }
                n_vn += 1;
            }
            "f" => {
                let mut n_corners = 0;
                let mut has_normals = true;
                for token in line.split_whitespace().skip(1) {
                    let mut parts = token.split('/');
                    let kinds: [(&'static str, usize); 3] = [
                        ("vertex", n_v),
                        ("texture coordinate", n_vt),
                        ("normal", n_vn),
                    ];
                    for (slot, (kind, count)) in kinds.into_iter().enumerate() {
                        match parts.next() {
                            Some("") if slot > 0 => {
                                if slot == 2 {
                                    has_normals = false;
                                }
                            }
                            Some(s) => {
                                let index: i64 = s.parse().map_err(|_| {
                                    syntax(format!("face: '{token}' is not a vertex reference (v, v/vt, v//vn or v/vt/vn)"))
                                })?;
                                let ok = if index > 0 {
                                    (index as u64) <= count as u64
                                } else {
                                    index < 0 && index.unsigned_abs() <= count as u64
                                };
                                if !ok {
                                    return Err(Error::IndexOutOfRange {
                                        at: at(),
                                        kind,
                                        index,
                                        count,
                                    });
                                }
                            }
                            None => {
                                if slot == 0 {
                                    return Err(syntax(format!(
                                        "face: empty vertex reference '{token}'"
                                    )));
                                }
                                if slot == 2 {
                                    has_normals = false;
                                }
                            }
                        }
                    }
                    if parts.next().is_some() {
                        return Err(syntax(format!(
                            "face: '{token}' has more than three '/'-separated parts"
                        )));
                    }
                    n_corners += 1;
                }
                if n_corners < 3 {
                    keep = false;
                    scan.n_ignored += 1;
                    scan.first_ignored.get_or_insert(line_no);
                } else {
                    let object = *object.get_or_insert_with(|| {
                        n_unnamed += 1;
                        intern(&mut scan.object_names, &format!("{stem}_{n_unnamed}"))
                    });
                    scan.faces.push(FaceRecord {
                        line: line_no,
                        object,
                        usemtl,
                        smoothing_group,
                        has_normals,
                    });
                }
            }
            "l" | "p" => {
                keep = false;
                scan.n_ignored += 1;
                scan.first_ignored.get_or_insert(line_no);
            }
            "o" | "g" => {
                let name = rest_of(line, keyword);
                object = if name.is_empty() {
                    None
                } else {
                    Some(intern(&mut scan.object_names, name))
                };
            }
            "s" => {
                let arg = rest_of(line, "s");
                smoothing_group = if arg == "off" {
                    0
                } else {
                    arg.parse().map_err(|_| {
                        syntax(format!("smoothing group '{arg}' is not 'off' or a number"))
                    })?
                };
            }
            "usemtl" => {
                let name = rest_of(line, "usemtl");
                if name.is_empty() {
                    return Err(syntax("usemtl without a material name".into()));
                }
                usemtl = Some(intern(&mut scan.usemtl_names, name));
                // tobj splits at the first space: a tab after the keyword would lose the name.
                rewritten = Some(format!("usemtl {name}"));
            }
            "mtllib" => {
                let name = rest_of(line, "mtllib");
                if name.is_empty() {
                    return Err(syntax("mtllib without a file name".into()));
                }
                scan.mtllib_lines.entry(name.to_owned()).or_insert(line_no);
                // tobj splits at the first space and trims: give it the name exactly once.
                rewritten = Some(format!("mtllib {name}"));
            }
            _ => {}
        }
        match (keep, rewritten) {
            (false, _) => {}
            (true, Some(r)) => scan.cleaned.push_str(&r),
            (true, None) => scan.cleaned.push_str(line),
        }
        scan.cleaned.push('\n');
    }
    Ok(scan)
}

/// The numbers after a keyword, or the first token that is not one.
fn parse_floats<'a>(line: &'a str, keyword: &str) -> std::result::Result<Vec<f32>, &'a str> {
    line[keyword.len()..]
        .split_whitespace()
        .map(|t| t.parse::<f32>().map_err(|_| t))
        .collect()
}

/// Loads an OBJ file into `builder`. Returns the material ids its MTL files created, by name.
pub(crate) fn load_obj(
    builder: &mut SceneBuilder,
    path: &Path,
    world_from_object: &Affine3A,
) -> Result<Vec<(String, MaterialId)>> {
    let text = read_text(path)?;
    let file: Arc<Path> = Arc::from(path);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "object".to_owned());
    let scan = pre_scan(&text, &file, &stem)?;
    if scan.n_ignored > 0 {
        builder.log.push(Warning::IgnoredLinesAndPoints {
            count: scan.n_ignored,
            first: SourceLocation::new(file.clone(), scan.first_ignored),
        });
    }

    let dir = path.parent().unwrap_or(Path::new("")).to_owned();
    let mtl_results: RefCell<Vec<MtlFile>> = RefCell::new(Vec::new());
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut scan.cleaned.as_bytes(), &options, |mtl: &Path| {
        let resolved = dir.join(mtl);
        let line = scan
            .mtllib_lines
            .get(mtl.to_string_lossy().as_ref())
            .copied();
        let (text, result) = match load_mtl(&resolved) {
            Ok((text, data)) => (text, Ok(data)),
            Err(e) => (String::new(), Err(e)),
        };
        let ok = result
            .as_ref()
            .map(|(mats, map)| (mats.clone(), map.clone()))
            .map_err(|_| tobj::LoadError::OpenFileFailed);
        mtl_results.borrow_mut().push(MtlFile {
            path: resolved,
            line,
            text,
            result,
        });
        ok
    });
    let (models, _) = loaded.map_err(|e| Error::Syntax {
        at: SourceLocation::new(file.clone(), None),
        message: format!("cannot parse OBJ: {e}"),
    })?;

    // Materials, in the order of the mtllib lines; a later definition of a name wins, as in tobj.
    let mut ids: Vec<(String, MaterialId)> = Vec::new();
    for mtl in mtl_results.into_inner() {
        let at = SourceLocation::new(file.clone(), mtl.line);
        match mtl.result {
            Ok((mats, _)) => {
                if is_outside(&mtl.path, &dir) {
                    builder.log.push(Warning::MtlOutsideSceneFolder {
                        path: mtl.path.clone(),
                        at: at.clone(),
                    });
                }
                let lines = newmtl_lines(&mtl.text);
                let mtl_file: Arc<Path> = Arc::from(mtl.path.as_path());
                let mtl_dir = mtl.path.parent().unwrap_or(Path::new(""));
                for m in &mats {
                    let line = lines.get(&m.name).copied();
                    let id = builder.add_material(convert_material(m, &mtl_file, line, mtl_dir));
                    ids.push((m.name.clone(), id));
                }
            }
            Err(MtlError::Syntax(err)) => return Err(err),
            Err(e @ MtlError::Unreadable(_)) => builder.log.push(Warning::MissingMtl {
                path: mtl.path,
                at,
                reason: e.to_string(),
            }),
        }
    }
    let by_name: HashMap<&str, MaterialId> = ids.iter().map(|(n, id)| (n.as_str(), *id)).collect();

    // Geometry, face by face in file order.
    let mut records = scan.faces.iter();
    let mut faces_in_object: HashMap<u32, usize> = HashMap::new();
    let mut corners: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let n_faces = if mesh.face_arities.is_empty() {
            mesh.indices.len() / 3
        } else {
            mesh.face_arities.len()
        };
        let mesh_has_normals = mesh.normal_indices.len() == mesh.indices.len();
        let mut start = 0usize;
        for f in 0..n_faces {
            let arity = if mesh.face_arities.is_empty() {
                3
            } else {
                mesh.face_arities[f] as usize
            };
            let Some(record) = records.next() else {
                return Err(mismatch(&file));
            };
            let at = SourceLocation::new(file.clone(), Some(record.line));
            let range = start..start + arity;
            start += arity;
            corners.clear();
            for &i in &mesh.indices[range.clone()] {
                let i = i as usize * 3;
                corners.push(Vec3::from_slice(&mesh.positions[i..i + 3]));
            }
            let use_normals = record.has_normals && mesh_has_normals;
            if use_normals {
                normals.clear();
                for &i in &mesh.normal_indices[range] {
                    let i = i as usize * 3;
                    normals.push(Vec3::from_slice(&mesh.normals[i..i + 3]));
                }
            }
            let material = match record.usemtl {
                Some(u) => {
                    let name = &scan.usemtl_names[u as usize];
                    match by_name.get(name.as_str()) {
                        Some(&id) => id,
                        None => {
                            builder.log.missing_material(name, &at);
                            builder.default_material(&at)
                        }
                    }
                }
                None => builder.default_material(&at),
            };
            let object = builder.object(&scan.object_names[record.object as usize]);
            let face = faces_in_object.entry(record.object).or_insert(0);
            let raw = RawPolygon {
                vertices: &corners,
                normals: use_normals.then_some(normals.as_slice()),
                material,
                smoothing_group: record.smoothing_group,
                source: at,
                face: *face,
            };
            *face += 1;
            builder.add_polygon(object, raw, world_from_object)?;
        }
    }
    if records.next().is_some() {
        return Err(mismatch(&file));
    }
    Ok(ids)
}

fn mismatch(file: &Arc<Path>) -> Error {
    Error::Syntax {
        at: SourceLocation::new(file.clone(), None),
        message: "faces could not be matched to their lines (please report this file)".into(),
    }
}

#[derive(Debug)]
struct MtlFile {
    path: PathBuf,
    line: Option<u32>,
    text: String,
    result: std::result::Result<MtlData, MtlError>,
}

#[derive(Debug)]
enum MtlError {
    /// Missing or unreadable: a warning, the faces get the default material.
    Unreadable(String),
    /// Readable but malformed: an error.
    Syntax(Error),
}

impl std::fmt::Display for MtlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MtlError::Unreadable(reason) => f.write_str(reason),
            MtlError::Syntax(e) => write!(f, "{e}"),
        }
    }
}

type MtlData = (
    Vec<tobj::Material>,
    std::collections::HashMap<String, usize>,
);

fn load_mtl(path: &Path) -> std::result::Result<(String, MtlData), MtlError> {
    let text = match read_text(path) {
        Ok(t) => t,
        Err(Error::Io { source, .. }) => return Err(MtlError::Unreadable(source.to_string())),
        Err(e @ (Error::NotAFile { .. } | Error::NotText { .. })) => {
            return Err(MtlError::Unreadable(e.to_string()));
        }
        Err(e) => return Err(MtlError::Syntax(e)),
    };
    let cleaned = clean_mtl(&text, path).map_err(MtlError::Syntax)?;
    let data = tobj::load_mtl_buf(&mut cleaned.as_bytes()).map_err(|e| {
        MtlError::Syntax(Error::Syntax {
            at: SourceLocation::new(Arc::from(path), None),
            message: format!("cannot parse MTL: {e}"),
        })
    })?;
    Ok((text, data))
}

/// Checks the colour lines of an MTL file with their line numbers and gives tobj a copy it
/// can parse: tobj panics on a colour with fewer than three numbers, and the format allows
/// `Kd r` to mean grey (`Kd r r r`).
fn clean_mtl(text: &str, path: &Path) -> Result<String> {
    let file: Arc<Path> = Arc::from(path);
    let mut cleaned = String::with_capacity(text.len());
    for (i, raw) in text.split('\n').enumerate() {
        let line = raw.trim_end_matches('\r').trim();
        let keyword = line.split_whitespace().next().unwrap_or("");
        if matches!(keyword, "Ka" | "Kd" | "Ks" | "Ke" | "Tf") {
            let syntax = |message: String| Error::Syntax {
                at: SourceLocation::new(file.clone(), Some(i as u32 + 1)),
                message,
            };
            let nums = parse_floats(line, keyword).map_err(|t| {
                syntax(format!(
                    "{keyword}: '{t}' is not a number (spectral and xyz colours are not supported)"
                ))
            })?;
            match nums[..] {
                [r] => cleaned.push_str(&format!("{keyword} {r} {r} {r}")),
                [r, g, b] => cleaned.push_str(&format!("{keyword} {r} {g} {b}")),
                _ => {
                    return Err(syntax(format!(
                        "{keyword}: expected r g b (or one grey value), found {} number(s)",
                        nums.len()
                    )));
                }
            }
        } else {
            cleaned.push_str(line);
        }
        cleaned.push('\n');
    }
    Ok(cleaned)
}

/// The line of each `newmtl`, by material name.
fn newmtl_lines(text: &str) -> HashMap<String, u32> {
    let mut lines = HashMap::new();
    for (i, line) in text.split('\n').enumerate() {
        let line = line.trim();
        if line.starts_with("newmtl") && line[6..].starts_with(char::is_whitespace) {
            lines
                .entry(line[6..].trim().to_owned())
                .or_insert(i as u32 + 1);
        }
    }
    lines
}

fn is_outside(path: &Path, dir: &Path) -> bool {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    match (path.canonicalize(), dir.canonicalize()) {
        (Ok(p), Ok(d)) => !p.starts_with(d),
        _ => false,
    }
}

fn convert_material(
    m: &tobj::Material,
    file: &Arc<Path>,
    line: Option<u32>,
    dir: &Path,
) -> Material {
    let rgb = |c: Option<[f32; 3]>, default: f32| c.map(Vec3::from).unwrap_or(Vec3::splat(default));
    let ks = rgb(m.specular, 0.0);
    Material {
        name: m.name.clone(),
        reflectance: rgb(m.diffuse, 0.5),
        emission: rgb(m.emissive, 0.0),
        specular: (ks.max_element() > 0.0).then(|| Specular {
            color: ks,
            exponent: m.shininess.unwrap_or(1.0),
        }),
        two_sided: false,
        texture: m.diffuse_texture.as_ref().map(|t| dir.join(t)),
        source: SourceLocation::new(file.clone(), line),
    }
}

#[cfg(test)]
mod tests {
    use crate::{Scene, Warning};

    /// Found while fuzzing: `mtllib /dev/zero` (or `"obj": "/dev/zero"`) read until the memory
    /// ran out, and a FIFO would block for ever. Both are refused before reading.
    #[cfg(unix)]
    #[test]
    fn devices_are_refused_before_reading() {
        let dir = std::env::temp_dir().join(format!("radiosity-devices-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("lamp.mtl"), "newmtl lamp\nKe 1 1 1\n").unwrap();
        let obj = dir.join("zero.obj");
        std::fs::write(
            &obj,
            "mtllib lamp.mtl\nmtllib /dev/zero\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )
        .unwrap();
        let scene = Scene::load(&obj).unwrap();
        assert!(
            scene
                .warnings
                .iter()
                .any(|w| matches!(w, Warning::MissingMtl { reason, .. }
                if reason.contains("not a regular file"))),
            "{:?}",
            scene.warnings
        );
        let json = r#"{"objects": [{"obj": "/dev/zero"}]}"#;
        let err = Scene::from_json_str(json, dir.join("zero.json")).unwrap_err();
        let message = err.to_string();
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            message.contains("/dev/zero") && message.contains("not a regular file"),
            "{message}"
        );
    }
}
