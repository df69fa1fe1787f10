//! Fuzz target: any bytes as an OBJ file (and, after a `%%MTL%%` line, the MTL file
//! `scene.mtl` beside it) must load or fail with an error, never panic; what loads keeps the
//! scene invariants.
#![no_main]

use libfuzzer_sys::fuzz_target;
use radiosity_fuzz::{MTL_SEPARATOR, check_scene, put, scratch, split_once};
use radiosity_scene::Scene;

fuzz_target!(|data: &[u8]| {
    let dir = scratch("obj_loader");
    let (obj, mtl) = split_once(data, MTL_SEPARATOR);
    let path = dir.join("scene.obj");
    put(&path, Some(obj));
    put(&dir.join("scene.mtl"), mtl);
    if let Ok(scene) = Scene::load(&path) {
        check_scene(&scene);
    }
});
