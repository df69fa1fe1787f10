//! Fuzz target: any UTF-8 text as a JSON scene, with an optional OBJ (after a `%%OBJ%%` line)
//! written beside it as `scene.obj` and an optional MTL (after a `%%MTL%%` line) as
//! `scene.mtl`, must load or fail with an error, never panic; what loads keeps the scene
//! invariants.
#![no_main]

use libfuzzer_sys::fuzz_target;
use radiosity_fuzz::{MTL_SEPARATOR, OBJ_SEPARATOR, check_scene, put, scratch, split_once};
use radiosity_scene::Scene;

fuzz_target!(|data: &[u8]| {
    let dir = scratch("json_loader");
    let (json, rest) = split_once(data, OBJ_SEPARATOR);
    let (obj, mtl) = match rest {
        Some(rest) => {
            let (obj, mtl) = split_once(rest, MTL_SEPARATOR);
            (Some(obj), mtl)
        }
        None => (None, None),
    };
    let Ok(text) = std::str::from_utf8(json) else {
        return;
    };
    put(&dir.join("scene.obj"), obj);
    put(&dir.join("scene.mtl"), mtl);
    if let Ok(scene) = Scene::from_json_str(text, dir.join("scene.json")) {
        check_scene(&scene);
    }
});
