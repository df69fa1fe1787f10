//! A glTF accessor's elements copied in a new order (vertices split where lightmap charts
//! meet): every vertex attribute of a primitive, whatever its component type, read from the
//! repacked binary chunk (strides and sparse substitutions applied) and written tightly,
//! 4-byte aligned as glTF requires of vertex attributes.

use std::collections::HashMap;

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
        let source = self.source(index, &accessor, element, count)?;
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
            let from = match source.sparse.get(&i) {
                Some(&at) => Some(at),
                None => source.offset.map(|offset| offset + i * source.stride),
            };
            if let Some(from) = from {
                bytes[k * padded..k * padded + element]
                    .copy_from_slice(&self.bin[from..from + element]);
            }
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

    /// Where accessor `index`'s `count` elements of `element` bytes are in the chunk: its
    /// buffer view's range (none: zeros) and its sparse substitutions, every range checked
    /// against the chunk before anything is read.
    fn source(
        &self,
        index: usize,
        accessor: &Value,
        element: usize,
        count: usize,
    ) -> Result<Source> {
        let past = || invalid(index, "reaches past its buffer");
        let mut source = Source {
            offset: None,
            stride: element,
            sparse: HashMap::new(),
        };
        if let Some(view) = accessor["bufferView"].as_u64() {
            let v = self
                .views
                .get(view as usize)
                .ok_or_else(|| invalid(index, "names a buffer view that does not exist"))?;
            let stride = v["byteStride"].as_u64().map_or(element, |s| s as usize);
            let offset = (v["byteOffset"].as_u64().unwrap_or(0) as usize)
                .checked_add(accessor["byteOffset"].as_u64().unwrap_or(0) as usize)
                .ok_or_else(past)?;
            if count > 0 {
                let end = stride
                    .checked_mul(count - 1)
                    .and_then(|e| e.checked_add(offset))
                    .and_then(|e| e.checked_add(element))
                    .ok_or_else(past)?;
                if end > self.bin.len() {
                    return Err(past());
                }
            }
            source.offset = Some(offset);
            source.stride = stride;
        }
        let sparse = &accessor["sparse"];
        if !sparse.is_null() {
            let n = sparse["count"].as_u64().unwrap_or(0) as usize;
            let indices = &sparse["indices"];
            let index_size = match indices["componentType"].as_u64() {
                Some(5121) => 1,
                Some(5123) => 2,
                Some(5125) => 4,
                _ => return Err(invalid(index, "has sparse indices of an unknown type")),
            };
            let at = |part: &Value, size: usize| -> Result<usize> {
                let view = part["bufferView"].as_u64().unwrap_or(u64::MAX) as usize;
                let view = self
                    .views
                    .get(view)
                    .ok_or_else(|| invalid(index, "has a sparse part without a buffer view"))?;
                let start = (view["byteOffset"].as_u64().unwrap_or(0) as usize)
                    .checked_add(part["byteOffset"].as_u64().unwrap_or(0) as usize)
                    .ok_or_else(past)?;
                let end = size
                    .checked_mul(n)
                    .and_then(|e| e.checked_add(start))
                    .ok_or_else(past)?;
                if end > self.bin.len() {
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
                source.sparse.insert(i, values_at + s * element);
            }
        }
        Ok(source)
    }
}

/// Where an accessor's elements are read from: the first one's byte in its view (none: all
/// zeros), the bytes from one to the next, and the elements its sparse part replaces.
struct Source {
    offset: Option<usize>,
    stride: usize,
    sparse: HashMap<usize, usize>,
}

/// The error for accessor `index`.
fn invalid(index: usize, what: &str) -> Error {
    Error::Mismatch(format!("glTF accessor {index} {what}"))
}
