//! What a session writes, as the command line writes it: bakes (elements, onto the input,
//! lightmaps) and rendered images.

use std::path::PathBuf;

use numpy::PyArray3;
use numpy::ndarray::Array3;
use pyo3::prelude::*;
use radiosity::display::{
    AtlasLayout, BakeFormat, BakeOptions, Colours, ImageFormat, ImageOptions, InputMesh,
    LightmapMaterials, LightmapOptions, OntoOptions, RenderOptions, Shading, Tonemap,
};
use radiosity::scene::GltfAsset;

use crate::arrays;
use crate::scene::parse;
use crate::session::{PySession, on, value_error};
use crate::to_py;

/// Writes the bake as `radiosity bake` does (format from the extension); returns the
/// files written.
pub(crate) fn bake(
    this: &mut PySession,
    py: Python<'_>,
    path: PathBuf,
    onto: &str,
    colours: &str,
    exposure: Option<f32>,
    ascii: bool,
    lightmap: Option<u32>,
    lightmap_texel: Option<f64>,
    lightmap_png: bool,
    lightmap_material: &str,
) -> PyResult<Vec<String>> {
    let format = BakeFormat::from_path(&path).map_err(|e| to_py(e.into()))?;
    finite_exposure(exposure)?;
    let input_onto = match onto {
        "elements" => false,
        "input" => true,
        other => {
            return Err(value_error(format!(
                "onto must be 'elements' or 'input', not '{other}'"
            )));
        }
    };
    let materials = match lightmap_material {
        "unlit" => LightmapMaterials::Unlit,
        "moz" => LightmapMaterials::MozLightmap,
        other => {
            return Err(value_error(format!(
                "lightmap_material must be 'unlit' or 'moz', not '{other}'"
            )));
        }
    };
    let colours = match colours {
        "auto" => Colours::Auto,
        "radiance" => Colours::Radiance,
        "light" => Colours::Light,
        other => {
            return Err(value_error(format!(
                "colours must be 'auto', 'radiance' or 'light', not '{other}'"
            )));
        }
    };
    if colours != Colours::Auto && !input_onto {
        return Err(value_error("colours applies to onto='input' only"));
    }
    let layout = match (lightmap, lightmap_texel) {
        (Some(_), Some(_)) => {
            return Err(value_error("give lightmap or lightmap_texel, not both"));
        }
        (Some(size), None) => Some(AtlasLayout::Shared(size)),
        (None, Some(density)) => Some(AtlasLayout::PerObject(density)),
        (None, None) if lightmap_png || materials != LightmapMaterials::Unlit => {
            return Err(value_error(
                "lightmap_png and lightmap_material need lightmap or lightmap_texel",
            ));
        }
        (None, None) => None,
    };
    if (layout.is_some() || input_onto) && format != BakeFormat::Glb {
        return Err(value_error(format!(
            "{}: bakes onto the input and lightmaps are written as .glb",
            path.display()
        )));
    }
    if let Some(layout) = layout {
        layout.validate().map_err(|e| to_py(e.into()))?;
    }
    let (session, input, pool) = (&mut this.session, &this.input, this.pool.as_ref());
    let loaded_from = this.loaded_from.as_deref();
    let written: radiosity::Result<Vec<PathBuf>> = py.detach(|| {
        on(pool, || {
            // The user's own glTF document, read once, where the bake goes onto it.
            let asset = match loaded_from {
                Some(file) if layout.is_some() || input_onto => GltfAsset::of_scene_file(file)?,
                _ => None,
            };
            let onto_options = OntoOptions {
                exposure: crate::session::exposure(exposure),
                colours,
            };
            let lightmap_options = LightmapOptions {
                exposure: crate::session::exposure(exposure),
                png: lightmap_png,
                materials,
            };
            let mut files = vec![path.clone()];
            match (layout, asset) {
                (Some(AtlasLayout::Shared(size)), Some(asset)) if asset.has_lightmap_uvs() => {
                    let (_, written) =
                        session.save_lightmap_onto_gltf(&path, &asset, size, &lightmap_options)?;
                    files.extend(written);
                }
                (Some(layout), Some(asset)) => {
                    let (_, written) = session.save_lightmap_into_gltf(
                        &path,
                        &asset,
                        layout,
                        &lightmap_options,
                    )?;
                    files.extend(written);
                }
                (Some(layout), None) => {
                    let mesh = InputMesh::from_scene(input);
                    let (_, written) =
                        session.save_lightmap(&path, &mesh, layout, &lightmap_options)?;
                    files.extend(written);
                }
                (None, Some(asset)) => {
                    session.save_bake_onto_gltf(&path, &asset, &onto_options)?;
                }
                (None, None) if input_onto => {
                    let mesh = InputMesh::from_scene(input);
                    session.save_bake_onto_mesh(&path, &mesh, &onto_options)?;
                }
                (None, None) => {
                    let options = BakeOptions {
                        exposure: crate::session::exposure(exposure),
                        ascii,
                    };
                    session.save_bake(&path, &options)?;
                    if format == BakeFormat::Obj {
                        files.push(path.with_extension("mtl"));
                    }
                }
            }
            Ok(files)
        })
    });
    Ok(written
        .map_err(to_py)?
        .into_iter()
        .map(|p| p.display().to_string())
        .collect())
}

/// Renders from the scene's camera with the changes given (as `radiosity render`); writes
/// `path` (.exr or .png) if given; returns the linear radiance image (height, width, 3).
pub(crate) fn render<'py>(
    this: &PySession,
    py: Python<'py>,
    path: Option<PathBuf>,
    width: Option<u32>,
    height: Option<u32>,
    camera_position: Option<&Bound<'_, PyAny>>,
    camera_target: Option<&Bound<'_, PyAny>>,
    camera_up: Option<&Bound<'_, PyAny>>,
    fov_y: Option<f32>,
    shading: &str,
    supersampling: u32,
    specular: bool,
    exposure: Option<f32>,
    tonemap: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    if let Some(path) = &path {
        ImageFormat::from_path(path).map_err(|e| to_py(e.into()))?;
    }
    finite_exposure(exposure)?;
    let mut camera = this.session.scene().camera;
    if let Some(p) = camera_position {
        camera.position = arrays::vec3(p, "camera_position")?;
    }
    if let Some(t) = camera_target {
        camera.target = arrays::vec3(t, "camera_target")?;
    }
    if let Some(u) = camera_up {
        camera.up = arrays::vec3(u, "camera_up")?;
    }
    if let Some(f) = fov_y {
        camera.fov_y_deg = f;
    }
    camera.width = width.unwrap_or(camera.width);
    camera.height = height.unwrap_or(camera.height);
    if !(1..=16).contains(&supersampling) {
        return Err(value_error(format!(
            "supersampling must be in 1..=16, not {supersampling}"
        )));
    }
    let options = RenderOptions {
        camera,
        shading: parse::<Shading>(shading)?,
        supersampling,
        specular,
    };
    options.validate().map_err(|e| to_py(e.into()))?;
    let image_options = ImageOptions {
        exposure: crate::session::exposure(exposure),
        tonemap: parse::<Tonemap>(tonemap)?,
    };
    let session = &this.session;
    let image = py
        .detach(|| {
            on(this.pool.as_ref(), || -> radiosity::Result<_> {
                let image = session.render(&options)?;
                if let Some(path) = &path {
                    image.save_with(path, &image_options)?;
                }
                Ok(image)
            })
        })
        .map_err(to_py)?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    let flat: Vec<f32> = image
        .into_pixels()
        .into_iter()
        .flat_map(|p| p.to_array())
        .collect();
    let array =
        Array3::from_shape_vec((h, w, 3), flat).expect("an image holds width × height pixels");
    Ok(PyArray3::from_owned_array(py, array))
}

/// Refuses an exposure (EV) that is not a finite number, as the command line does.
fn finite_exposure(ev: Option<f32>) -> PyResult<()> {
    match ev {
        Some(ev) if !ev.is_finite() => Err(value_error(format!(
            "exposure must be a finite number of EV, not {ev}"
        ))),
        _ => Ok(()),
    }
}
