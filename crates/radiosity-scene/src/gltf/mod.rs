//! glTF 2.0 input (`.gltf` with its buffers, `.glb`) through the gltf crate: the default
//! scene's node tree, every triangle primitive, materials, KHR_lights_punctual lights and the
//! first perspective camera.
//!
//! The file is checked before the gltf crate's readers touch it (they index and slice as the
//! file says): the GLB header against the file's length, the required extensions, the
//! document's own validation, every buffer's length, and every accessor read against its buffer
//! view, its type and its count. glTF is right-handed, y up, and winds front faces
//! counter-clockwise, as we do: no axis change.

mod accessors;
mod asset;
mod lights;
mod materials;

use std::collections::HashSet;
use std::path::Path;

use glam::{Affine3A, Mat4, Quat, Vec2, Vec3};
use gltf::mesh::Mode;

use crate::builder::{RawPolygon, SceneBuilder};
use crate::error::{Error, Result};
use crate::warning::Warning;
use crate::{MaterialId, SourceLocation};

pub use asset::{GltfAsset, GltfInstance, GltfPrimitive};
pub use lights::LUMENS_PER_WATT;

/// Extensions a file may require that the loader reads (or may ignore without changing what
/// the radiosity solution sees).
const SUPPORTED_REQUIRED: [&str; 4] = [
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_texture_transform",
];

/// The most node visits a file may need: each parent of a shared node visits it again, so a
/// malformed hierarchy could otherwise take exponential time.
const MAX_NODE_VISITS: usize = 1 << 20;

/// What the loader needs of a glTF file while it walks the nodes.
pub(crate) struct GltfFile<'a> {
    pub(crate) path: &'a Path,
    pub(crate) at: SourceLocation,
    pub(crate) document: gltf::Document,
    pub(crate) buffers: Vec<gltf::buffer::Data>,
}

impl GltfFile<'_> {
    /// An error about this file.
    pub(crate) fn error(&self, message: String) -> Error {
        Error::Gltf {
            path: self.path.to_owned(),
            message,
        }
    }
}

/// Loads a `.gltf` or `.glb` file as a whole scene: its geometry, materials, lights and first
/// perspective camera (or one framing its bounds).
pub(crate) fn load_gltf_scene(path: &Path) -> Result<crate::Scene> {
    let mut builder = SceneBuilder::new(path);
    load_gltf(&mut builder, path, &Affine3A::IDENTITY)?;
    builder.build()
}

/// Loads a glTF file into `builder`, `world_from_file` placing it. Returns the material ids it
/// created, by name, for a JSON scene's overrides.
pub(crate) fn load_gltf(
    builder: &mut SceneBuilder,
    path: &Path,
    world_from_file: &Affine3A,
) -> Result<Vec<(String, MaterialId)>> {
    let file = open(path)?;
    let mut materials = materials::Materials::new();
    let mut walk = Walk {
        file: &file,
        names: Names::default(),
        n_ignored_primitives: 0,
        n_visits: 0,
        lights: lights::Lights::default(),
    };
    let roots = roots(&file.document);
    let mut path_nodes = Vec::new();
    for node in roots {
        walk.node(
            builder,
            &mut materials,
            &node,
            world_from_file,
            &mut path_nodes,
        )?;
    }
    let n_ignored = walk.n_ignored_primitives;
    let lights = walk.lights;
    if n_ignored > 0 {
        builder.log.push(Warning::GltfIgnoredPrimitives {
            path: path.to_owned(),
            count: n_ignored,
        });
    }
    lights.finish(builder, &file)?;
    Ok(materials.finish(builder, path))
}

/// Reads, checks and parses the file and its buffers.
fn open(path: &Path) -> Result<GltfFile<'_>> {
    let bytes = crate::obj::read_bytes(path)?;
    // A UTF-8 byte-order mark before a .gltf's JSON, which serde_json refuses.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    let gltf_error = |message: String| Error::Gltf {
        path: path.to_owned(),
        message,
    };
    check_glb_header(bytes).map_err(gltf_error)?;
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| gltf_error(format!("not a valid glTF file: {e}")))?;
    for extension in gltf.document.extensions_required() {
        if !SUPPORTED_REQUIRED.contains(&extension) {
            let hint = match extension {
                "KHR_draco_mesh_compression" | "EXT_meshopt_compression" => {
                    " (its geometry is compressed; export it again without compression, or decompress it with gltf-transform)"
                }
                "KHR_mesh_quantization" => {
                    " (its positions are quantized integers; export it again with float positions)"
                }
                _ => "",
            };
            return Err(Error::UnsupportedGltfExtension {
                path: path.to_owned(),
                extension: extension.to_owned(),
                hint: hint.to_owned(),
            });
        }
    }
    validate_document(&gltf.document).map_err(gltf_error)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut blob = gltf.blob;
    let mut buffers = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = read_buffer(&buffer, dir, &mut blob)
            .map_err(|why| gltf_error(format!("buffer {}: {why}", buffer.index())))?;
        if data.len() < buffer.length() {
            return Err(gltf_error(format!(
                "buffer {} holds {} bytes; the file says {}",
                buffer.index(),
                data.len(),
                buffer.length()
            )));
        }
        buffers.push(gltf::buffer::Data(data));
    }
    Ok(GltfFile {
        path,
        at: SourceLocation::named(path),
        document: gltf.document,
        buffers,
    })
}

/// A binary glTF's 12-byte header: the length it gives must be the file's, at least a header.
/// (The gltf crate subtracts and allocates from it unchecked.) Text glTF passes.
fn check_glb_header(bytes: &[u8]) -> std::result::Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    if bytes.len() < 20 {
        return Err(format!(
            "binary glTF of {} bytes is truncated (a header and a chunk header take 20)",
            bytes.len()
        ));
    }
    let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    if length < 20 || length > bytes.len() {
        return Err(format!(
            "binary glTF header gives a length of {length} bytes, but the file has {} (truncated?)",
            bytes.len()
        ));
    }
    Ok(())
}

/// The gltf crate's validation (every index in range, required fields present), as a message
/// naming the first problem by its JSON path.
fn validate_document(document: &gltf::Document) -> std::result::Result<(), String> {
    use gltf::json::validation::Validate;
    let root = document.as_json();
    let mut errors: Vec<String> = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        errors.push(format!("{}: {error}", path()));
    });
    match errors.first() {
        None => Ok(()),
        Some(first) if errors.len() == 1 => Err(format!("invalid glTF: {first}")),
        Some(first) => Err(format!(
            "invalid glTF: {first} (and {} more problem(s))",
            errors.len() - 1
        )),
    }
}

/// A buffer's bytes: the GLB's binary chunk, a data URI, or a file beside the glTF.
fn read_buffer(
    buffer: &gltf::Buffer<'_>,
    dir: &Path,
    blob: &mut Option<Vec<u8>>,
) -> std::result::Result<Vec<u8>, String> {
    match buffer.source() {
        gltf::buffer::Source::Bin => blob
            .take()
            .ok_or_else(|| "the binary chunk is missing".to_owned()),
        gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
            gltf::buffer::Data::from_source(buffer.source(), None)
                .map(|d| d.0)
                .map_err(|e| format!("cannot decode its data URI: {e}"))
        }
        gltf::buffer::Source::Uri(uri) => {
            let file = relative_file(dir, uri)?;
            std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
        }
    }
}

/// The file a relative URI names (percent-decoded, as URIs are), or why it names none.
pub(crate) fn relative_file(
    dir: &Path,
    uri: &str,
) -> std::result::Result<std::path::PathBuf, String> {
    if uri.contains(':') {
        return Err(format!("'{uri}' is not a relative path or a data URI"));
    }
    percent_decode(uri)
        .map(|p| dir.join(p))
        .ok_or_else(|| format!("'{uri}' is not a valid URI (bad percent-encoding)"))
}

/// `%XX` escapes decoded; `None` if one is malformed or the result is not UTF-8.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The node walk's state.
struct Walk<'f, 'p> {
    file: &'f GltfFile<'p>,
    names: Names,
    n_ignored_primitives: usize,
    /// Nodes visited so far: a node listed under several parents is visited once per path.
    n_visits: usize,
    lights: lights::Lights,
}

impl Walk<'_, '_> {
    /// Adds a node's mesh, light and camera, then its children's, `world_from_parent` placing
    /// it. `path_nodes` is the chain of nodes above it (a cycle is an error).
    fn node(
        &mut self,
        builder: &mut SceneBuilder,
        materials: &mut materials::Materials,
        node: &gltf::Node<'_>,
        world_from_parent: &Affine3A,
        path_nodes: &mut Vec<usize>,
    ) -> Result<()> {
        if path_nodes.contains(&node.index()) {
            return Err(self.file.error(format!(
                "node {} is its own ancestor (the node hierarchy has a cycle)",
                node.index()
            )));
        }
        self.n_visits += 1;
        if self.n_visits > MAX_NODE_VISITS {
            return Err(self.file.error(format!(
                "the node hierarchy reaches more than {MAX_NODE_VISITS} nodes (nodes shared by several parents?)"
            )));
        }
        let world_from_node = *world_from_parent
            * node_transform(node).map_err(|why| {
                self.file
                    .error(format!("node {}: transform {why}", node.index()))
            })?;
        if let Some(mesh) = node.mesh() {
            let name = self.names.object(self.file.path, node, &mesh);
            self.mesh(builder, materials, &mesh, &name, &world_from_node)?;
        }
        if let Some(light) = node.light() {
            self.lights.add(&light, node, &world_from_node);
        }
        if let Some(camera) = node.camera() {
            self.lights.camera(&camera, &world_from_node);
        }
        path_nodes.push(node.index());
        for child in node.children() {
            self.node(builder, materials, &child, &world_from_node, path_nodes)?;
        }
        path_nodes.pop();
        Ok(())
    }

    /// Every triangle of every triangle primitive of `mesh`, in the object `name`.
    fn mesh(
        &mut self,
        builder: &mut SceneBuilder,
        materials: &mut materials::Materials,
        mesh: &gltf::Mesh<'_>,
        name: &str,
        world_from_node: &Affine3A,
    ) -> Result<()> {
        let object = builder.object(name);
        let mut face = builder.objects[object].polygons.len();
        for primitive in mesh.primitives() {
            let mode = primitive.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                self.n_ignored_primitives += 1;
                continue;
            }
            let what = format!("mesh {}, primitive {}", mesh.index(), primitive.index());
            let data = accessors::read_primitive(self.file, &primitive)
                .map_err(|why| self.file.error(format!("{what}: {why}")))?;
            let material = materials.id(builder, self.file, &primitive.material());
            let mut vertices = [Vec3::ZERO; 3];
            let mut normals = [Vec3::ZERO; 3];
            let mut uvs = [Vec2::ZERO; 3];
            for [a, b, c] in triangles(mode, &data.indices) {
                for (slot, i) in [a, b, c].into_iter().enumerate() {
                    let i = i as usize;
                    vertices[slot] = data.positions[i];
                    if let Some(ns) = &data.normals {
                        normals[slot] = ns[i];
                    }
                    if let Some(ts) = &data.uvs {
                        uvs[slot] = ts[i];
                    }
                }
                let raw = RawPolygon {
                    vertices: &vertices,
                    normals: data.normals.is_some().then_some(&normals[..]),
                    uvs: data.uvs.is_some().then_some(&uvs[..]),
                    material,
                    smoothing_group: 0,
                    source: self.file.at.clone(),
                    face,
                };
                face += 1;
                builder.add_polygon(object, raw, world_from_node)?;
            }
        }
        Ok(())
    }
}

/// The nodes a walk starts from: the default scene's (else the first scene's) roots, or, in a
/// file without scenes, every node that is nobody's child.
pub(crate) fn roots(document: &gltf::Document) -> Vec<gltf::Node<'_>> {
    match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => {
            let children: HashSet<usize> = document
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()))
                .collect();
            document
                .nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    }
}

/// The names given to the objects a walk makes, each once.
#[derive(Default)]
pub(crate) struct Names {
    used: HashSet<String>,
}

impl Names {
    /// The node's name, else its mesh's, else `{stem}_node{index}`; made unique in the file
    /// by a `.1`, `.2` … suffix (each node is an object of its own, instances too).
    pub(crate) fn object(
        &mut self,
        path: &Path,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
    ) -> String {
        let base = match node.name().or(mesh.name()) {
            Some(name) if !name.is_empty() => name.to_owned(),
            _ => {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "gltf".to_owned());
                format!("{stem}_node{}", node.index())
            }
        };
        let mut name = base.clone();
        let mut k = 0;
        while !self.used.insert(name.clone()) {
            k += 1;
            name = format!("{base}.{k}");
        }
        name
    }
}

/// A node's local transform (its matrix, or translation · rotation · scale with the rotation
/// normalized), or why it is unusable.
fn node_transform(node: &gltf::Node<'_>) -> std::result::Result<Affine3A, String> {
    let affine = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            Affine3A::from_mat4(Mat4::from_cols_array_2d(&matrix))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = Quat::from_array(rotation);
            if !q.is_finite() || q.length_squared() == 0.0 {
                return Err(format!("rotation {rotation:?} is not a unit quaternion"));
            }
            Affine3A::from_scale_rotation_translation(
                Vec3::from(scale),
                q.normalize(),
                Vec3::from(translation),
            )
        }
    };
    if !affine.is_finite() {
        return Err("has a value that is not a finite number".to_owned());
    }
    Ok(affine)
}

/// The vertex indices of a primitive's triangles, as glTF 2.0 §3.7.2.1 defines them for each
/// mode (strips alternate their winding so that every triangle keeps the first one's).
fn triangles(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    let n = indices.len();
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| {
                let odd = i % 2;
                [indices[i], indices[i + 1 + odd], indices[i + 2 - odd]]
            })
            .collect(),
        Mode::TriangleFan => (0..n.saturating_sub(2))
            .map(|i| [indices[i + 1], indices[i + 2], indices[0]])
            .collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_give_n_minus_2_triangles_wound_as_the_first() {
        let strip = triangles(Mode::TriangleStrip, &[0, 1, 2, 3, 4]);
        assert_eq!(strip, [[0, 1, 2], [1, 3, 2], [2, 3, 4]]);
        let fan = triangles(Mode::TriangleFan, &[0, 1, 2, 3]);
        assert_eq!(fan, [[1, 2, 0], [2, 3, 0]]);
        assert!(triangles(Mode::TriangleStrip, &[0, 1]).is_empty());
        assert_eq!(triangles(Mode::Triangles, &[0, 1, 2, 3]).len(), 1);
    }

    #[test]
    fn percent_escapes_decode_and_bad_ones_are_refused() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("a%2"), None);
        assert_eq!(percent_decode("%ff"), None);
    }
}
