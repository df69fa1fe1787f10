//! Assembling a `.glb`'s binary chunk: buffer views and accessors appended as they are made.

use serde_json::{Value, json};

use crate::export::push_vec3s;

/// The binary chunk being assembled, and the document's views and accessors.
pub(crate) struct Packer {
    pub(crate) bin: Vec<u8>,
    pub(crate) views: Vec<Value>,
    pub(crate) accessors: Vec<Value>,
}

impl Packer {
    pub(crate) fn align(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// A buffer view of `bytes` (with `target`, if any); its index.
    pub(crate) fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.align();
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    /// A float VEC3 vertex attribute; its accessor's index.
    pub(crate) fn vec3s(&mut self, values: &[glam::Vec3]) -> usize {
        let mut bytes = Vec::with_capacity(values.len() * 12);
        push_vec3s(&mut bytes, values.iter().copied());
        let view = self.view(&bytes, Some(34962));
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC3"}),
        );
        self.accessors.len() - 1
    }
}

impl Packer {
    /// A float VEC2 vertex attribute; its accessor's index.
    pub(crate) fn vec2s(&mut self, values: &[glam::Vec2]) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flat_map(|v| v.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let view = self.view(&bytes, Some(34962));
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC2"}),
        );
        self.accessors.len() - 1
    }

    /// Unsigned 32-bit triangle indices; their accessor's index.
    pub(crate) fn indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(34963));
        self.accessors.push(json!({"bufferView": view, "componentType": 5125, "count": triangles.len() * 3, "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

impl Packer {
    /// `POSITION` (with the bounds glTF requires) and, where given, unit `NORMAL`s: the
    /// primitive's attributes object so far.
    pub(crate) fn positions_and_normals(
        &mut self,
        positions: &[glam::Vec3],
        normals: Option<&[glam::Vec3]>,
    ) -> Value {
        use glam::Vec3;
        let position = self.vec3s(positions);
        let (lo, hi) = positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &v| (lo.min(v), hi.max(v)),
        );
        self.accessors[position]["min"] = json!(lo.to_array());
        self.accessors[position]["max"] = json!(hi.to_array());
        let mut attributes = json!({"POSITION": position});
        if let Some(normals) = normals {
            let unit: Vec<Vec3> = normals.iter().map(|n| n.normalize_or(Vec3::Y)).collect();
            attributes["NORMAL"] = json!(self.vec3s(&unit));
        }
        attributes
    }
}

/// A new document of ours: the asset, the unlit extension, and one scene of `nodes` nodes.
pub(crate) fn our_document(nodes: usize) -> Value {
    json!({
        "asset": {"version": "2.0", "generator": concat!("radiosity ", env!("CARGO_PKG_VERSION"))},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"name": "bake", "nodes": (0..nodes).collect::<Vec<_>>()}],
    })
}
