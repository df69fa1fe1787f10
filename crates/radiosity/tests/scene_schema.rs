//! The JSON Schema agrees with the loader: shipped scenes validate, a scene that uses every
//! key both loads and validates, and what the loader refuses as an unknown key the schema
//! refuses too.

mod support;

use radiosity::scene::{JSON_SCHEMA, Scene};
use serde_json::Value;
use support::{LIT_GLTF, LIT_MTL, lit_square_obj, write_files};

/// A validator for the part of JSON Schema 2020-12 the scene schema uses: `type`, `properties`,
/// `additionalProperties`, `required`, `items`, `minItems`, `maxItems`, `minimum`, `maximum`,
/// `exclusiveMinimum`, `exclusiveMaximum`, `enum`, `const`, `oneOf`, `$ref` to `#/$defs/…`.
/// [`check_keywords`] refuses a schema with any other keyword first.
fn validate(root: &Value, schema: &Value, value: &Value, path: &str) -> Result<(), String> {
    let fail = |why: &str| Err(format!("{path}: {why}"));
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("local $ref");
        return validate(root, &root["$defs"][name], value, path);
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        let n = options
            .iter()
            .filter(|s| validate(root, s, value, path).is_ok())
            .count();
        if n != 1 {
            return fail(&format!("matches {n} of the oneOf alternatives"));
        }
    }
    if let Some(c) = schema.get("const")
        && c != value
    {
        return fail(&format!("must be {c}"));
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array)
        && !e.contains(value)
    {
        return fail("not one of the allowed values");
    }
    if let Some(t) = schema.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "string" => value.is_string(),
            "number" => value.is_number(),
            "integer" => value.is_u64() || value.is_i64(),
            "boolean" => value.is_boolean(),
            other => panic!("type {other} not handled"),
        };
        if !ok {
            return fail(&format!("is not of type {t}"));
        }
    }
    if let Some(x) = value.as_f64() {
        let bound = |k: &str| schema.get(k).and_then(Value::as_f64);
        if bound("minimum").is_some_and(|m| x < m)
            || bound("maximum").is_some_and(|m| x > m)
            || bound("exclusiveMinimum").is_some_and(|m| x <= m)
            || bound("exclusiveMaximum").is_some_and(|m| x >= m)
        {
            return fail(&format!("{x} is out of range"));
        }
    }
    if let Some(items) = value.as_array() {
        let count = |k: &str| schema.get(k).and_then(Value::as_u64);
        if count("minItems").is_some_and(|m| (items.len() as u64) < m)
            || count("maxItems").is_some_and(|m| (items.len() as u64) > m)
        {
            return fail(&format!("has {} items", items.len()));
        }
        if let Some(s) = schema.get("items") {
            for (i, item) in items.iter().enumerate() {
                validate(root, s, item, &format!("{path}[{i}]"))?;
            }
        }
    }
    if let Some(map) = value.as_object() {
        for key in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            if !map.contains_key(key.as_str().unwrap()) {
                return fail(&format!("lacks required {key}"));
            }
        }
        let props = schema.get("properties").and_then(Value::as_object);
        for (k, v) in map {
            match props.and_then(|p| p.get(k)) {
                Some(s) => validate(root, s, v, &format!("{path}.{k}"))?,
                None => match schema.get("additionalProperties") {
                    Some(Value::Bool(false)) => return fail(&format!("unknown key {k}")),
                    Some(s @ Value::Object(_)) => validate(root, s, v, &format!("{path}.{k}"))?,
                    _ => {}
                },
            }
        }
    }
    Ok(())
}

/// The keywords [`validate`] implements, and the annotations it may ignore. Any other keyword
/// is refused, so that a typo in the schema ("minimun") cannot pass for a constraint.
const KEYWORDS: [&str; 24] = [
    "type",
    "properties",
    "additionalProperties",
    "required",
    "items",
    "minItems",
    "maxItems",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "exclusiveMaximum",
    "enum",
    "const",
    "oneOf",
    "$ref",
    "$defs",
    "$schema",
    "$id",
    "$comment",
    "title",
    "description",
    "default",
    "examples",
    "deprecated",
];

/// Refuses a keyword [`validate`] does not know anywhere in `schema`, its subschemas included
/// (those under `properties`, `$defs`, `items`, `additionalProperties` and `oneOf`).
fn check_keywords(schema: &Value, path: &str) -> Result<(), String> {
    let Some(map) = schema.as_object() else {
        return match schema {
            Value::Bool(_) => Ok(()),
            _ => Err(format!("{path}: a schema must be an object or a boolean")),
        };
    };
    for (key, value) in map {
        if !KEYWORDS.contains(&key.as_str()) {
            return Err(format!("{path}: unknown keyword \"{key}\""));
        }
        match key.as_str() {
            "properties" | "$defs" => {
                for (name, sub) in value.as_object().into_iter().flatten() {
                    check_keywords(sub, &format!("{path}/{key}/{name}"))?;
                }
            }
            "items" | "additionalProperties" => check_keywords(value, &format!("{path}/{key}"))?,
            "oneOf" => {
                for (i, sub) in value.as_array().into_iter().flatten().enumerate() {
                    check_keywords(sub, &format!("{path}/{key}/{i}"))?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn schema() -> Value {
    serde_json::from_str(JSON_SCHEMA).expect("the schema is JSON")
}

fn check(value: &Value) -> Result<(), String> {
    let s = schema();
    check_keywords(&s, "#")?;
    validate(&s, &s, value, "scene")
}

/// Uses every key the format has.
const EVERY_KEY: &str = r#"{
    "$schema": "scene.schema.json",
    "materials": {"m": {"reflectance": [0.5, 0.5, 0.5], "emission": [1, 1, 1], "two_sided": true,
                        "specular": [0.2, 0.2, 0.2], "shininess": 10, "texture": "wood.png",
                        "emission_texture": "glow.png", "group": "panels"}},
    "objects": [
        {"obj": "lit.obj", "transform": {"translate": [1, 0, 0], "rotate_deg": [0, 10, 0], "scale": [1, 2, 1]},
         "materials": {"lamp": {"emission": [2, 2, 2]}}},
        {"name": "tri", "material": "m", "transform": {"scale": 2}, "polygons": [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]},
        {"gltf": "lit.gltf", "transform": {"translate": [0, 0, 1]}, "materials": {"lamp": {"emission": [2, 2, 2]}}}
    ],
    "lights": [
        {"type": "point", "name": "p", "group": "panels", "position": [0, 0, 1], "intensity": [1, 1, 1]},
        {"type": "spot", "name": "s", "group": "spots", "position": [0, 0, 1], "direction": [0, 0, -1], "inner_angle_deg": 10, "outer_angle_deg": 20, "intensity": [1, 1, 1]},
        {"type": "directional", "name": "d", "group": "day", "direction": [0, -1, 0], "irradiance": [1, 1, 1]},
        {"type": "sky", "name": "k", "group": "day", "radiance": [1, 1, 1], "distribution": "cie-overcast"}
    ],
    "camera": {"position": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 40, "width": 64, "height": 48},
    "mesh": {"patch_size": 0.5, "element_size": 0.1, "elements": 1000, "smooth_angle_deg": 30,
             "orientation": "auto"},
    "solver": {"form_factors": "raycast", "quality": "draft", "stop": 0.01, "max_shots": 10, "time_limit_s": 5, "seed": 1, "overshoot": false, "refine_threshold": 0.5, "refine_passes": 3, "groups": "lights"}
}"#;

#[test]
fn shipped_scenes_validate_against_the_schema() {
    for name in ["cornell_box.json", "furnace.json", "lamp_room.json"] {
        let text = std::fs::read_to_string(support::scene_path(name)).unwrap();
        check(&serde_json::from_str(&text).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn a_scene_with_every_key_loads_and_validates() {
    check(&serde_json::from_str(EVERY_KEY).unwrap()).unwrap();
    let dir = write_files(
        "every_key",
        &[
            ("scene.json", EVERY_KEY.as_bytes()),
            ("lit.obj", lit_square_obj("").as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
            ("lit.gltf", LIT_GLTF.as_bytes()),
        ],
    );
    Scene::load(dir.join("scene.json")).unwrap();
}

#[test]
fn keys_the_loader_refuses_the_schema_refuses() {
    let every: Value = serde_json::from_str(EVERY_KEY).unwrap();
    // Add an unknown key at every object level in turn.
    let pointers = [
        "",
        "/materials/m",
        "/objects/0",
        "/objects/0/transform",
        "/objects/0/materials/lamp",
        "/objects/1",
        "/objects/2",
        "/objects/2/transform",
        "/objects/2/materials/lamp",
        "/lights/0",
        "/lights/1",
        "/lights/2",
        "/lights/3",
        "/camera",
        "/mesh",
        "/solver",
    ];
    for pointer in pointers {
        let mut v = every.clone();
        v.pointer_mut(pointer)
            .unwrap()
            .as_object_mut()
            .unwrap()
            .insert("bogus".into(), Value::from(1));
        assert!(check(&v).is_err(), "schema accepts bogus at {pointer:?}");
        let dir = write_files(
            "bogus_key",
            &[
                ("scene.json", v.to_string().as_bytes()),
                ("lit.obj", lit_square_obj("").as_bytes()),
                ("lit.mtl", LIT_MTL.as_bytes()),
                ("lit.gltf", LIT_GLTF.as_bytes()),
            ],
        );
        let e = Scene::load(dir.join("scene.json")).unwrap_err();
        assert!(
            e.to_string().contains("unknown field `bogus`"),
            "{pointer}: {e}"
        );
    }
}

#[test]
fn the_validator_itself_rejects_bad_values() {
    let mut v: Value = serde_json::from_str(EVERY_KEY).unwrap();
    *v.pointer_mut("/materials/m/reflectance/0").unwrap() = Value::from(1.0);
    assert!(check(&v).is_err());
    let mut v: Value = serde_json::from_str(EVERY_KEY).unwrap();
    *v.pointer_mut("/lights/0/type").unwrap() = Value::from("laser");
    assert!(check(&v).is_err());
    let mut v: Value = serde_json::from_str(EVERY_KEY).unwrap();
    v.as_object_mut().unwrap().remove("objects");
    assert!(check(&v).is_err());
}

#[test]
fn the_schema_uses_only_keywords_the_validator_knows() {
    check_keywords(&schema(), "#").unwrap();
}

#[test]
fn a_schema_with_an_unknown_keyword_is_refused() {
    // A typo for "minimum" deep in a definition, and an unknown keyword at the top.
    let mut s = schema();
    let defs = s["$defs"].as_object_mut().unwrap();
    let (name, def) = defs.iter_mut().next().unwrap();
    let name = name.clone();
    def.as_object_mut()
        .unwrap()
        .insert("minimun".into(), Value::from(0));
    let e = check_keywords(&s, "#").unwrap_err();
    assert_eq!(e, format!("#/$defs/{name}: unknown keyword \"minimun\""));

    let mut s = schema();
    s.as_object_mut()
        .unwrap()
        .insert("patternProperties".into(), Value::from(1));
    assert!(check_keywords(&s, "#").is_err());
}
