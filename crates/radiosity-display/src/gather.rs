//! A glTF accessor's elements copied in a new order (vertices split where lightmap charts
//! meet): every vertex attribute of a primitive, whatever its component type, read from the
//! repacked binary chunk (strides and sparse substitutions applied) and written tightly,
//! 4-byte aligned as glTF requires of vertex attributes.

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::glb::Packer;

/// Bytes per component of a glTF component type.
fn component_size(component_type: u64) -> Option<usize> {
    match component_type {
        5120 | 5121 => Some(1),
        5122 | 5123 => Some(2),
        5125 | 5126 => Some(4),
        _ => None,
    }
}

/// Components per element of a glTF accessor type.
fn components(kind: &str) -> Option<usize> {
    match kind {
        "SCALAR" => Some(1),
        "VEC2" => Some(2),
        "VEC3" => Some(3),
        "VEC4" | "MAT2" => Some(4),
        "MAT3" => Some(9),
        "MAT4" => Some(16),
        _ => None,
    }
}

/// Where an accessor's elements are: the first one's byte, and the bytes from one to the next.
struct Layout {
    stride: usize,
    offset: usize,
}

impl Packer {
    /// A new accessor holding accessor `index`'s elements at `order` (each new element the old
    /// one it names), with the same component type, type and normalization; `POSITION`s get
    /// the bounds glTF requires. Refused for an accessor this cannot read (a matrix of 1- or
    /// 2-byte components, whose columns are padded, or one reaching past its buffer).
    pub(crate) fn gathered(&mut self, index: usize, order: &[u32], bounds: bool) -> Result<usize> {
        let accessor = self
            .accessors
            .get(index)
            .cloned()
            .ok_or_else(|| invalid(index, "does not exist"))?;
        let component_type = accessor["componentType"].as_u64().unwrap_or(0);
        let kind = accessor["type"].as_str().unwrap_or("");
        let (Some(size), Some(n)) = (component_size(component_type), components(kind)) else {
            return Err(invalid(index, "has an unknown component type or type"));
        };
        if kind.starts_with("MAT") && size < 4 {
            return Err(invalid(index, "is a matrix of padded columns"));
        }
        let count = accessor["count"].as_u64().unwrap_or(0) as usize;
        let element = size * n;
        let dense = self.dense(index, &accessor, element, count)?;
        let padded = element.next_multiple_of(4);
        let mut bytes = vec![0u8; padded * order.len()];
        for (k, &i) in order.iter().enumerate() {
            let i = i as usize;
            if i >= count {
                return Err(invalid(
                    index,
                    "has fewer elements than its primitive's vertices",
                ));
            }
            bytes[k * padded..k * padded + element]
                .copy_from_slice(&dense[i * element..(i + 1) * element]);
        }
        let view = self.view(&bytes, Some(34962));
        if padded != element {
            self.views[view]["byteStride"] = json!(padded);
        }
        let mut out = json!({
            "bufferView": view,
            "componentType": component_type,
            "count": order.len(),
            "type": kind,
        });
        if accessor["normalized"].as_bool() == Some(true) {
            out["normalized"] = json!(true);
        }
        if bounds && component_type == 5126 {
            let (mut lo, mut hi) = (vec![f32::INFINITY; n], vec![f32::NEG_INFINITY; n]);
            for k in 0..order.len() {
                for c in 0..n {
                    let at = k * padded + 4 * c;
                    let v = f32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
                    lo[c] = lo[c].min(v);
                    hi[c] = hi[c].max(v);
                }
            }
            out["min"] = json!(lo);
            out["max"] = json!(hi);
        }
        self.accessors.push(out);
        Ok(self.accessors.len() - 1)
    }

    /// Accessor `index`'s `count` elements of `element` bytes, tightly packed, its sparse
    /// substitutions applied (zeros where it has no buffer view).
    fn dense(
        &self,
        index: usize,
        accessor: &Value,
        element: usize,
        count: usize,
    ) -> Result<Vec<u8>> {
        let mut dense = vec![0u8; element * count];
        if let Some(view) = accessor["bufferView"].as_u64() {
            let layout = self.layout(view as usize, accessor, element)?;
            let end = layout.offset + layout.stride * count.saturating_sub(1) + element;
            if count > 0 && end > self.bin.len() {
                return Err(invalid(index, "reaches past its buffer"));
            }
            for i in 0..count {
                let from = layout.offset + i * layout.stride;
                dense[i * element..(i + 1) * element]
                    .copy_from_slice(&self.bin[from..from + element]);
            }
        }
        let sparse = &accessor["sparse"];
        if !sparse.is_null() {
            let n = sparse["count"].as_u64().unwrap_or(0) as usize;
            let indices = &sparse["indices"];
            let index_size = component_size(indices["componentType"].as_u64().unwrap_or(0))
                .filter(|s| *s != 1 || indices["componentType"].as_u64() == Some(5121))
                .ok_or_else(|| invalid(index, "has sparse indices of an unknown type"))?;
            let at = |part: &Value, size: usize| -> Result<usize> {
                let view = part["bufferView"].as_u64().unwrap_or(u64::MAX) as usize;
                let view = self
                    .views
                    .get(view)
                    .ok_or_else(|| invalid(index, "has a sparse part without a buffer view"))?;
                let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
                    + part["byteOffset"].as_u64().unwrap_or(0) as usize;
                if start + size * n > self.bin.len() {
                    return Err(invalid(index, "has a sparse part past its buffer"));
                }
                Ok(start)
            };
            let (indices_at, values_at) =
                (at(indices, index_size)?, at(&sparse["values"], element)?);
            for s in 0..n {
                let b = &self.bin[indices_at + s * index_size..];
                let i = match index_size {
                    1 => usize::from(b[0]),
                    2 => usize::from(u16::from_le_bytes([b[0], b[1]])),
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                if i >= count {
                    return Err(invalid(index, "has a sparse index past its count"));
                }
                let from = values_at + s * element;
                dense[i * element..(i + 1) * element]
                    .copy_from_slice(&self.bin[from..from + element]);
            }
        }
        Ok(dense)
    }

    /// Where an accessor's elements start in the chunk, and their stride.
    fn layout(&self, view: usize, accessor: &Value, element: usize) -> Result<Layout> {
        let v = self
            .views
            .get(view)
            .ok_or_else(|| Error::Mismatch(format!("buffer view {view} does not exist")))?;
        Ok(Layout {
            stride: v["byteStride"].as_u64().map_or(element, |s| s as usize),
            offset: v["byteOffset"].as_u64().unwrap_or(0) as usize
                + accessor["byteOffset"].as_u64().unwrap_or(0) as usize,
        })
    }
}

/// The error for accessor `index`.
fn invalid(index: usize, what: &str) -> Error {
    Error::Mismatch(format!("glTF accessor {index} {what}"))
}
