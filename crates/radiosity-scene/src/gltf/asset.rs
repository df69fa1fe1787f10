//! A glTF file kept as written, so that a solution can be put back onto the user's own asset:
//! the document's JSON untouched, every buffer's and external image's bytes, and each mesh
//! instance of the default scene with its triangle primitives placed in world space, named as
//! the scene loader names its objects.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};
use gltf::mesh::Mode;

use super::{MAX_NODE_VISITS, Names, accessors, node_transform, open, roots, triangles};
use crate::error::{Error, Result};

/// A glTF 2.0 file as its author wrote it, with what is needed to add vertex attributes to it.
#[derive(Clone, Debug)]
pub struct GltfAsset {
    /// The file read.
    pub path: PathBuf,
    /// The document's JSON, every field kept (extensions and extras included).
    pub json: serde_json::Value,
    /// Each buffer's bytes, in the document's order.
    pub buffers: Vec<Vec<u8>>,
    /// Per image, the bytes of the file its URI names, with the MIME type its extension gives
    /// (`None` for images held in a buffer view or a data URI, or whose file cannot be read).
    pub image_files: Vec<Option<(Vec<u8>, String)>>,
    /// Every node of the default scene that has a mesh, in the scene loader's order.
    pub instances: Vec<GltfInstance>,
}

/// One node's mesh as the scene loader saw it: one scene object.
#[derive(Clone, Debug)]
pub struct GltfInstance {
    /// The scene object's name ([`crate::Object::name`]).
    pub object: String,
    /// The node's index.
    pub node: usize,
    /// The mesh's index.
    pub mesh: usize,
    /// Whether an earlier instance is the same node, reached through another parent (a node
    /// can hold only one set of vertex colours).
    pub repeated_node: bool,
    /// The mesh's triangle primitives (points and lines are left out).
    pub primitives: Vec<GltfPrimitive>,
}

/// A triangle primitive in world space.
#[derive(Clone, Debug)]
pub struct GltfPrimitive {
    /// The primitive's index in its mesh.
    pub index: usize,
    /// Its `POSITION`s, placed by the node's world transform.
    pub positions: Vec<Vec3>,
    /// Its triangles (strips and fans unrolled), indexing `positions`, in the input's winding.
    pub triangles: Vec<[u32; 3]>,
    /// Its material's index, if it names one.
    pub material: Option<usize>,
    /// Its `TEXCOORD_1` (a lightmap's coordinates, where the author made them), decoded to
    /// floats.
    pub lightmap_uvs: Option<Vec<glam::Vec2>>,
}

impl GltfAsset {
    /// Reads `path` (`.gltf` with its buffers, or `.glb`), checked as the scene loader checks
    /// it.
    pub fn read(path: impl AsRef<Path>) -> Result<GltfAsset> {
        Self::read_placed(path, &Affine3A::IDENTITY)
    }

    /// The user's own glTF document behind the scene file at `path`, for bakes onto it: the
    /// file itself for a `.gltf` or `.glb`, a JSON scene's only glTF object
    /// ([`GltfAsset::of_json_scene`]), else `None` (an OBJ scene, or one of several objects).
    pub fn of_scene_file(path: impl AsRef<Path>) -> Result<Option<GltfAsset>> {
        let path = path.as_ref();
        let extension = path.extension().map(|e| e.to_ascii_lowercase());
        match extension.as_ref().and_then(|e| e.to_str()) {
            Some("gltf" | "glb") => Self::read(path).map(Some),
            Some("json") => Self::of_json_scene(path),
            _ => Ok(None),
        }
    }

    /// The glTF file a JSON scene references as its only object, placed as the scene places
    /// it; `None` for any other scene (see [`GltfAsset::read`] for a glTF scene itself).
    pub fn of_json_scene(scene: impl AsRef<Path>) -> Result<Option<GltfAsset>> {
        match crate::json::single_gltf(scene.as_ref())? {
            Some((path, world_from_file)) => Ok(Some(Self::read_placed(path, &world_from_file)?)),
            None => Ok(None),
        }
    }

    /// Reads `path`, its instances placed by `world_from_file` (a JSON scene's transform).
    fn read_placed(path: impl AsRef<Path>, world_from_file: &Affine3A) -> Result<GltfAsset> {
        let path = path.as_ref();
        let file = open(path)?;
        let error = |message: String| Error::Gltf {
            path: path.to_owned(),
            message,
        };
        let bytes = crate::obj::read_bytes(path)?;
        let json_bytes = json_chunk(&bytes).map_err(error)?;
        let json: serde_json::Value = serde_json::from_slice(json_bytes)
            .map_err(|e| error(format!("not a valid glTF file: {e}")))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let image_files = file
            .document
            .images()
            .map(|image| match image.source() {
                gltf::image::Source::Uri { uri, mime_type } if !uri.starts_with("data:") => {
                    let file = super::relative_file(dir, uri).ok()?;
                    let bytes = std::fs::read(&file).ok()?;
                    let mime = mime_type.map(str::to_owned).or_else(|| mime_of(&file))?;
                    Some((bytes, mime))
                }
                _ => None,
            })
            .collect();
        let mut walk = InstanceWalk {
            path,
            names: Names::default(),
            n_visits: 0,
            seen_nodes: Vec::new(),
            instances: Vec::new(),
        };
        let mut path_nodes = Vec::new();
        for node in roots(&file.document) {
            walk.node(&file, &node, world_from_file, &mut path_nodes)?;
        }
        Ok(GltfAsset {
            path: path.to_owned(),
            json,
            buffers: file.buffers.into_iter().map(|b| b.0).collect(),
            image_files,
            instances: walk.instances,
        })
    }
}

impl GltfAsset {
    /// Whether the author's own lightmap coordinates can hold the light: every triangle
    /// primitive of the default scene has `TEXCOORD_1`, and no mesh is placed by two nodes
    /// (whose light its one set of coordinates could not tell apart).
    pub fn has_lightmap_uvs(&self) -> bool {
        let mut meshes = std::collections::HashSet::new();
        !self.instances.is_empty()
            && self.instances.iter().all(|i| {
                !i.repeated_node
                    && meshes.insert(i.mesh)
                    && i.primitives.iter().all(|p| p.lightmap_uvs.is_some())
            })
    }
}

/// The JSON of a `.gltf` (after a byte-order mark) or of a `.glb`'s first chunk.
fn json_chunk(bytes: &[u8]) -> std::result::Result<&[u8], String> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if !bytes.starts_with(b"glTF") {
        return Ok(bytes);
    }
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize)
    };
    let length = word(12).ok_or("binary glTF without a JSON chunk")?;
    if bytes.get(16..20) != Some(b"JSON") {
        return Err("binary glTF whose first chunk is not JSON".to_owned());
    }
    bytes
        .get(20..20 + length)
        .ok_or_else(|| format!("binary glTF's JSON chunk of {length} bytes is truncated"))
}

/// The MIME type glTF allows for an image file, by its extension.
fn mime_of(file: &Path) -> Option<String> {
    let ext = file.extension()?.to_string_lossy().to_ascii_lowercase();
    match ext.as_str() {
        "png" => Some("image/png".to_owned()),
        "jpg" | "jpeg" => Some("image/jpeg".to_owned()),
        _ => None,
    }
}

/// The node walk of the scene loader, recording instances instead of building a scene.
struct InstanceWalk<'p> {
    path: &'p Path,
    names: Names,
    n_visits: usize,
    seen_nodes: Vec<usize>,
    instances: Vec<GltfInstance>,
}

impl InstanceWalk<'_> {
    fn node(
        &mut self,
        file: &super::GltfFile<'_>,
        node: &gltf::Node<'_>,
        world_from_parent: &Affine3A,
        path_nodes: &mut Vec<usize>,
    ) -> Result<()> {
        if path_nodes.contains(&node.index()) {
            return Err(file.error(format!(
                "node {} is its own ancestor (the node hierarchy has a cycle)",
                node.index()
            )));
        }
        self.n_visits += 1;
        if self.n_visits > MAX_NODE_VISITS {
            return Err(file.error(format!(
                "the node hierarchy reaches more than {MAX_NODE_VISITS} nodes (nodes shared by several parents?)"
            )));
        }
        let world_from_node = *world_from_parent
            * node_transform(node)
                .map_err(|why| file.error(format!("node {}: transform {why}", node.index())))?;
        if let Some(mesh) = node.mesh() {
            let object = self.names.object(self.path, node, &mesh);
            let repeated_node = self.seen_nodes.contains(&node.index());
            self.seen_nodes.push(node.index());
            let mut primitives = Vec::new();
            for primitive in mesh.primitives() {
                let mode = primitive.mode();
                if !matches!(
                    mode,
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
                ) {
                    continue;
                }
                let data = accessors::read_primitive(file, &primitive).map_err(|why| {
                    file.error(format!(
                        "mesh {}, primitive {}: {why}",
                        mesh.index(),
                        primitive.index()
                    ))
                })?;
                let lightmap_uvs =
                    accessors::read_tex_coords(file, &primitive, 1, data.positions.len()).map_err(
                        |why| {
                            file.error(format!(
                                "mesh {}, primitive {}: {why}",
                                mesh.index(),
                                primitive.index()
                            ))
                        },
                    )?;
                primitives.push(GltfPrimitive {
                    lightmap_uvs,
                    index: primitive.index(),
                    positions: data
                        .positions
                        .iter()
                        .map(|&p| world_from_node.transform_point3(p))
                        .collect(),
                    triangles: triangles(mode, &data.indices),
                    material: primitive.material().index(),
                });
            }
            self.instances.push(GltfInstance {
                object,
                node: node.index(),
                mesh: mesh.index(),
                repeated_node,
                primitives,
            });
        }
        path_nodes.push(node.index());
        for child in node.children() {
            self.node(file, &child, &world_from_node, path_nodes)?;
        }
        path_nodes.pop();
        Ok(())
    }
}
