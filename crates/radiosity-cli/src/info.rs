//! `radiosity info`: a scene described in plain text.

use std::fmt::Write as _;

use radiosity::scene::{self, LightKind, PointSource, Scene};

fn rgb(v: scene::Rgb) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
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

/// Each material's reflectance, emission, sidedness and specular term.
fn materials(s: &mut String, scene: &Scene) {
    let _ = writeln!(s, "\nmaterials");
    for m in &scene.materials {
        let _ = writeln!(
            s,
            "  {:<20} reflectance {}  emission {}{}{}",
            m.name,
            rgb(m.reflectance),
            rgb(m.emission),
            if m.two_sided { "  two-sided" } else { "" },
            match m.specular {
                Some(sp) => format!("  specular {} ^{}", rgb(sp.color), sp.exponent),
                None => String::new(),
            }
        );
    }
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
        "mesh       patch size {}, element size {}, elements {}, smooth angle {}°",
        opt(m.patch_size),
        opt(m.element_size),
        m.elements.map_or("auto".to_owned(), |n| n.to_string()),
        m.smooth_angle_deg
            .unwrap_or(scene::MeshSettings::DEFAULT_SMOOTH_ANGLE_DEG)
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
