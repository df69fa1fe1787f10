//! The renderer's entry point and its inputs: a [`RenderMesh`] seen from a camera in one of
//! the classic shading models, the samples of [`crate::raster`] shaded by [`crate::shade`] and
//! box-filtered into pixels, after a size check against memory.

use glam::Vec3;
use radiosity_mesh::Mesher;
use radiosity_scene::{Camera, SourceLocation};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::raster::{Item, project, rasterize};
use crate::shade::{Radiance, RenderLayer, shade};

/// How surfaces are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// One colour per object: its area-weighted mean radiance.
    Constant,
    /// One colour per element: the element's radiance.
    Flat,
    /// Vertex radiance interpolated across triangles (Gouraud 1971). The default.
    #[default]
    Gouraud,
    /// Element edges in white over black surfaces, hidden lines removed by the z-buffer.
    Wireframe,
}

impl Shading {
    /// Every mode, in documentation order.
    pub const ALL: [Shading; 4] = [Self::Constant, Self::Flat, Self::Gouraud, Self::Wireframe];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Flat => "flat",
            Self::Gouraud => "gouraud",
            Self::Wireframe => "wireframe",
        }
    }
}

radiosity_scene::impl_names!(Shading, "shading mode");

/// Triangles to render, with what every shading mode needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderMesh {
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals (used by specular highlights).
    pub normals: Vec<Vec3>,
    /// Outgoing radiance at each vertex (Gouraud), W·sr⁻¹·m⁻².
    pub vertex_radiance: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Radiance of the element each triangle belongs to (flat shading).
    pub triangle_radiance: Vec<Vec3>,
    /// The element each triangle belongs to: wireframe draws the boundaries between elements.
    pub triangle_element: Vec<u32>,
    /// The object each triangle belongs to.
    pub triangle_object: Vec<u32>,
    /// Whether each triangle is one face of a two-sided polygon, whose other face lies back
    /// to back with it: seen from its back it is not drawn (the other face is). The backs of
    /// other triangles render black, as they reflect nothing.
    pub triangle_two_sided: Vec<bool>,
    /// Area-weighted mean radiance per object (constant shading).
    pub object_radiance: Vec<Vec3>,
}

/// A visible surface point handed to an extra shading term (Phong highlights).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// The triangle.
    pub triangle: u32,
    /// World-space position.
    pub position: Vec3,
    /// Interpolated unit shading normal, flipped to face the viewer.
    pub normal: Vec3,
    /// Unit direction from the point towards the eye.
    pub to_eye: Vec3,
}

/// How to render: from which camera, in which shading model, with how many samples, with or
/// without highlights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// The camera, its image size included ([`Camera::validate`] must accept it).
    pub camera: Camera,
    /// Shading model.
    pub shading: Shading,
    /// Samples per pixel along each axis (4 gives 4×4, matching a path tracer's box filter).
    pub supersampling: u32,
    /// Add Phong highlights from the lights and emitters (for
    /// [`Solution::render`](crate::Solution::render); [`render`] takes them as `extra`).
    pub specular: bool,
}

impl RenderOptions {
    /// Gouraud shading, 4×4 samples per pixel, no highlights, from `camera`.
    pub fn new(camera: Camera) -> Self {
        Self {
            camera,
            shading: Shading::Gouraud,
            supersampling: 4,
            specular: false,
        }
    }

    /// Refuses a camera that cannot form an image and an image that would need more memory
    /// than the machine has to spare ([`Mesher::default_memory_limit`]), before anything is
    /// allocated. [`render`] checks the same.
    pub fn validate(&self) -> Result<()> {
        self.camera
            .validate(&SourceLocation::named("render options"))?;
        self.validate_size(Mesher::default_memory_limit())
    }

    /// The size check of [`RenderOptions::validate`] against `limit` bytes.
    fn validate_size(&self, limit: u64) -> Result<()> {
        let s = u128::from(self.supersampling.max(1));
        let pixels = u128::from(self.camera.width) * u128::from(self.camera.height);
        let samples = pixels * s * s;
        let per_sample = (std::mem::size_of::<Item>() + std::mem::size_of::<Vec3>()) as u128;
        let bytes = samples * per_sample + pixels * std::mem::size_of::<Vec3>() as u128;
        if samples > u128::from(u32::MAX) || bytes > u128::from(limit) {
            return Err(Error::ImageTooLarge {
                width: self.camera.width,
                height: self.camera.height,
                supersampling: self.supersampling,
                samples,
                bytes,
                limit,
            });
        }
        Ok(())
    }
}

/// The camera's frame: right, up and forward unit vectors and the projection scales.
#[derive(Clone, Copy, Debug)]
pub(crate) struct View {
    pub(crate) eye: Vec3,
    pub(crate) right: Vec3,
    pub(crate) up: Vec3,
    pub(crate) forward: Vec3,
    pub(crate) tan_half_y: f32,
    pub(crate) aspect: f32,
}

impl View {
    pub(crate) fn new(camera: &Camera) -> Self {
        let forward = (camera.target - camera.position).normalize();
        let right = forward.cross(camera.up).normalize();
        let up = right.cross(forward);
        Self {
            eye: camera.position,
            right,
            up,
            forward,
            tan_half_y: (camera.fov_y_deg.to_radians() * 0.5).tan(),
            aspect: camera.width as f32 / camera.height as f32,
        }
    }

    pub(crate) fn camera_from_world(&self, p: Vec3) -> Vec3 {
        let d = p - self.eye;
        Vec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }
}

/// Renders `mesh` from `options.camera` to linear radiance. `extra` adds a term at each
/// visible point (Phong highlights, see [`crate::Highlights`]); pass `&|_| Vec3::ZERO` for
/// none (`options.specular` is not read here). Refuses what [`RenderOptions::validate`]
/// refuses, before allocating.
pub fn render(
    mesh: &RenderMesh,
    options: &RenderOptions,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
) -> Result<Image> {
    render_over(mesh, options, extra, None)
}

/// The radiance (W·sr⁻¹·m⁻² per channel) seen along a unit world direction where no surface
/// is: the scene's sky.
pub(crate) type Background<'a> = &'a (dyn Fn(Vec3) -> Vec3 + Sync);

/// [`render`], with the samples that see no surface showing `background` if given (else
/// black).
pub(crate) fn render_over(
    mesh: &RenderMesh,
    options: &RenderOptions,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
    background: Option<Background<'_>>,
) -> Result<Image> {
    render_layers(mesh, &[], options, extra, background)
}

/// [`render_over`], with each of `layers` shaded from the same item buffer into an image
/// layer of its name (without the extra term and the background, which stay in the total).
pub(crate) fn render_layers(
    mesh: &RenderMesh,
    layers: &[RenderLayer],
    options: &RenderOptions,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
    background: Option<Background<'_>>,
) -> Result<Image> {
    options.validate()?;
    let camera = &options.camera;
    let s = options.supersampling.max(1);
    let (w, h) = (camera.width * s, camera.height * s);
    let view = View::new(camera);
    let projected = project(mesh, &view, w, h);
    let items = rasterize(&projected, w, h);
    let shade_with = |radiance, extra| {
        shade(
            mesh,
            radiance,
            &view,
            &items,
            (w, h),
            options.shading,
            extra,
        )
    };
    let mut samples = shade_with(Radiance::of(mesh), extra);
    if let Some(background) = background {
        fill_background(&mut samples, &items, &view, w, h, background);
    }
    let image = Image::new(camera.width, camera.height, box_filter(&samples, camera, s))?;
    if layers.is_empty() {
        return Ok(image);
    }
    let layers = layers
        .iter()
        .map(|layer| {
            let samples = shade_with(Radiance::of_layer(layer), &|_| Vec3::ZERO);
            (layer.name.clone(), box_filter(&samples, camera, s))
        })
        .collect();
    image.with_layers(layers)
}

/// The `s × s` samples of each pixel of `camera`'s image averaged (a box filter).
fn box_filter(samples: &[Vec3], camera: &Camera, s: u32) -> Vec<Vec3> {
    let w = camera.width * s;
    let inv = 1.0 / (s * s) as f32;
    (0..camera.width * camera.height)
        .into_par_iter()
        .map(|p| {
            let (px, py) = (p % camera.width, p / camera.width);
            let mut sum = Vec3::ZERO;
            for sy in 0..s {
                let row = ((py * s + sy) * w) as usize;
                for sx in 0..s {
                    sum += samples[row + (px * s + sx) as usize];
                }
            }
            sum * inv
        })
        .collect()
}

/// Sets every sample of the `w` × `h` grid whose item is no triangle to `background` along
/// the ray through the sample's centre.
fn fill_background(
    samples: &mut [Vec3],
    items: &[Item],
    view: &View,
    w: u32,
    h: u32,
    background: Background<'_>,
) {
    samples
        .par_iter_mut()
        .zip(items)
        .enumerate()
        .for_each(|(i, (sample, item))| {
            if item.triangle == u32::MAX {
                let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
                let sx = (2.0 * x / w as f32 - 1.0) * view.tan_half_y * view.aspect;
                let sy = (1.0 - 2.0 * y / h as f32) * view.tan_half_y;
                let d = (view.forward + view.right * sx + view.up * sy).normalize();
                *sample = background(d);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// A square wall of side 2 at z = 0 facing +z, split into two triangles, seen from z = 1
    /// with a 90° field of view: it covers exactly the image.
    fn wall(radiance: [Vec3; 4]) -> RenderMesh {
        RenderMesh {
            positions: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            vertex_radiance: radiance.to_vec(),
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            triangle_radiance: vec![Vec3::ONE; 2],
            triangle_element: vec![0, 1],
            triangle_object: vec![0, 0],
            triangle_two_sided: vec![false, false],
            object_radiance: vec![Vec3::splat(0.5)],
        }
    }

    /// Appends a square of one-sided elements 2 and 3 (object 0) to `mesh`: `corners` with
    /// `normal` and vertex radiance `radiance`, its triangles by corner (0 to 3).
    fn add_square(
        mesh: &mut RenderMesh,
        corners: [Vec3; 4],
        normal: Vec3,
        radiance: f32,
        triangles: [[u32; 3]; 2],
    ) {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(corners);
        mesh.normals.extend([normal; 4]);
        mesh.vertex_radiance.extend([Vec3::splat(radiance); 4]);
        mesh.triangles
            .extend(triangles.map(|t| t.map(|corner| base + corner)));
        mesh.triangle_radiance.extend([Vec3::ONE; 2]);
        mesh.triangle_element.extend([2, 3]);
        mesh.triangle_object.extend([0, 0]);
        mesh.triangle_two_sided.extend([false, false]);
    }

    fn camera(width: u32, height: u32) -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.0, 1.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 90.0,
            width,
            height,
        }
    }

    #[test]
    fn a_wall_filling_the_view_covers_every_sample() {
        let mesh = wall([Vec3::ONE; 4]);
        let img = render(&mesh, &RenderOptions::new(camera(17, 17)), &|_| Vec3::ZERO).unwrap();
        // No gap along the shared diagonal or at the image border.
        for p in img.pixels() {
            assert!((*p - Vec3::ONE).abs().max_element() < 1e-6, "{p}");
        }
    }

    #[test]
    fn gouraud_is_perspective_correct_and_exact_for_linear_fields() {
        // Radiance varying linearly in x across a wall seen at an angle: perspective-correct
        // interpolation reproduces the linear field exactly at every sample's surface point.
        let f = |p: Vec3| Vec3::new(p.x + 2.0, 1.0, 3.0 - p.y);
        let mut mesh = wall([Vec3::ZERO; 4]);
        mesh.vertex_radiance = mesh.positions.iter().map(|&p| f(p)).collect();
        let cam = Camera {
            position: Vec3::new(1.5, 0.3, 1.2),
            target: Vec3::new(-0.2, 0.0, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            width: 40,
            height: 30,
        };
        let view = View::new(&cam);
        let opts = RenderOptions {
            supersampling: 1,
            ..RenderOptions::new(cam)
        };
        let projected = project(&mesh, &view, 40, 30);
        let items = rasterize(&projected, 40, 30);
        let samples = shade(
            &mesh,
            Radiance::of(&mesh),
            &view,
            &items,
            (40, 30),
            opts.shading,
            &|_| Vec3::ZERO,
        );
        let mut checked = 0;
        for (i, item) in items.iter().enumerate() {
            if item.triangle == u32::MAX {
                continue;
            }
            // Cast the sample's ray onto the plane z = 0 to find the true surface point.
            let (x, y) = ((i % 40) as f32 + 0.5, (i / 40) as f32 + 0.5);
            let ndc = Vec2::new(x / 40.0 * 2.0 - 1.0, 1.0 - y / 30.0 * 2.0);
            let dir = view.forward
                + view.right * ndc.x * view.tan_half_y * view.aspect
                + view.up * ndc.y * view.tan_half_y;
            let t = -view.eye.z / dir.z;
            let hit = view.eye + dir * t;
            assert!(
                (samples[i] - f(hit)).abs().max_element() < 1e-4,
                "sample {i}"
            );
            checked += 1;
        }
        assert!(checked > 300);
    }

    #[test]
    fn nearer_surfaces_hide_farther_ones_and_backs_are_black() {
        let mut mesh = wall([Vec3::splat(2.0); 4]);
        // A smaller, nearer square in front, radiance 5: at half the distance it covers the
        // middle half of the view.
        let corners = [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]];
        let corners = corners.map(|p| Vec3::new(p[0], p[1], 0.5));
        add_square(&mut mesh, corners, Vec3::Z, 5.0, [[0, 1, 2], [0, 2, 3]]);
        let img = render(&mesh, &RenderOptions::new(camera(16, 16)), &|_| Vec3::ZERO).unwrap();
        assert_eq!(img.pixel(8, 8), Vec3::splat(5.0));
        assert_eq!(img.pixel(0, 0), Vec3::splat(2.0));
        // From behind, the one-sided wall is black.
        let behind = Camera {
            position: Vec3::new(0.0, 0.0, -1.0),
            ..camera(16, 16)
        };
        let img = render(&mesh, &RenderOptions::new(behind), &|_| Vec3::ZERO).unwrap();
        assert_eq!(img.pixel(8, 8), Vec3::ZERO);
    }

    #[test]
    fn samples_that_see_no_surface_show_the_background_along_their_ray() {
        // Looking away from the wall (+z, so the image's right is −x): each pixel shows the
        // background of its own direction.
        let mesh = wall([Vec3::ONE; 4]);
        let away = Camera {
            target: Vec3::new(0.0, 0.0, 3.0),
            ..camera(16, 16)
        };
        let sky = |d: Vec3| d;
        let img = render_over(
            &mesh,
            &RenderOptions::new(away),
            &|_| Vec3::ZERO,
            Some(&sky),
        )
        .unwrap();
        let centre = img.pixel(8, 8);
        assert!(
            centre.z > 0.99 && centre.x.abs() < 0.1 && centre.y.abs() < 0.1,
            "{centre}"
        );
        // Near 45° at the image's edges (a 90° view): the mean over the pixel's samples.
        assert!(
            (img.pixel(15, 8).x + 0.68).abs() < 0.03,
            "{}",
            img.pixel(15, 8)
        );
        assert!(
            (img.pixel(8, 0).y - 0.68).abs() < 0.03,
            "{}",
            img.pixel(8, 0)
        );
        // Facing the wall, no sample sees the background.
        let front = render_over(
            &mesh,
            &RenderOptions::new(camera(16, 16)),
            &|_| Vec3::ZERO,
            Some(&sky),
        );
        assert!(front.unwrap().pixels().iter().all(|p| *p == Vec3::ONE));
    }

    #[test]
    fn each_face_of_a_two_sided_wall_shows_its_own_radiance() {
        // The wall (radiance 2, facing +z) and its back face (radiance 7, the same corners
        // wound the other way), coincident: from each side, that side's face.
        let mut mesh = wall([Vec3::splat(2.0); 4]);
        let corners = [0, 1, 2, 3].map(|k| mesh.positions[k]);
        add_square(&mut mesh, corners, Vec3::NEG_Z, 7.0, [[0, 2, 1], [0, 3, 2]]);
        mesh.triangle_two_sided = vec![true; 4];
        let behind = Camera {
            position: Vec3::new(0.0, 0.0, -1.0),
            ..camera(16, 16)
        };
        for (cam, expected) in [(camera(16, 16), 2.0), (behind, 7.0)] {
            let img = render(&mesh, &RenderOptions::new(cam), &|_| Vec3::ZERO).unwrap();
            for p in img.pixels() {
                assert_eq!(*p, Vec3::splat(expected));
            }
        }
    }

    #[test]
    fn the_near_plane_clips_instead_of_dropping_triangles() {
        // The eye sits just above a huge floor: the triangles pass behind the camera, yet the
        // floor must fill the lower half of the view.
        let mesh = RenderMesh {
            positions: vec![
                Vec3::new(-100.0, 0.0, 100.0),
                Vec3::new(100.0, 0.0, 100.0),
                Vec3::new(100.0, 0.0, -100.0),
                Vec3::new(-100.0, 0.0, -100.0),
            ],
            normals: vec![Vec3::Y; 4],
            vertex_radiance: vec![Vec3::ONE; 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            triangle_radiance: vec![Vec3::ONE; 2],
            triangle_element: vec![0, 0],
            triangle_object: vec![0, 0],
            triangle_two_sided: vec![false, false],
            object_radiance: vec![Vec3::ONE],
        };
        let cam = Camera {
            position: Vec3::new(0.0, 0.1, 0.0),
            target: Vec3::new(0.0, 0.1, -1.0),
            up: Vec3::Y,
            fov_y_deg: 60.0,
            width: 20,
            height: 20,
        };
        let img = render(&mesh, &RenderOptions::new(cam), &|_| Vec3::ZERO).unwrap();
        for x in 0..20 {
            assert_eq!(img.pixel(x, 19), Vec3::ONE, "bottom row is floor");
            assert_eq!(img.pixel(x, 0), Vec3::ZERO, "top row is sky");
        }
    }

    #[test]
    fn every_shading_mode_renders_what_it_promises() {
        let mesh = wall([Vec3::splat(0.25); 4]);
        let cam = camera(16, 16);
        let render_with = |shading| {
            let opts = RenderOptions {
                shading,
                supersampling: 2,
                ..RenderOptions::new(cam)
            };
            render(&mesh, &opts, &|_| Vec3::ZERO).unwrap()
        };
        assert_eq!(render_with(Shading::Constant).pixel(3, 3), Vec3::splat(0.5));
        assert_eq!(render_with(Shading::Flat).pixel(3, 3), Vec3::ONE);
        assert_eq!(render_with(Shading::Gouraud).pixel(3, 3), Vec3::splat(0.25));
        let wire = render_with(Shading::Wireframe);
        // The diagonal between the two elements (x + y = 16 in pixels) is drawn on every row;
        // pixels away from it are not.
        for y in 1..15 {
            let lit = (14 - y..=17 - y).any(|x| wire.pixel(x, y).max_element() > 0.0);
            assert!(lit, "row {y}");
        }
        assert_eq!(wire.pixel(3, 3), Vec3::ZERO);
        assert_eq!(wire.pixel(12, 12), Vec3::ZERO);
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let mesh = wall([Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE]);
        let cam = camera(64, 48);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| render(&mesh, &RenderOptions::new(cam), &|_| Vec3::ZERO).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn images_beyond_the_machine_are_refused_before_allocating() {
        let mesh = wall([Vec3::ONE; 4]);
        // 4096² pixels at 16×16 samples: 2³² samples, which 32-bit indices cannot count.
        let opts = RenderOptions {
            supersampling: 16,
            ..RenderOptions::new(camera(4096, 4096))
        };
        let e = render(&mesh, &opts, &|_| Vec3::ZERO).unwrap_err();
        let message = e.to_string();
        assert!(matches!(e, Error::ImageTooLarge { samples, .. } if samples == 1 << 32));
        assert!(message.contains("4294967296 samples"), "{message}");
        // Within the indices but over a small memory limit.
        let opts = RenderOptions::new(camera(64, 64));
        assert!(opts.validate_size(1 << 22).is_ok());
        assert!(matches!(
            opts.validate_size(1000),
            Err(Error::ImageTooLarge { limit: 1000, .. })
        ));
        // A camera the loader would refuse is refused here too.
        let flat = RenderOptions::new(Camera {
            up: Vec3::NEG_Z,
            ..camera(8, 8)
        });
        assert!(matches!(
            render(&mesh, &flat, &|_| Vec3::ZERO),
            Err(Error::Scene(_))
        ));
    }
}
