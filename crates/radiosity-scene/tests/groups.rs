//! Light groups as the JSON scene names them: which emitters form which layer, in which order,
//! and what is refused.

use std::path::Path;

use radiosity_scene::{EMISSIVE_GROUP, Grouping, Scene};

/// A floor, a lamp panel of material `lamp` and a glowing strip of material `strip`, with
/// `lights` and `solver` as given.
fn scene(materials: &str, lights: &str, solver: &str) -> radiosity_scene::Result<Scene> {
    let json = format!(
        r#"{{
  "materials": {{"grey": {{"reflectance": [0.5, 0.5, 0.5]}}, {materials}}},
  "objects": [
    {{"name": "floor", "material": "grey", "polygons": [[[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]]}},
    {{"name": "panel", "material": "lamp", "polygons": [[[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]]]}},
    {{"name": "strip", "material": "strip", "polygons": [[[0, 0.5, 0], [1, 0.5, 0], [1, 0.6, 0], [0, 0.6, 0]]]}}
  ],
  "lights": [{lights}],
  "solver": {{{solver}}}
}}"#
    );
    Scene::from_json_str(&json, Path::new("groups.json"))
}

const LAMPS: &str = r#""lamp": {"emission": [1, 1, 1]}, "strip": {"emission": [2, 1, 0]}"#;
const TWO_LIGHTS: &str = r#"{"type": "point", "name": "bulb", "position": [0.5, 0.8, 0.5], "intensity": [1, 1, 1]},
    {"type": "directional", "name": "sun", "direction": [0, -1, 0], "irradiance": [1, 1, 1]}"#;

#[test]
fn by_default_each_light_is_a_group_and_the_emissive_surfaces_share_one() {
    let s = scene(LAMPS, TWO_LIGHTS, "").unwrap();
    assert_eq!(s.solver.groups, Grouping::Lights);
    assert_eq!(s.group_names(), ["bulb", "sun", EMISSIVE_GROUP]);
    assert_eq!(s.light_group(&s.lights[1]), "sun");
}

#[test]
fn named_groups_gather_emitters_in_order_of_first_appearance() {
    let materials = r#""lamp": {"emission": [1, 1, 1], "group": "ceiling"},
                       "strip": {"emission": [2, 1, 0], "group": "bulbs"}"#;
    let lights = r#"{"type": "point", "name": "a", "group": "bulbs", "position": [0.5, 0.8, 0.5], "intensity": [1, 1, 1]},
        {"type": "point", "name": "b", "position": [0.2, 0.8, 0.5], "intensity": [1, 1, 1]},
        {"type": "point", "name": "c", "group": "bulbs", "position": [0.8, 0.8, 0.5], "intensity": [1, 1, 1]}"#;
    let s = scene(materials, lights, "").unwrap();
    assert_eq!(s.group_names(), ["bulbs", "b", "ceiling"]);
}

#[test]
fn one_group_or_grouping_all_keeps_no_layers() {
    // One emissive material and no lights: one group, nothing to keep apart.
    let s = scene(
        r#""lamp": {"emission": [1, 1, 1]}, "strip": {"reflectance": [0.2, 0.2, 0.2]}"#,
        "",
        "",
    )
    .unwrap();
    assert!(s.group_names().is_empty());
    // Every emitter named into one group.
    let materials = r#""lamp": {"emission": [1, 1, 1], "group": "all of it"},
                       "strip": {"emission": [1, 1, 1], "group": "all of it"}"#;
    let lights = r#"{"type": "point", "name": "p", "group": "all of it", "position": [0.5, 0.8, 0.5], "intensity": [1, 1, 1]}"#;
    assert!(
        scene(materials, lights, "")
            .unwrap()
            .group_names()
            .is_empty()
    );
    let s = scene(LAMPS, TWO_LIGHTS, r#""groups": "all""#).unwrap();
    assert_eq!(s.solver.groups, Grouping::All);
    assert!(s.group_names().is_empty());
}

#[test]
fn a_material_nothing_uses_makes_no_group() {
    let materials = r#""lamp": {"emission": [1, 1, 1]}, "strip": {"emission": [1, 1, 1]},
                       "spare": {"emission": [5, 5, 5], "group": "never seen"}"#;
    let s = scene(materials, TWO_LIGHTS, "").unwrap();
    assert_eq!(s.group_names(), ["bulb", "sun", EMISSIVE_GROUP]);
}

#[test]
fn empty_group_names_and_unknown_groupings_are_refused_by_path() {
    let lights = r#"{"type": "point", "name": "p", "group": " ", "position": [0.5, 0.8, 0.5], "intensity": [1, 1, 1]}"#;
    let e = scene(LAMPS, lights, "").unwrap_err().to_string();
    assert!(
        e.contains("lights[0].group") && e.contains("must not be empty"),
        "{e}"
    );
    let materials =
        r#""lamp": {"emission": [1, 1, 1], "group": ""}, "strip": {"emission": [2, 1, 0]}"#;
    let e = scene(materials, "", "").unwrap_err().to_string();
    assert!(e.contains("lamp") && e.contains("group"), "{e}");
    let e = scene(LAMPS, TWO_LIGHTS, r#""groups": "each""#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("solver.groups") && e.contains("\"lights\", \"all\""),
        "{e}"
    );
}
