//! MTL material libraries: read with their line numbers, cleaned for tobj, and turned into
//! [`Material`]s in the scene being built.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::builder::SceneBuilder;
use crate::error::{Error, Result};
use crate::obj::{parse_floats, read_text};
use crate::texture::{Sampler, TextureCache};
use crate::warning::Warning;
use crate::{Material, MaterialId, SourceLocation, Specular, Wrap};

/// One `mtllib` as tobj asked for it: where it is, the line that named it, its text and what
/// reading it gave.
#[derive(Debug)]
pub(crate) struct MtlFile {
    pub(crate) path: PathBuf,
    pub(crate) line: Option<u32>,
    pub(crate) text: String,
    pub(crate) result: std::result::Result<MtlData, MtlError>,
}

/// Why an MTL file gave no materials.
#[derive(Debug)]
pub(crate) enum MtlError {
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

/// tobj's materials and their index by name.
pub(crate) type MtlData = (Vec<tobj::Material>, HashMap<String, usize>);

/// Reads and parses an MTL file; a missing or unreadable one is [`MtlError::Unreadable`].
pub(crate) fn load_mtl(path: &Path) -> std::result::Result<(String, MtlData), MtlError> {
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

/// Checks the lines of an MTL file with their line numbers and gives tobj a copy it can
/// parse, reading what published files contain as their tools mean it: trailing `#` comments
/// go; a colour with one number is grey (`Kd r` means `Kd r r r`; tobj panics on fewer than
/// three); a texture map's options (`-s 1 1 1`, `-clamp on`, …) go and its file name, spaces
/// and all, stays; `d`, `Tr`, `Ni` and `illum`, which nothing here reads, are checked and
/// dropped (tobj refuses `d -halo 0.5`).
fn clean_mtl(text: &str, path: &Path) -> Result<String> {
    let file: Arc<Path> = Arc::from(path);
    let mut cleaned = String::with_capacity(text.len());
    for (i, raw) in text.split('\n').enumerate() {
        let line = strip_comment(raw.trim_end_matches('\r')).trim();
        let keyword = line.split_whitespace().next().unwrap_or("");
        let syntax = |message: String| Error::Syntax {
            at: SourceLocation::new(file.clone(), Some(i as u32 + 1)),
            message,
        };
        match keyword {
            "Ka" | "Kd" | "Ks" | "Ke" | "Tf" => {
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
            }
            "d" | "Tr" | "Ni" | "illum" => {
                let mut words = line[keyword.len()..].split_whitespace();
                let value = match words.next() {
                    Some("-halo") if keyword == "d" => words.next(),
                    v => v,
                };
                let number = value.filter(|v| {
                    if keyword == "illum" {
                        v.parse::<u32>().is_ok()
                    } else {
                        v.parse::<f32>().is_ok_and(f32::is_finite)
                    }
                });
                if number.is_none() {
                    let what = if keyword == "illum" {
                        "an illumination model number"
                    } else {
                        "a number"
                    };
                    return Err(syntax(format!(
                        "{keyword}: expected {what}, found '{}'",
                        value.unwrap_or("")
                    )));
                }
            }
            _ if TEXTURE_KEYWORDS.contains(&keyword) => {
                let name = texture_file_name(&line[keyword.len()..]);
                if name.is_empty() {
                    return Err(syntax(format!("{keyword}: no file name after its options")));
                }
                cleaned.push_str(&format!("{keyword} {name}"));
            }
            _ => cleaned.push_str(line),
        }
        cleaned.push('\n');
    }
    Ok(cleaned)
}

/// The MTL statements that name a texture map (with options before the file name).
const TEXTURE_KEYWORDS: [&str; 13] = [
    "map_Ka", "map_Kd", "map_Ks", "map_Ke", "map_Ns", "map_ns", "map_NS", "map_d", "map_Bump",
    "map_bump", "bump", "disp", "decal",
];

/// `line` without a trailing comment: from a `#` that starts a word (one inside a word, as in
/// `tile#2.png`, is part of it).
pub(crate) fn strip_comment(line: &str) -> &str {
    let bytes = line.as_bytes();
    for (k, &b) in bytes.iter().enumerate() {
        if b == b'#' && (k == 0 || bytes[k - 1].is_ascii_whitespace()) {
            return &line[..k];
        }
    }
    line
}

/// The file name of a texture statement's arguments: what follows its options (the MTL
/// format's `-blendu on`, `-bm 0.5`, `-o u [v [w]]`, …), spaces kept.
fn texture_file_name(args: &str) -> &str {
    parse_map(args).1
}

/// A texture statement's options as read here (`-clamp on`, `-o u [v]`, `-s u [v]`; the
/// others are skipped) and its file name, spaces kept. The format's offset and scale apply in
/// OBJ's coordinates, `uv · s + o` with v up; they are turned into glTF's (v down).
fn parse_map(args: &str) -> (Sampler, &str) {
    let mut rest = args.trim_start();
    let mut clamp = false;
    let (mut offset, mut scale) = (Vec2::ZERO, Vec2::ONE);
    loop {
        let (word, after) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
        // How many arguments the option takes: a fixed count, or up to three numbers.
        let (fixed, numbers) = match word {
            "-blendu" | "-blendv" | "-cc" | "-clamp" | "-bm" | "-boost" | "-texres"
            | "-imfchan" | "-type" => (1, 0),
            "-mm" => (2, 0),
            "-o" | "-s" | "-t" => (0, 3),
            _ => break,
        };
        rest = after.trim_start();
        if word == "-clamp" {
            clamp = rest.split_whitespace().next() == Some("on");
        }
        for _ in 0..fixed {
            rest = rest
                .split_once(char::is_whitespace)
                .map_or("", |(_, after)| after.trim_start());
        }
        let mut values = Vec::new();
        for _ in 0..numbers {
            let (value, after) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
            match value.parse::<f32>() {
                Ok(x) if x.is_finite() => values.push(x),
                _ => break,
            }
            rest = after.trim_start();
        }
        match (word, &values[..]) {
            ("-o", &[u]) => offset = Vec2::new(u, 0.0),
            ("-o", &[u, v, ..]) => offset = Vec2::new(u, v),
            ("-s", &[u]) => scale = Vec2::new(u, 1.0),
            ("-s", &[u, v, ..]) => scale = Vec2::new(u, v),
            _ => {}
        }
    }
    let sampler = Sampler {
        wrap: if clamp {
            Wrap::ClampToEdge
        } else {
            Wrap::Repeat
        },
        // v_gltf' = 1 − v_obj' = 1 − ((1 − v_gltf)·s + o) = v_gltf·s + (1 − s − o).
        offset: Vec2::new(offset.x, 1.0 - scale.y - offset.y),
        scale,
    };
    (sampler, rest.trim_end())
}

/// A material's `map_Kd` and `map_Ke`: each file as written and how it is read.
#[derive(Debug, Default)]
struct Maps {
    reflectance: Option<(String, Sampler)>,
    emission: Option<(String, Sampler)>,
}

/// The `map_Kd` and `map_Ke` statements of each material, by name; a later one wins.
fn texture_maps(text: &str) -> HashMap<String, Maps> {
    let mut maps: HashMap<String, Maps> = HashMap::new();
    let mut current: Option<String> = None;
    for raw in text.split('\n') {
        let line = strip_comment(raw.trim_end_matches('\r')).trim();
        let keyword = line.split_whitespace().next().unwrap_or("");
        let args = &line[keyword.len()..];
        match (keyword, &current) {
            ("newmtl", _) => current = Some(args.trim().to_owned()),
            ("map_Kd" | "map_Ke", Some(name)) => {
                let (sampler, file) = parse_map(args);
                let entry = maps.entry(name.clone()).or_default();
                let slot = if keyword == "map_Kd" {
                    &mut entry.reflectance
                } else {
                    &mut entry.emission
                };
                *slot = Some((file.to_owned(), sampler));
            }
            _ => {}
        }
    }
    maps
}

/// The line of each `newmtl`, by material name.
fn newmtl_lines(text: &str) -> HashMap<String, u32> {
    let mut lines = HashMap::new();
    for (i, line) in text.split('\n').enumerate() {
        let line = strip_comment(line).trim();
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
    maps: Option<&Maps>,
    textures: &mut TextureCache,
) -> Material {
    let at = SourceLocation::new(file.clone(), line);
    let mut texture = |map: Option<&(String, Sampler)>| {
        map.and_then(|(name, sampler)| textures.load(&dir.join(name), *sampler, &at))
    };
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
        reflectance_texture: texture(maps.and_then(|x| x.reflectance.as_ref())),
        emission_texture: texture(maps.and_then(|x| x.emission.as_ref())),
        group: None,
        source: at.clone(),
    }
}

/// Reads each channel of exactly 1 (as exporters write white, or a `Kd 1 1 1` under a
/// `map_Kd`) as [`MAX_REFLECTANCE`](crate::MAX_REFLECTANCE), as glTF's default factor is read;
/// whether any was.
fn read_reflectance_of_one(reflectance: &mut Vec3) -> bool {
    let ones = reflectance.cmpeq(Vec3::ONE);
    *reflectance = Vec3::select(ones, Vec3::splat(crate::MAX_REFLECTANCE), *reflectance);
    ones.any()
}

/// Adds the materials of every MTL file, in the order of the `mtllib` lines; a later
/// definition of a name wins, as in tobj. Returns their ids by name.
pub(crate) fn add_materials(
    builder: &mut SceneBuilder,
    mtl_files: Vec<MtlFile>,
    file: &Arc<Path>,
    dir: &Path,
) -> Result<Vec<(String, MaterialId)>> {
    let mut ids: Vec<(String, MaterialId)> = Vec::new();
    for mtl in mtl_files {
        let at = SourceLocation::new(file.clone(), mtl.line);
        match mtl.result {
            Ok((mats, _)) => {
                if is_outside(&mtl.path, dir) {
                    builder.log.push(Warning::MtlOutsideSceneFolder {
                        path: mtl.path.clone(),
                        at: at.clone(),
                    });
                }
                let lines = newmtl_lines(&mtl.text);
                let maps = texture_maps(&mtl.text);
                let mtl_file: Arc<Path> = Arc::from(mtl.path.as_path());
                let mtl_dir = mtl.path.parent().unwrap_or(Path::new(""));
                let mut of_one: Vec<String> = Vec::new();
                let mut first_of_one: Option<SourceLocation> = None;
                for m in &mats {
                    let line = lines.get(&m.name).copied();
                    let mut material = convert_material(
                        m,
                        &mtl_file,
                        line,
                        mtl_dir,
                        maps.get(&m.name),
                        &mut builder.textures,
                    );
                    if read_reflectance_of_one(&mut material.reflectance) {
                        of_one.push(material.name.clone());
                        first_of_one.get_or_insert_with(|| material.source.clone());
                    }
                    let id = builder.material(material);
                    ids.push((m.name.clone(), id));
                }
                if let Some(first) = first_of_one {
                    builder.log.push(Warning::MtlReflectanceOfOne {
                        materials: of_one,
                        first,
                    });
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
    Ok(ids)
}
