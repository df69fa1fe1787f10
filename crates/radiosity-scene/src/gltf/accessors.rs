//! A glTF primitive's vertex data, read through the gltf crate's readers once every accessor
//! they will touch has been checked against its buffer view, its type and the vertex count.

use glam::{Vec2, Vec3};
use gltf::Semantic;
use gltf::accessor::{DataType, Dimensions};

use super::GltfFile;

/// A triangle primitive's vertices and the indices that make its triangles.
pub(super) struct PrimitiveData {
    /// `POSITION`, every one finite.
    pub(super) positions: Vec<Vec3>,
    /// `NORMAL`, one per position, if given.
    pub(super) normals: Option<Vec<Vec3>>,
    /// `TEXCOORD_0`, one per position, if given, decoded to floats.
    pub(super) uvs: Option<Vec<Vec2>>,
    /// The indices, each below `positions.len()` (`0..n` for a primitive without them).
    pub(super) indices: Vec<u32>,
}

/// Reads a primitive, or says which accessor is wrong and how.
pub(super) fn read_primitive(
    file: &GltfFile<'_>,
    primitive: &gltf::Primitive<'_>,
) -> Result<PrimitiveData, String> {
    let Some(position) = primitive.get(&Semantic::Positions) else {
        return Err("has no POSITION attribute".to_owned());
    };
    check(
        file,
        &position,
        "POSITION",
        &[(DataType::F32, Dimensions::Vec3)],
    )?;
    let n = position.count();
    let same_count = |a: &gltf::Accessor<'_>, semantic: &str| {
        if a.count() == n {
            Ok(())
        } else {
            Err(format!(
                "accessor {} ({semantic}) has {} elements; POSITION (accessor {}) has {n}",
                a.index(),
                a.count(),
                position.index()
            ))
        }
    };
    let reader = primitive.reader(|b| file.buffers.get(b.index()).map(|d| d.0.as_slice()));
    let no_data = |a: &gltf::Accessor<'_>| format!("accessor {} has no data", a.index());
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| no_data(&position))?
        .map(Vec3::from)
        .collect();
    if positions.len() != n {
        return Err(format!(
            "accessor {} (POSITION) gives {} of its {n} elements",
            position.index(),
            positions.len()
        ));
    }
    if let Some((i, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(format!(
            "accessor {} (POSITION): vertex {i} = {:?} is not finite",
            position.index(),
            p.to_array()
        ));
    }
    let normals = match primitive.get(&Semantic::Normals) {
        None => None,
        Some(a) => {
            check(file, &a, "NORMAL", &[(DataType::F32, Dimensions::Vec3)])?;
            same_count(&a, "NORMAL")?;
            let ns: Vec<Vec3> = reader
                .read_normals()
                .ok_or_else(|| no_data(&a))?
                .map(Vec3::from)
                .collect();
            (ns.len() == n).then_some(ns)
        }
    };
    let uvs = read_tex_coords(file, primitive, 0, n)?;
    let indices = match primitive.indices() {
        None => (0..n as u32).collect(),
        Some(a) => {
            let allowed = [
                (DataType::U8, Dimensions::Scalar),
                (DataType::U16, Dimensions::Scalar),
                (DataType::U32, Dimensions::Scalar),
            ];
            check(file, &a, "indices", &allowed)?;
            let indices: Vec<u32> = reader
                .read_indices()
                .ok_or_else(|| no_data(&a))?
                .into_u32()
                .collect();
            if let Some((k, i)) = indices.iter().enumerate().find(|(_, i)| **i as usize >= n) {
                return Err(format!(
                    "accessor {} (indices): index {i} at {k} is out of range (POSITION has {n} vertices)",
                    a.index()
                ));
            }
            indices
        }
    };
    Ok(PrimitiveData {
        positions,
        normals,
        uvs,
        indices,
    })
}

/// Texture coordinate set `set` of a primitive of `n` vertices, decoded to floats (`None` if
/// it has none), or says which accessor is wrong and how.
pub(super) fn read_tex_coords(
    file: &GltfFile<'_>,
    primitive: &gltf::Primitive<'_>,
    set: u32,
    n: usize,
) -> Result<Option<Vec<Vec2>>, String> {
    let Some(a) = primitive.get(&Semantic::TexCoords(set)) else {
        return Ok(None);
    };
    let semantic = format!("TEXCOORD_{set}");
    let allowed = [
        (DataType::F32, Dimensions::Vec2),
        (DataType::U8, Dimensions::Vec2),
        (DataType::U16, Dimensions::Vec2),
    ];
    check(file, &a, &semantic, &allowed)?;
    if a.data_type() != DataType::F32 && !a.normalized() {
        return Err(format!(
            "accessor {} ({semantic}) holds integers that are not normalized",
            a.index()
        ));
    }
    if a.count() != n {
        return Err(format!(
            "accessor {} ({semantic}) has {} elements; POSITION has {n}",
            a.index(),
            a.count()
        ));
    }
    let reader = primitive.reader(|b| file.buffers.get(b.index()).map(|d| d.0.as_slice()));
    let ts: Vec<Vec2> = reader
        .read_tex_coords(set)
        .ok_or_else(|| format!("accessor {} has no data", a.index()))?
        .into_f32()
        .map(Vec2::from)
        .collect();
    Ok((ts.len() == n).then_some(ts))
}

/// An accessor's type is one of `allowed`, it has elements, and every element it and its
/// sparse part (if any) name lies inside its buffer view, and the view inside its buffer.
fn check(
    file: &GltfFile<'_>,
    accessor: &gltf::Accessor<'_>,
    semantic: &str,
    allowed: &[(DataType, Dimensions)],
) -> Result<(), String> {
    let index = accessor.index();
    let kind = (accessor.data_type(), accessor.dimensions());
    if !allowed.contains(&kind) {
        let expected: Vec<String> = allowed
            .iter()
            .map(|(t, d)| format!("{d:?} of {t:?}"))
            .collect();
        return Err(format!(
            "accessor {index} ({semantic}) holds {:?} of {:?}; expected {}",
            kind.1,
            kind.0,
            expected.join(" or ")
        ));
    }
    let count = accessor.count();
    if count == 0 {
        return Err(format!("accessor {index} ({semantic}) has no elements"));
    }
    let size = accessor.size();
    let fail = |why: String| format!("accessor {index} ({semantic}): {why}");
    if let Some(view) = accessor.view() {
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(fail(format!(
                "buffer view {} has a stride of {stride} bytes, less than an element's {size}",
                view.index()
            )));
        }
        let end = stride
            .checked_mul(count - 1)
            .and_then(|x| x.checked_add(size))
            .and_then(|x| x.checked_add(accessor.offset()));
        check_range(file, &view, end).map_err(fail)?;
    }
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        if n == 0 || n > count {
            return Err(fail(format!(
                "its sparse part has {n} elements, not between 1 and {count}"
            )));
        }
        let indices = sparse.indices();
        let values = sparse.values();
        if indices.view().stride().is_some() || values.view().stride().is_some() {
            return Err(fail(
                "its sparse part's buffer views have a byteStride (the format forbids it)"
                    .to_owned(),
            ));
        }
        let end = n
            .checked_mul(indices.index_type().size())
            .and_then(|x| x.checked_add(indices.offset()));
        check_range(file, &indices.view(), end).map_err(fail)?;
        let end = n
            .checked_mul(size)
            .and_then(|x| x.checked_add(values.offset()));
        check_range(file, &values.view(), end).map_err(fail)?;
    } else if accessor.view().is_none() {
        return Err(fail("it has no buffer view".to_owned()));
    }
    Ok(())
}

/// `end` bytes (from the view's start) fit in the view, and the view in its buffer.
fn check_range(
    file: &GltfFile<'_>,
    view: &gltf::buffer::View<'_>,
    end: Option<usize>,
) -> Result<(), String> {
    let buffer = view.buffer().index();
    let buffer_len = file.buffers.get(buffer).map_or(0, |d| d.0.len());
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > buffer_len) {
        return Err(format!(
            "buffer view {} (bytes {} to {}) runs past the end of buffer {buffer} ({buffer_len} bytes)",
            view.index(),
            view.offset(),
            view.offset().saturating_add(view.length())
        ));
    }
    match end {
        Some(end) if end <= view.length() => Ok(()),
        _ => Err(format!(
            "its elements run past the end of buffer view {} ({} bytes)",
            view.index(),
            view.length()
        )),
    }
}
