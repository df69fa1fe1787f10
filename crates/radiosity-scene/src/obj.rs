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
use std::path::Path;
use std::sync::Arc;

use glam::{Affine3A, Vec2, Vec3};

use crate::builder::{RawPolygon, SceneBuilder};
use crate::error::{Error, Result};
use crate::mtl::{self, MtlFile, strip_comment};
use crate::warning::Warning;
use crate::{MaterialId, SourceLocation};

/// Reads a file's bytes: refuses directories, devices, FIFOs and sockets (`/dev/zero` would
/// fill the memory, a FIFO block for ever).
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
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
    std::fs::read(path).map_err(io)
}

/// Reads a text file: refuses what [`read_bytes`] refuses, binary data and invalid UTF-8;
/// drops a UTF-8 BOM.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path)?;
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
    /// Whether every corner has a texture coordinate (`v/vt` or `v/vt/vn`).
    has_uvs: bool,
}

/// The pre-scan's findings.
#[derive(Debug, Default)]
struct PreScan {
    cleaned: String,
    faces: Vec<FaceRecord>,
    object_names: Vec<String>,
    usemtl_names: Vec<String>,
    mtllib_lines: HashMap<String, u32>,
    /// What the `mtllib` lines' names were read as, where that differs.
    warnings: Vec<Warning>,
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

/// What the cleaned copy for tobj gets of a line.
enum Cleaned {
    /// The line as it is (trimmed).
    Same,
    /// A rewritten line tobj can parse.
    Rewritten(String),
    /// Nothing (an empty line keeps the numbering).
    Dropped,
}

/// The pre-scan's running state: the counts so far and the current group, material and
/// smoothing group.
struct Scanner<'a> {
    file: &'a Arc<Path>,
    stem: &'a str,
    scan: PreScan,
    n_v: usize,
    n_vt: usize,
    n_vn: usize,
    object: Option<u32>,
    n_unnamed: usize,
    usemtl: Option<u32>,
    smoothing_group: u32,
}

fn pre_scan(text: &str, file: &Arc<Path>, stem: &str) -> Result<PreScan> {
    let mut scanner = Scanner {
        file,
        stem,
        scan: PreScan {
            cleaned: String::with_capacity(text.len()),
            ..PreScan::default()
        },
        n_v: 0,
        n_vt: 0,
        n_vn: 0,
        object: None,
        n_unnamed: 0,
        usemtl: None,
        smoothing_group: 0,
    };
    for (i, raw_line) in text.split('\n').enumerate() {
        let line = strip_comment(raw_line.trim_end_matches('\r')).trim();
        match scanner.line(line, (i + 1) as u32)? {
            Cleaned::Dropped => {}
            Cleaned::Rewritten(r) => scanner.scan.cleaned.push_str(&r),
            Cleaned::Same => scanner.scan.cleaned.push_str(line),
        }
        scanner.scan.cleaned.push('\n');
    }
    Ok(scanner.scan)
}

impl Scanner<'_> {
    fn at(&self, line_no: u32) -> SourceLocation {
        SourceLocation::new(self.file.clone(), Some(line_no))
    }

    fn syntax(&self, line_no: u32, message: String) -> Error {
        Error::Syntax {
            at: self.at(line_no),
            message,
        }
    }

    /// Checks and records one trimmed line.
    fn line(&mut self, line: &str, line_no: u32) -> Result<Cleaned> {
        let keyword = line.split_whitespace().next().unwrap_or("");
        match keyword {
            "v" => self.vertex(line, line_no),
            "vt" => self.texture_coordinate(line, line_no),
            "vn" => self.normal(line, line_no),
            "f" => self.face(line, line_no),
            "l" | "p" => Ok(self.ignore(line_no)),
            "o" | "g" => {
                let name = rest_of(line, keyword);
                self.object = if name.is_empty() {
                    None
                } else {
                    Some(intern(&mut self.scan.object_names, name))
                };
                Ok(Cleaned::Same)
            }
            "s" => {
                let arg = rest_of(line, "s");
                self.smoothing_group = if arg == "off" {
                    0
                } else {
                    arg.parse().map_err(|_| {
                        self.syntax(
                            line_no,
                            format!("smoothing group '{arg}' is not 'off' or a number"),
                        )
                    })?
                };
                Ok(Cleaned::Same)
            }
            "usemtl" => {
                let name = rest_of(line, "usemtl");
                if name.is_empty() {
                    return Err(self.syntax(line_no, "usemtl without a material name".into()));
                }
                self.usemtl = Some(intern(&mut self.scan.usemtl_names, name));
                // tobj splits at the first space: a tab after the keyword would lose the name.
                Ok(Cleaned::Rewritten(format!("usemtl {name}")))
            }
            "mtllib" => {
                let name = rest_of(line, "mtllib");
                if name.is_empty() {
                    return Err(self.syntax(line_no, "mtllib without a file name".into()));
                }
                // tobj takes one file per line, named exactly once after one space.
                let names = self.mtl_names(name, line_no);
                for name in &names {
                    self.scan
                        .mtllib_lines
                        .entry(name.clone())
                        .or_insert(line_no);
                }
                let lines: Vec<String> = names.iter().map(|n| format!("mtllib {n}")).collect();
                Ok(Cleaned::Rewritten(lines.join("\n")))
            }
            _ => Ok(Cleaned::Same),
        }
    }

    /// The MTL files an `mtllib` line's `names` mean, relative to the OBJ's folder: the whole
    /// text if such a file exists (names may hold spaces), else each word (the format lists
    /// several); a name that does not exist, when a file of its last component sits beside
    /// the OBJ (exporters write absolute paths and other machines' folders), is read from
    /// there with a warning. Names that exist nowhere stay as they are (a warning later).
    fn mtl_names(&mut self, names: &str, line_no: u32) -> Vec<String> {
        let dir = self.file.parent().unwrap_or(Path::new(""));
        let beside = |name: &str| {
            let last = name.rsplit(['/', '\\']).next().unwrap_or(name);
            (!last.is_empty() && last != name && dir.join(last).is_file()).then(|| last.to_owned())
        };
        let found = |name: &str| dir.join(name).is_file() || beside(name).is_some();
        let words: Vec<&str> = names.split_whitespace().collect();
        let names = if found(names) || words.len() < 2 || !words.iter().all(|w| found(w)) {
            vec![names]
        } else {
            words
        };
        names
            .into_iter()
            .map(|name| {
                if dir.join(name).is_file() {
                    return name.to_owned();
                }
                match beside(name) {
                    Some(last) => {
                        self.scan.warnings.push(Warning::MtlFoundBeside {
                            named: name.to_owned(),
                            path: dir.join(&last),
                            at: self.at(line_no),
                        });
                        last
                    }
                    None => name.to_owned(),
                }
            })
            .collect()
    }

    /// `v x y z [w]`, or `v x y z r g b` (vertex colours, a common extension).
    fn vertex(&mut self, line: &str, line_no: u32) -> Result<Cleaned> {
        let nums = parse_floats(line, "v")
            .map_err(|t| self.syntax(line_no, format!("vertex: '{t}' is not a number")))?;
        let cleaned = match nums.len() {
            3 => Cleaned::Same,
            4 if nums[3] == 0.0 => {
                return Err(self.syntax(line_no, "vertex: w = 0 (cannot divide by zero)".into()));
            }
            4 => Cleaned::Same,
            // Keep the position only: tobj rejects colours on only some vertices.
            6 | 7 => Cleaned::Rewritten(format!("v {} {} {}", nums[0], nums[1], nums[2])),
            n => {
                return Err(self.syntax(
                    line_no,
                    format!("vertex: expected x y z, optionally w or r g b, found {n} number(s)"),
                ));
            }
        };
        self.n_v += 1;
        Ok(cleaned)
    }

    /// `vt u [v [w]]`.
    fn texture_coordinate(&mut self, line: &str, line_no: u32) -> Result<Cleaned> {
        let nums = parse_floats(line, "vt").map_err(|t| {
            self.syntax(
                line_no,
                format!("texture coordinate: '{t}' is not a number"),
            )
        })?;
        if nums.is_empty() || nums.len() > 3 {
            return Err(self.syntax(
                line_no,
                format!(
                    "texture coordinate: expected u [v [w]], found {} number(s)",
                    nums.len()
                ),
            ));
        }
        self.n_vt += 1;
        Ok(if nums.len() == 1 {
            // tobj wants two; a missing v is 0 by the format's definition.
            Cleaned::Rewritten(format!("vt {} 0", nums[0]))
        } else {
            Cleaned::Same
        })
    }

    /// `vn x y z`.
    fn normal(&mut self, line: &str, line_no: u32) -> Result<Cleaned> {
        let nums = parse_floats(line, "vn")
            .map_err(|t| self.syntax(line_no, format!("normal: '{t}' is not a number")))?;
        if nums.len() != 3 {
            return Err(self.syntax(
                line_no,
                format!("normal: expected 3 numbers, found {}", nums.len()),
            ));
        }
        self.n_vn += 1;
        Ok(Cleaned::Same)
    }

    /// `f v v v ...`: every corner in range; recorded if it has three corners or more.
    fn face(&mut self, line: &str, line_no: u32) -> Result<Cleaned> {
        let mut n_corners = 0;
        let (mut has_uvs, mut has_normals) = (true, true);
        for token in line.split_whitespace().skip(1) {
            let (uv, normal) = self.corner(token, line_no)?;
            has_uvs &= uv;
            has_normals &= normal;
            n_corners += 1;
        }
        if n_corners < 3 {
            return Ok(self.ignore(line_no));
        }
        let object = match self.object {
            Some(object) => object,
            None => {
                self.n_unnamed += 1;
                let name = format!("{}_{}", self.stem, self.n_unnamed);
                let object = intern(&mut self.scan.object_names, &name);
                self.object = Some(object);
                object
            }
        };
        self.scan.faces.push(FaceRecord {
            line: line_no,
            object,
            usemtl: self.usemtl,
            smoothing_group: self.smoothing_group,
            has_normals,
            has_uvs,
        });
        Ok(Cleaned::Same)
    }

    /// One `v`, `v/vt`, `v//vn` or `v/vt/vn` corner: whether it has a texture coordinate and
    /// whether it has a normal.
    fn corner(&self, token: &str, line_no: u32) -> Result<(bool, bool)> {
        let mut parts = token.split('/');
        let (mut has_uv, mut has_normal) = (true, true);
        let kinds: [(&'static str, usize); 3] = [
            ("vertex", self.n_v),
            ("texture coordinate", self.n_vt),
            ("normal", self.n_vn),
        ];
        for (slot, (kind, count)) in kinds.into_iter().enumerate() {
            match parts.next() {
                Some("") if slot > 0 => {
                    if slot == 1 {
                        has_uv = false;
                    } else {
                        has_normal = false;
                    }
                }
                Some(s) => {
                    let index: i64 = s.parse().map_err(|_| {
                        self.syntax(
                            line_no,
                            format!("face: '{token}' is not a vertex reference (v, v/vt, v//vn or v/vt/vn)"),
                        )
                    })?;
                    let ok = if index > 0 {
                        (index as u64) <= count as u64
                    } else {
                        index < 0 && index.unsigned_abs() <= count as u64
                    };
                    if !ok {
                        return Err(Error::IndexOutOfRange {
                            at: self.at(line_no),
                            kind,
                            index,
                            count,
                        });
                    }
                }
                None => {
                    if slot == 0 {
                        return Err(
                            self.syntax(line_no, format!("face: empty vertex reference '{token}'"))
                        );
                    }
                    if slot == 1 {
                        has_uv = false;
                    } else {
                        has_normal = false;
                    }
                }
            }
        }
        if parts.next().is_some() {
            return Err(self.syntax(
                line_no,
                format!("face: '{token}' has more than three '/'-separated parts"),
            ));
        }
        Ok((has_uv, has_normal))
    }

    /// A line, point or face of fewer than three corners: counted, and left out for tobj.
    fn ignore(&mut self, line_no: u32) -> Cleaned {
        self.scan.n_ignored += 1;
        self.scan.first_ignored.get_or_insert(line_no);
        Cleaned::Dropped
    }
}

/// The numbers after a keyword, or the first token that is not one.
pub(crate) fn parse_floats<'a>(
    line: &'a str,
    keyword: &str,
) -> std::result::Result<Vec<f32>, &'a str> {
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
    let mut scan = pre_scan(&text, &file, &stem)?;
    for w in scan.warnings.drain(..) {
        builder.log.push(w);
    }
    if scan.n_ignored > 0 {
        builder.log.push(Warning::IgnoredLinesAndPoints {
            count: scan.n_ignored,
            first: SourceLocation::new(file.clone(), scan.first_ignored),
        });
    }
    let dir = path.parent().unwrap_or(Path::new("")).to_owned();
    let (models, mtl_files) = parse(&scan, &file, &dir)?;
    let ids = mtl::add_materials(builder, mtl_files, &file, &dir)?;
    add_faces(builder, &models, &scan, &ids, &file, world_from_object)?;
    Ok(ids)
}

/// tobj's parse of the cleaned text, and the MTL files it asked for, in order.
fn parse(scan: &PreScan, file: &Arc<Path>, dir: &Path) -> Result<(Vec<tobj::Model>, Vec<MtlFile>)> {
    let mtl_files: RefCell<Vec<MtlFile>> = RefCell::new(Vec::new());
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
        let (text, result) = match mtl::load_mtl(&resolved) {
            Ok((text, data)) => (text, Ok(data)),
            Err(e) => (String::new(), Err(e)),
        };
        let ok = result
            .as_ref()
            .map(|(mats, map)| (mats.clone(), map.clone()))
            .map_err(|_| tobj::LoadError::OpenFileFailed);
        mtl_files.borrow_mut().push(MtlFile {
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
    Ok((models, mtl_files.into_inner()))
}

/// Adds tobj's faces in file order, each with the line, group, material and smoothing group
/// the pre-scan recorded for it.
fn add_faces(
    builder: &mut SceneBuilder,
    models: &[tobj::Model],
    scan: &PreScan,
    ids: &[(String, MaterialId)],
    file: &Arc<Path>,
    world_from_object: &Affine3A,
) -> Result<()> {
    let by_name: HashMap<&str, MaterialId> = ids.iter().map(|(n, id)| (n.as_str(), *id)).collect();
    let mut records = scan.faces.iter();
    let mut faces_in_object: HashMap<u32, usize> = HashMap::new();
    let mut corners: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut uvs: Vec<Vec2> = Vec::new();
    for model in models {
        let mesh = &model.mesh;
        let n_faces = if mesh.face_arities.is_empty() {
            mesh.indices.len() / 3
        } else {
            mesh.face_arities.len()
        };
        let mesh_has_normals = mesh.normal_indices.len() == mesh.indices.len();
        let mesh_has_uvs = mesh.texcoord_indices.len() == mesh.indices.len();
        let mut start = 0usize;
        for f in 0..n_faces {
            let arity = if mesh.face_arities.is_empty() {
                3
            } else {
                mesh.face_arities[f] as usize
            };
            let Some(record) = records.next() else {
                return Err(mismatch(file));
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
            let use_uvs = record.has_uvs && mesh_has_uvs;
            if use_uvs {
                uvs.clear();
                for &i in &mesh.texcoord_indices[range.clone()] {
                    let i = i as usize * 2;
                    // OBJ's v runs up from the image's bottom row, glTF's down from its top.
                    uvs.push(Vec2::new(mesh.texcoords[i], 1.0 - mesh.texcoords[i + 1]));
                }
            }
            if use_normals {
                normals.clear();
                for &i in &mesh.normal_indices[range] {
                    let i = i as usize * 3;
                    normals.push(Vec3::from_slice(&mesh.normals[i..i + 3]));
                }
            }
            let material = face_material(builder, record, scan, &by_name, &at);
            let object = builder.object(&scan.object_names[record.object as usize]);
            let face = faces_in_object.entry(record.object).or_insert(0);
            let raw = RawPolygon {
                vertices: &corners,
                normals: use_normals.then_some(normals.as_slice()),
                uvs: use_uvs.then_some(uvs.as_slice()),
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
        return Err(mismatch(file));
    }
    Ok(())
}

/// The face's `usemtl` material, or the default grey (with a warning if the name is unknown).
fn face_material(
    builder: &mut SceneBuilder,
    record: &FaceRecord,
    scan: &PreScan,
    by_name: &HashMap<&str, MaterialId>,
    at: &SourceLocation,
) -> MaterialId {
    let Some(u) = record.usemtl else {
        return builder.default_material(at);
    };
    let name = &scan.usemtl_names[u as usize];
    match by_name.get(name.as_str()) {
        Some(&id) => id,
        None => {
            builder.log.missing_material(name, at);
            builder.default_material(at)
        }
    }
}

fn mismatch(file: &Arc<Path>) -> Error {
    Error::Syntax {
        at: SourceLocation::new(file.clone(), None),
        message: "faces could not be matched to their lines (please report this file)".into(),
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
