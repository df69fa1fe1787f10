//! `radiosity info`: a scene described in plain text.

use std::fmt::Write as _;

use std::process::ExitCode;

use radiosity::scene::{self, LightKind, Orientation, PointSource, Scene};
use radiosity::solve::OrientationReport;

use crate::{Failure, bad_input};

fn rgb(v: scene::Rgb) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}

/// `radiosity info`: the scene after the orientation pass (`orientation`, else the scene's
/// mode), described, then what the pass turned.
pub fn run(mut scene: Scene, orientation: Option<Orientation>) -> Result<ExitCode, Failure> {
    if let Some(mode) = orientation {
        scene.mesh.orientation = mode;
    }
    let report = radiosity::solve::orient(&mut scene).map_err(bad_input)?;
    print!("{}", describe(&scene));
    print!("{}", describe_orientation(&report));
    Ok(ExitCode::SUCCESS)
}

/// What the orientation pass did: pieces, the faces and pieces turned per object, and a
/// warning when most of the direct light lands on backs.
pub fn describe_orientation(report: &OrientationReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\norientation {}: {} piece(s), {} face(s) turned, {:.1}% of the direct light on \
         backs ({} rays, {:.1} ms)",
        report.mode,
        report.n_pieces,
        report.faces_flipped(),
        100.0 * report.back_light.fraction,
        report.rays,
        1e3 * report.seconds
    );
    for o in report.flipped_objects() {
        let _ = writeln!(
            s,
            "  {:<20} {:>6} of {} face(s) turned, {} piece(s) turned round",
            o.name, o.faces_flipped, o.n_faces, o.pieces_flipped
        );
    }
    if let Some(warning) = back_light_warning(report) {
        let _ = writeln!(s, "warning: {warning}");
    }
    s
}

/// The warning when most of the lights' direct power lands on the backs of one-sided faces.
pub fn back_light_warning(report: &OrientationReport) -> Option<String> {
    let b = &report.back_light;
    b.is_most().then(|| {
        format!(
            "{:.0}% of the direct light lands on the backs of {} one-sided face(s), which \
             neither reflect nor absorb it: try --orientation auto or two-sided",
            100.0 * b.fraction,
            b.n_faces
        )
    })
}

/// What `radiosity info` prints: the scene's geometry, objects, materials, lights, camera and
/// settings, and its warnings.
pub fn describe(scene: &Scene) -> String {
    let mut s = String::new();
    geometry(&mut s, scene);
    objects(&mut s, scene);
    materials(&mut s, scene);
    lights(&mut s, scene);
    settings(&mut s, scene);
    let _ = writeln!(s, "\nwarnings   {}", scene.warnings.len());
    for w in &scene.warnings {
        let _ = writeln!(s, "  {w}");
    }
    s
}

/// The file, the counts, the area and the bounds.
fn geometry(s: &mut String, scene: &Scene) {
    let (min, max) = scene.bounds();
    let _ = writeln!(s, "scene      {}", scene.source.display());
    let _ = writeln!(
        s,
        "geometry   {} object(s), {} polygon(s), total area {:.6e} square units",
        scene.objects.len(),
        scene.n_polygons(),
        scene.total_area()
    );
    let _ = writeln!(s, "bounds     min {} max {}", rgb(min), rgb(max));
}

/// Each object's polygon count, area and materials.
fn objects(s: &mut String, scene: &Scene) {
    let _ = writeln!(s, "\nobjects");
    for o in &scene.objects {
        let mut materials: Vec<&str> = o
            .polygons
            .iter()
            .map(|p| scene.material(p.material).name.as_str())
            .collect();
        materials.sort_unstable();
        materials.dedup();
        let _ = writeln!(
            s,
            "  {:<20} {:>6} polygon(s)  area {:.6e}  material {}",
            o.name,
            o.polygons.len(),
            o.area(),
            materials.join(", ")
        );
    }
}

/// Each material's reflectance, emission, sidedness, specular term and textures.
fn materials(s: &mut String, scene: &Scene) {
    let _ = writeln!(s, "\nmaterials");
    for m in &scene.materials {
        let _ = writeln!(
            s,
            "  {:<20} reflectance {}  emission {}{}{}{}",
            m.name,
            rgb(m.reflectance),
            rgb(m.emission),
            if m.two_sided { "  two-sided" } else { "" },
            match m.specular {
                Some(sp) => format!("  specular {} ^{}", rgb(sp.color), sp.exponent),
                None => String::new(),
            },
            textures(m)
        );
    }
}

/// A material's textures: file (or image) name and size in texels.
fn textures(m: &scene::Material) -> String {
    let mut out = String::new();
    for (what, t) in [
        ("reflectance", &m.reflectance_texture),
        ("emission", &m.emission_texture),
    ] {
        if let Some(t) = t {
            let _ = write!(out, "  {what} × {} ({}×{})", t.name, t.width, t.height);
        }
    }
    out
}

/// The lights, and the power the emissive surfaces emit.
fn lights(s: &mut String, scene: &Scene) {
    let _ = writeln!(s, "\nlights");
    if scene.lights.is_empty() {
        let _ = writeln!(s, "  (none besides emissive surfaces)");
    }
    for l in &scene.lights {
        let line = light(l.kind);
        let _ = writeln!(s, "  {:<20} {line}", l.name);
    }
    let emitted = scene.surface_emitted_power();
    let _ = writeln!(
        s,
        "  emissive surfaces emit ({:.6e}, {:.6e}, {:.6e}) W (with the scene in metres)",
        emitted.x, emitted.y, emitted.z
    );
    let groups = scene.group_names();
    if groups.is_empty() {
        let _ = writeln!(s, "  light groups: one (no layers)");
    } else {
        let _ = writeln!(
            s,
            "  light groups: {} kept as layers ({})",
            groups.len(),
            groups.join(", ")
        );
    }
}

/// A light's line: where it is, which way it shines and how strongly.
fn light(kind: LightKind) -> String {
    if let LightKind::Sky {
        radiance,
        distribution,
    } = kind
    {
        return format!(
            "sky ({distribution}) radiance {} W/(sr·m²){}",
            rgb(radiance),
            match distribution {
                scene::SkyDistribution::Uniform => "",
                scene::SkyDistribution::CieOvercast => " at the zenith",
            }
        );
    }
    if let LightKind::Directional {
        direction,
        irradiance,
    } = kind
    {
        return format!(
            "directional towards {} irradiance {} W/m²",
            rgb(direction),
            rgb(irradiance)
        );
    }
    let Some(PointSource {
        position,
        intensity,
        cone,
    }) = kind.point_source()
    else {
        unreachable!("every light but a directional one or a sky is a point source");
    };
    match cone {
        None => format!(
            "point at {} intensity {} W/sr",
            rgb(position),
            rgb(intensity)
        ),
        Some((axis, inner, outer)) => format!(
            "spot at {} towards {} cone {inner}°–{outer}° intensity {} W/sr",
            rgb(position),
            rgb(axis),
            rgb(intensity)
        ),
    }
}

/// The camera, and the mesh and solver settings.
fn settings(s: &mut String, scene: &Scene) {
    let c = &scene.camera;
    let _ = writeln!(
        s,
        "\ncamera     at {} looking at {} up {} fov_y {}° {}×{}",
        rgb(c.position),
        rgb(c.target),
        rgb(c.up),
        c.fov_y_deg,
        c.width,
        c.height
    );
    let m = &scene.mesh;
    let opt = |v: Option<f32>| v.map_or("auto".to_owned(), |v| format!("{v}"));
    let _ = writeln!(
        s,
        "mesh       patch size {}, element size {}, elements {}, smooth angle {}°, \
         orientation {}",
        opt(m.patch_size),
        opt(m.element_size),
        m.elements.map_or("auto".to_owned(), |n| n.to_string()),
        m.smooth_angle_deg
            .unwrap_or(scene::MeshSettings::DEFAULT_SMOOTH_ANGLE_DEG),
        m.orientation
    );
    let v = &scene.solver;
    let _ = writeln!(
        s,
        "solver     {} form factors, {} quality, stop {:e}, seed {}, overshoot {}{}{}",
        v.form_factors,
        v.quality,
        v.stop,
        v.seed,
        if v.overshoot { "on" } else { "off" },
        v.max_shots
            .map_or(String::new(), |n| format!(", at most {n} shots")),
        v.time_limit_s
            .map_or(String::new(), |t| format!(", at most {t} s"))
    );
}
