//! Relighting a bake without solving again: radiosity is linear in the emitters, so a bake
//! that keeps one layer per light group (`_RADIANCE_<KEY>` in a `.glb`, `radiance_<key>_*` in
//! a `.ply`) is recombined as Σ sᵍ·layerᵍ with any per-group scales sᵍ, in time proportional
//! to its vertices. The layers are stored scaled, so the output can be relit again.

use std::io::Write;
use std::path::Path;

use glam::Vec3;
use serde_json::{Value, json};

use crate::atomic::write_atomically;
use crate::bake::Exposure;
use crate::error::{Error, Result};

/// Per-group scales: a name → an RGB factor (0 switches the group off). Groups not named keep
/// scale 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scales {
    scales: Vec<(String, [f32; 3])>,
}

impl Scales {
    /// No scales: every group as baked.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets `group`'s scale (replacing an earlier one); refused when a factor is negative or
    /// not finite, naming `origin` (where the value came from).
    pub fn set(&mut self, group: &str, scale: [f32; 3], origin: &str) -> Result<()> {
        if let Some(bad) = scale.iter().find(|s| !s.is_finite() || **s < 0.0) {
            return Err(Error::BadScale {
                origin: origin.to_owned(),
                value: format!("{group}={bad}"),
                reason: "a scale is a finite number ≥ 0",
            });
        }
        match self.scales.iter_mut().find(|(g, _)| g == group) {
            Some((_, s)) => *s = scale,
            None => self.scales.push((group.to_owned(), scale)),
        }
        Ok(())
    }

    /// Sets a scale from `GROUP=S` or `GROUP=R,G,B` (the CLI's `--set`).
    pub fn set_from_str(&mut self, setting: &str) -> Result<()> {
        let bad = |reason| Error::BadScale {
            origin: "--set".to_owned(),
            value: setting.to_owned(),
            reason,
        };
        let (group, value) = setting
            .rsplit_once('=')
            .filter(|(g, _)| !g.is_empty())
            .ok_or_else(|| bad("expected GROUP=S or GROUP=R,G,B"))?;
        let factors: Vec<f32> = value
            .split(',')
            .map(|v| v.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("a scale is a number, or three separated by commas"))?;
        let scale = match factors[..] {
            [s] => [s; 3],
            [r, g, b] => [r, g, b],
            _ => return Err(bad("a scale is a number, or three separated by commas")),
        };
        self.set(group, scale, "--set")
    }

    /// Adds the scales of a JSON object `{"group": S, "other": [R, G, B]}` read from `path`.
    pub fn add_json_file(&mut self, path: &Path) -> Result<()> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_owned(),
            source,
        })?;
        self.add_json(&text, &path.display().to_string())
    }

    /// Adds the scales of the JSON object `text`, naming `origin` in errors.
    pub fn add_json(&mut self, text: &str, origin: &str) -> Result<()> {
        let bad = |value: String, reason| Error::BadScale {
            origin: origin.to_owned(),
            value,
            reason,
        };
        let value: Value = serde_json::from_str(text)
            .map_err(|e| bad(e.to_string(), "not JSON (expected {\"group\": scale, ...})"))?;
        let Value::Object(map) = value else {
            return Err(bad(
                value.to_string(),
                "expected an object of group → scale",
            ));
        };
        for (group, v) in map {
            let number = |v: &Value| v.as_f64().map(|x| x as f32);
            let scale = match &v {
                Value::Array(list) if list.len() == 3 => {
                    match [&list[0], &list[1], &list[2]].map(number) {
                        [Some(r), Some(g), Some(b)] => Some([r, g, b]),
                        _ => None,
                    }
                }
                _ => number(&v).map(|s| [s; 3]),
            };
            let scale = scale.ok_or_else(|| {
                bad(
                    format!("{group}: {v}"),
                    "a scale is a number or an array of three",
                )
            })?;
            self.set(&group, scale, origin)?;
        }
        Ok(())
    }

    /// `group`'s scale (1 unless set).
    pub fn get(&self, group: &str) -> [f32; 3] {
        self.scales
            .iter()
            .find(|(g, _)| g == group)
            .map_or([1.0; 3], |(_, s)| *s)
    }

    /// The scales set, in the order they were first set.
    pub fn iter(&self) -> impl Iterator<Item = (&str, [f32; 3])> {
        self.scales.iter().map(|(g, s)| (g.as_str(), *s))
    }
}

/// How to relight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RelightOptions {
    /// From radiance to display colour: `None` keeps the bake's own `exposure_scale` (so a
    /// light scaled by 2 looks twice as bright); [`Exposure::Auto`] puts the brightest
    /// channel of the relit radiance at 1 over the vertices the bake showed unclipped (which
    /// leaves out emitters in a bake of automatic exposure).
    pub exposure: Option<Exposure>,
}

/// What a relight found and made.
#[derive(Clone, Debug, PartialEq)]
pub struct RelightReport {
    /// The bake's light groups, in layer order.
    pub groups: Vec<String>,
    /// The scale applied to each group, in layer order.
    pub scales: Vec<[f32; 3]>,
    /// Vertices relit (over every primitive with layers).
    pub vertices: usize,
    /// The output's exposure scale (display colour = radiance × it, clamped to [0, 1]).
    pub exposure_scale: f32,
    /// The bake's per-object means (`bake --report`'s `objects`) with each object's
    /// `radiosity` and `radiance` = Σ sᵍ·groupᵍ and its `groups` scaled.
    pub objects: Vec<Value>,
}

impl RelightReport {
    /// `{"objects": [...], "relight": {"groups", "scales", "exposure_scale", "vertices"}}`.
    pub fn to_json(&self) -> Value {
        json!({
            "objects": self.objects,
            "relight": {
                "groups": self.groups,
                "scales": scales_json(&self.groups, &self.scales),
                "exposure_scale": self.exposure_scale,
                "vertices": self.vertices,
            }
        })
    }

    /// Writes [`RelightReport::to_json`] as pretty JSON to `path`, whole or not at all.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let mut bytes = serde_json::to_vec_pretty(&self.to_json()).expect("JSON serialises");
        bytes.push(b'\n');
        write_atomically(path.as_ref(), |w| w.write_all(&bytes))
    }
}

/// `{"group": [r, g, b], ...}`.
pub(crate) fn scales_json(groups: &[String], scales: &[[f32; 3]]) -> Value {
    Value::Object(
        groups
            .iter()
            .zip(scales)
            .map(|(g, s)| (g.clone(), json!(s)))
            .collect(),
    )
}

/// Relights `input`, a `.glb` or `.ply` written by `bake` with light groups, into `output`
/// (the same format): `_RADIANCE` = Σ sᵍ·layerᵍ, each layer scaled in place, display colours
/// remade with the exposure of `options`; everything else is copied. With every scale 1 the
/// radiance and layers are kept as they are. `output` is written whole or not at all (it may
/// be `input`).
pub fn relight(
    input: &Path,
    output: &Path,
    scales: &Scales,
    options: &RelightOptions,
) -> Result<RelightReport> {
    let bytes = std::fs::read(input).map_err(|source| Error::Read {
        path: input.to_owned(),
        source,
    })?;
    let is_glb = bytes.starts_with(b"glTF");
    let is_ply = bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n");
    let expected = if is_glb { "glb" } else { "ply" };
    if (is_glb || is_ply)
        && output
            .extension()
            .is_none_or(|e| !e.eq_ignore_ascii_case(expected))
    {
        return Err(Error::Mismatch(format!(
            "{}: a relit .{expected} is written as .{expected} (the input {} is one)",
            output.display(),
            input.display()
        )));
    }
    if is_glb {
        crate::relight_glb::relight_glb(input, output, bytes, scales, options)
    } else if is_ply {
        crate::relight_ply::relight_ply(input, output, &bytes, scales, options)
    } else {
        Err(not_ours(input, "neither a .glb nor a .ply file"))
    }
}

/// "`path`: not a bake with light groups (`reason`)".
pub(crate) fn not_ours(path: &Path, reason: impl Into<String>) -> Error {
    Error::NotABake {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

/// The layers of a bake: group names and keys from `{"groups": [{"name", "key"}...]}`, and
/// the scale of each, checked against the groups (an unknown name is refused listing them).
pub(crate) struct Layers {
    pub(crate) names: Vec<String>,
    pub(crate) keys: Vec<String>,
    pub(crate) scales: Vec<Vec3>,
}

impl Layers {
    pub(crate) fn new(path: &Path, radiosity: &Value, scales: &Scales) -> Result<Layers> {
        let groups = radiosity
            .get("groups")
            .and_then(Value::as_array)
            .filter(|g| !g.is_empty())
            .ok_or_else(|| Error::NoLayers {
                path: path.to_owned(),
            })?;
        let mut names = Vec::new();
        let mut keys = Vec::new();
        for g in groups {
            match (g["name"].as_str(), g["key"].as_str()) {
                (Some(n), Some(k)) if !k.is_empty() => {
                    names.push(n.to_owned());
                    keys.push(k.to_owned());
                }
                _ => return Err(not_ours(path, format!("a group without name or key: {g}"))),
            }
        }
        if let Some((unknown, _)) = scales.iter().find(|(g, _)| !names.iter().any(|n| n == g)) {
            return Err(Error::UnknownGroup {
                path: path.to_owned(),
                group: unknown.to_owned(),
                known: names.clone(),
            });
        }
        let scales = names
            .iter()
            .map(|n| Vec3::from_array(scales.get(n)))
            .collect();
        Ok(Layers {
            names,
            keys,
            scales,
        })
    }

    /// Whether every scale is 1 (the radiance and layers are then kept as they are).
    pub(crate) fn identity(&self) -> bool {
        self.scales.iter().all(|s| *s == Vec3::ONE)
    }

    /// Σ sᵍ·layerᵍ at one vertex, with `layer(g)` group g's unscaled value.
    pub(crate) fn combine(&self, layer: impl Fn(usize) -> Vec3) -> Vec3 {
        (0..self.scales.len()).fold(Vec3::ZERO, |sum, g| sum + self.scales[g] * layer(g))
    }

    /// The document's `extras.radiosity` relit: `exposure_scale`, `objects` (means = Σ of the
    /// scaled groups), and `relight.scales`, the product of every relight's scales so far.
    pub(crate) fn relit_extras(&self, radiosity: &mut Value, exposure_scale: f32) {
        radiosity["exposure_scale"] = json!(exposure_scale);
        if let Some(objects) = radiosity.get_mut("objects") {
            *objects = Value::Array(self.relit_objects(objects));
        }
        let previous = radiosity["relight"]["scales"].clone();
        let cumulative: Vec<[f32; 3]> = self
            .names
            .iter()
            .zip(&self.scales)
            .map(|(n, s)| {
                let before = previous[n.as_str()]
                    .as_array()
                    .filter(|a| a.len() == 3)
                    .map_or(Vec3::ONE, |a| {
                        Vec3::from_array([0, 1, 2].map(|c| a[c].as_f64().unwrap_or(1.0) as f32))
                    });
                (before * *s).to_array()
            })
            .collect();
        radiosity["relight"] = json!({"scales": scales_json(&self.names, &cumulative)});
    }

    /// The objects' means relit: each group's `radiosity` and `radiance` scaled, the object's
    /// own the sum over its groups (kept when every scale is 1).
    pub(crate) fn relit_objects(&self, objects: &Value) -> Vec<Value> {
        let mut objects = objects.as_array().cloned().unwrap_or_default();
        if self.identity() {
            return objects;
        }
        for object in &mut objects {
            let Some(groups) = object.get_mut("groups").and_then(Value::as_object_mut) else {
                continue;
            };
            let mut sums = [[0.0f64; 3]; 2];
            for (name, means) in groups.iter_mut() {
                let Some(g) = self.names.iter().position(|n| n == name) else {
                    continue;
                };
                let s = self.scales[g].as_dvec3().to_array();
                for (k, quantity) in ["radiosity", "radiance"].into_iter().enumerate() {
                    let Some(v) = means.get(quantity).and_then(Value::as_array) else {
                        continue;
                    };
                    let v: Vec<f64> = (0..3)
                        .map(|c| v.get(c).and_then(Value::as_f64).unwrap_or(0.0) * s[c])
                        .collect();
                    for c in 0..3 {
                        sums[k][c] += v[c];
                    }
                    means[quantity] = json!(v);
                }
            }
            object["radiosity"] = json!(sums[0]);
            object["radiance"] = json!(sums[1]);
        }
        objects
    }
}

/// The exposure scale of a relight: the bake's own (`baked`), 2^EV, or for
/// [`Exposure::Auto`] `1 / brightest`, the brightest channel of the relit radiance over the
/// vertices the bake showed unclipped (1 when none is lit).
pub(crate) fn exposure_scale(options: &RelightOptions, baked: f32, brightest: f32) -> f32 {
    match options.exposure {
        None => baked,
        Some(Exposure::Ev(ev)) => ev.exp2(),
        Some(Exposure::Auto) if brightest > 0.0 && brightest.is_finite() => 1.0 / brightest,
        Some(Exposure::Auto) => 1.0,
    }
}

/// Whether a vertex of baked radiance `radiance` was shown unclipped at exposure `baked`.
pub(crate) fn unclipped(radiance: Vec3, baked: f32) -> bool {
    (radiance * baked).max_element() <= 1.0
}

/// Display colour: clamp(value × exposure, 0, 1), as the bake writes it.
pub(crate) fn colour(value: Vec3, exposure: f32) -> Vec3 {
    (value * exposure).clamp(Vec3::ZERO, Vec3::ONE)
}
