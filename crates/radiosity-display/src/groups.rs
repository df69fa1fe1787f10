//! Light groups carried as layers beside the total (issue 25): each group's radiosity is the
//! part of the solution its emitters lit, linear like the total, so that a bake can be relit
//! without solving again. This module holds the attribute keys and the per-group means and
//! books that the report and the files' extras share.

use glam::DVec3;
use serde_json::{Value, json};

/// The attribute key of each group, in order: the name upper-cased with every character
/// outside `[A-Z0-9_]` made `_`, and `_2`, `_3`, … appended (in group order) to a key taken
/// before. glb attributes are `_RADIANCE_<KEY>`, PLY properties `radiance_<key>_r` (lower case).
pub fn group_keys(names: &[String]) -> Vec<String> {
    let mut keys: Vec<String> = Vec::with_capacity(names.len());
    for name in names {
        let base: String = name
            .chars()
            .flat_map(char::to_uppercase)
            .map(|c| {
                if c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let mut key = base.clone();
        let mut n = 2;
        while keys.contains(&key) {
            key = format!("{base}_{n}");
            n += 1;
        }
        keys.push(key);
    }
    keys
}

/// One group's area-weighted means over one object, as the object's own.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupMean {
    /// The group's name.
    pub name: String,
    /// Area-weighted mean radiosity of the group's layer, W·m⁻².
    pub radiosity: DVec3,
    /// Area-weighted mean outgoing radiance L = B/π of the layer, W·sr⁻¹·m⁻².
    pub radiance: DVec3,
}

/// One group's energy books ([`radiosity_solve::Solver::group_energy`]), W per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupBooks {
    /// The group's name.
    pub name: String,
    /// Power its emitters emitted.
    pub emitted_power: [f64; 3],
    /// Power of its light that surfaces absorbed.
    pub absorbed_power: [f64; 3],
    /// Power of its light that left the scene.
    pub escaped_power: [f64; 3],
    /// Power of its light not yet shot.
    pub unshot_power: [f64; 3],
}

/// The document's `groups`: `[{"name", "key"}, …]` in layer order.
pub(crate) fn groups_json(names: &[String]) -> Value {
    Value::Array(
        names
            .iter()
            .zip(group_keys(names))
            .map(|(name, key)| json!({"name": name, "key": key}))
            .collect(),
    )
}

/// An object's `groups` in a report: `{"<name>": {"radiosity", "radiance"}, …}`.
pub(crate) fn means_json(groups: &[GroupMean]) -> Value {
    let mut map = serde_json::Map::new();
    for g in groups {
        map.insert(
            g.name.clone(),
            json!({"radiosity": g.radiosity.to_array(), "radiance": g.radiance.to_array()}),
        );
    }
    Value::Object(map)
}

/// The solver's `groups` in a report.
pub(crate) fn books_json(groups: &[GroupBooks]) -> Value {
    Value::Array(
        groups
            .iter()
            .map(|g| {
                json!({
                    "name": g.name,
                    "emitted_power": g.emitted_power,
                    "absorbed_power": g.absorbed_power,
                    "escaped_power": g.escaped_power,
                    "unshot_power": g.unshot_power,
                })
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_upper_case_identifiers_made_unique_in_order() {
        let names: Vec<String> = ["lamp", "Lamp", "desk lamp", "é-2", "LAMP"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            group_keys(&names),
            ["LAMP", "LAMP_2", "DESK_LAMP", "__2", "LAMP_3"]
        );
    }
}
