//! The textured box (`tests/data/textured_box`: a closed unit box whose floor, back and right
//! walls read a checker texture through `map_Kd`, repeating and clamped) against Mitsuba 3's
//! path tracer (`tests/data/reference/textured_box`, made by `tools/reference/reference.py`,
//! which reads the same OBJ/MTL, texture coordinates and PNG with its own parser and
//! Mitsuba's own image decoder and `bitmap` texture). Per-object means, the untextured walls'
//! colour bleeding among them, within the issue's 2%; fixed points (chosen by the reference
//! away from checker edges, smooth in every channel) within 5%. The render is not compared:
//! Gouraud shading of element values blurs the checker's edges, which Mitsuba's image keeps.

mod support;

use glam::DVec3;
use radiosity::scene::{FormFactorMethod, Scene};
use support::reference as refs;

const SCENE: &str = "tests/data/textured_box/textured_box.json";

/// The issue's tolerances: 2% per object, 5% at points.
const OBJECTS: f64 = 0.02;
const POINTS: f64 = 0.05;

/// At 20,000 elements (19,140 leaves; about 2 s in release): objects within 0.98% (the
/// untextured ceiling, lit only by reflection), points median 0.75%, worst 3.1%. At the
/// default 7,450 leaves one ceiling point near a corner reads 5.3% low: the mesh, not the
/// textures, whose surfaces stay within 0.2%.
#[test]
fn textured_box_matches_path_tracer() {
    let reference = refs::reference("textured_box");
    let scene = refs::scene(SCENE, FormFactorMethod::Hemicube, Some(20_000));
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let what = format!("hemicube with {} leaves", solver.leaves().len());

    let rows = refs::compare_objects(&scene, &solver, &reference);
    let table = refs::describe(&rows);
    eprintln!("{what}:\n{table}");
    for (name, _, _, err, se) in &rows {
        assert!(
            OBJECTS >= 3.0 * se.max_element(),
            "{what}: tolerance below 3 standard errors for {name}"
        );
        assert!(
            err.abs().max_element() <= OBJECTS,
            "{what}: {name} off by more than {}%:\n{table}",
            OBJECTS * 100.0
        );
    }

    let points = refs::compare_points(&scene, &solver, &reference);
    let mut errors: Vec<f64> = points
        .iter()
        .map(|(_, _, err)| err.abs().max_element())
        .collect();
    errors.sort_by(f64::total_cmp);
    eprintln!(
        "{what}: {} points, median {:.2}%, worst {:.2}%",
        errors.len(),
        errors[errors.len() / 2] * 100.0,
        errors[errors.len() - 1] * 100.0
    );
    for ((r, ours, err), p) in points.iter().zip(&reference.points) {
        assert!(
            err.abs().max_element() <= POINTS,
            "{what}: point on {} at {} has L = {ours:.4} against {r:.4}",
            p.object,
            p.position
        );
    }
}

/// The same box with its textures' factors alone (each texture dropped) reads very different
/// colours from Mitsuba's: the comparison above sees the textures, not just the factors.
#[test]
fn the_reference_tells_textured_from_flat() {
    let reference = refs::reference("textured_box");
    let mut scene = refs::scene(SCENE, FormFactorMethod::Hemicube, Some(2000));
    for m in &mut scene.materials {
        m.reflectance_texture = None;
    }
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let rows = refs::compare_objects(&scene, &solver, &reference);
    let floor = rows.iter().find(|r| r.0 == "floor").unwrap();
    assert!(
        floor.3.abs().max_element() > 0.5,
        "the flat floor should be far off: {}",
        refs::describe(&rows)
    );
}

/// An emission texture on the lamp (a JSON override): the solver's emitted power is π·Le·A
/// summed over the elements, each Le the factor times the texture's mean over the element,
/// and the books balance.
#[test]
fn emission_textures_feed_the_energy_books() {
    let path = support::repo().join(SCENE);
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            r#"{"obj": "textured_box.obj"}"#,
            r#"{"obj": "textured_box.obj", "materials": {"light": {"emission_texture": "checker.png"}}}"#,
        );
    let scene = Scene::from_json_str(&text, &path).unwrap();
    let light = scene.materials.iter().find(|m| m.name == "light").unwrap();
    assert!(light.emission_texture.is_some());
    let mut solver = refs::solver(&scene);
    let mesh = solver.mesh();
    let mut emitted = DVec3::ZERO;
    for &e in mesh.leaves() {
        let le = mesh.element_emission()[e.index()].as_dvec3();
        emitted += std::f64::consts::PI * le * f64::from(mesh.element_areas()[e.index()]);
    }
    let books = solver.energy().emitted;
    assert!((books - emitted).abs().max_element() <= 1e-9 * emitted.max_element());
    // The lamp's uvs cover the image once: its power is π·Ke·A times the texels' mean (the
    // mean of a repeating bilinear texture over one period).
    let texture = light.emission_texture.as_ref().unwrap();
    let mean: DVec3 =
        texture.texels.iter().map(|t| t.as_dvec3()).sum::<DVec3>() / texture.texels.len() as f64;
    let expected = std::f64::consts::PI * 12.0 * 0.09 * mean;
    let error = (emitted / expected - DVec3::ONE).abs().max_element();
    assert!(error < 2e-3, "{emitted} vs {expected}");
    for _ in 0..20 {
        solver.step().unwrap();
    }
    assert!(solver.energy().imbalance() < 1e-9);
}
