//! One glTF primitive → triangle-list vertex arrays, with every accessor
//! checked before the `gltf` crate's reader touches it (type, count, bounds),
//! every float checked finite, and flat normals computed where NORMAL is missing.

use std::path::Path;

use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use super::limits::{MAX_INDICES, MAX_VERTICES};
use crate::error::{Error, Result};

/// Vertex arrays of one primitive, triangle list.
#[derive(Clone, Debug)]
pub(crate) struct Primitive {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub colors: Option<Vec<[f32; 4]>>,
    pub texcoords: Option<Vec<[f32; 2]>>,
    pub indices: Vec<u32>,
}

/// Reads a primitive. `tex_coord` is the TEXCOORD set its material's base
/// color texture uses, if it has one. `field` is `meshes[i].primitives[j]`.
pub(crate) fn read(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    tex_coord: Option<u32>,
    file: &Path,
    field: &str,
) -> Result<Primitive> {
    let err = |f: String, reason: String| Error::scene(file, f, reason);
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        return Err(err(
            format!("{field}.mode"),
            format!("{mode:?} primitives are not supported (only TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN)"),
        ));
    }
    let attr = |name: &str| format!("{field}.attributes.{name}");
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));

    let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| {
        err(
            attr("POSITION"),
            "missing: a primitive needs positions".into(),
        )
    })?;
    let n = pos_acc.count();
    if n > MAX_VERTICES {
        return Err(err(
            attr("POSITION"),
            format!(
                "accessors[{}] has {n} vertices, above the limit of {MAX_VERTICES}",
                pos_acc.index()
            ),
        ));
    }
    check(
        &pos_acc,
        buffers,
        &[Dimensions::Vec3],
        &[DataType::F32],
        false,
        file,
        &attr("POSITION"),
    )?;
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| err(attr("POSITION"), "cannot read the accessor data".into()))?
        .collect();
    finite(&positions, file, &attr("POSITION"))?;

    let normals = match prim.get(&Semantic::Normals) {
        Some(acc) => {
            check(
                &acc,
                buffers,
                &[Dimensions::Vec3],
                &[DataType::F32],
                false,
                file,
                &attr("NORMAL"),
            )?;
            same_count(acc.count(), n, file, &attr("NORMAL"))?;
            let v: Vec<[f32; 3]> = reader
                .read_normals()
                .ok_or_else(|| err(attr("NORMAL"), "cannot read the accessor data".into()))?
                .collect();
            finite(&v, file, &attr("NORMAL"))?;
            if let Some(k) = v.iter().position(|x| x.iter().all(|c| *c == 0.0)) {
                return Err(err(
                    format!("{}[{k}]", attr("NORMAL")),
                    "is the zero vector".into(),
                ));
            }
            Some(v)
        }
        None => None,
    };

    let colors = match prim.get(&Semantic::Colors(0)) {
        Some(acc) => {
            let dims = [Dimensions::Vec3, Dimensions::Vec4];
            let types = [DataType::F32, DataType::U8, DataType::U16];
            check(&acc, buffers, &dims, &types, true, file, &attr("COLOR_0"))?;
            same_count(acc.count(), n, file, &attr("COLOR_0"))?;
            let v: Vec<[f32; 4]> = reader
                .read_colors(0)
                .ok_or_else(|| err(attr("COLOR_0"), "cannot read the accessor data".into()))?
                .into_rgba_f32()
                .collect();
            finite(&v, file, &attr("COLOR_0"))?;
            Some(v)
        }
        None => None,
    };

    let texcoords = match tex_coord {
        Some(set) => {
            let name = format!("TEXCOORD_{set}");
            let acc = prim.get(&Semantic::TexCoords(set)).ok_or_else(|| {
                err(
                    attr(&name),
                    "missing: the material's baseColorTexture uses this set".into(),
                )
            })?;
            let types = [DataType::F32, DataType::U8, DataType::U16];
            check(
                &acc,
                buffers,
                &[Dimensions::Vec2],
                &types,
                true,
                file,
                &attr(&name),
            )?;
            same_count(acc.count(), n, file, &attr(&name))?;
            let v: Vec<[f32; 2]> = reader
                .read_tex_coords(set)
                .ok_or_else(|| err(attr(&name), "cannot read the accessor data".into()))?
                .into_f32()
                .collect();
            finite(&v, file, &attr(&name))?;
            Some(v)
        }
        None => None,
    };

    let raw: Vec<u32> = match prim.indices() {
        Some(acc) => {
            let f = format!("{field}.indices");
            if acc.count() > MAX_INDICES {
                return Err(err(
                    f,
                    format!(
                        "accessors[{}] has {} indices, above the limit of {MAX_INDICES}",
                        acc.index(),
                        acc.count()
                    ),
                ));
            }
            let types = [DataType::U8, DataType::U16, DataType::U32];
            check(
                &acc,
                buffers,
                &[Dimensions::Scalar],
                &types,
                false,
                file,
                &f,
            )?;
            let v: Vec<u32> = reader
                .read_indices()
                .ok_or_else(|| err(f.clone(), "cannot read the accessor data".into()))?
                .into_u32()
                .collect();
            if let Some(k) = v.iter().position(|&i| i as usize >= n) {
                return Err(err(
                    format!("{f}[{k}]"),
                    format!("{} is out of range ({n} vertices)", v[k]),
                ));
            }
            v
        }
        None => (0..n as u32).collect(),
    };
    // Strips and fans become lists of 3 (k - 2) indices; checked before converting.
    let list_len = match mode {
        Mode::Triangles => raw.len(),
        _ => raw.len().saturating_sub(2).saturating_mul(3),
    };
    let list_field = || {
        if prim.indices().is_some() {
            format!("{field}.indices")
        } else {
            attr("POSITION")
        }
    };
    if list_len > MAX_INDICES {
        return Err(err(
            list_field(),
            format!("the {mode:?} primitive becomes {list_len} triangle-list indices, above the limit of {MAX_INDICES}"),
        ));
    }
    // Flat normals give every index its own vertex.
    if normals.is_none() && list_len > MAX_VERTICES {
        return Err(err(
            list_field(),
            format!("without NORMAL, flat shading gives {list_len} vertices, above the limit of {MAX_VERTICES}"),
        ));
    }
    let indices = to_list(mode, &raw).ok_or_else(|| {
        err(
            list_field(),
            format!(
                "{} vertices do not make whole {mode:?} triangles",
                raw.len()
            ),
        )
    })?;

    Ok(match normals {
        Some(normals) => Primitive {
            positions,
            normals,
            colors,
            texcoords,
            indices,
        },
        None => flat(
            &positions,
            colors.as_deref(),
            texcoords.as_deref(),
            &indices,
        ),
    })
}

/// The (vertex, triangle-list index) counts a primitive declares, from the
/// accessor counts alone (nothing is read): strips and fans count 3 (k − 2)
/// indices, and without NORMAL every index gets its own vertex (flat normals).
pub(crate) fn declared_size(prim: &gltf::Primitive) -> (usize, usize) {
    let n = prim.get(&Semantic::Positions).map_or(0, |a| a.count());
    let k = prim.indices().map_or(n, |a| a.count());
    let list = match prim.mode() {
        Mode::Triangles => k,
        _ => k.saturating_sub(2).saturating_mul(3),
    };
    let vertices = if prim.get(&Semantic::Normals).is_some() {
        n
    } else {
        list
    };
    (vertices, list)
}

/// Checks an accessor before reading it, so the reader can neither panic nor
/// read out of bounds.
fn check(
    acc: &gltf::Accessor,
    buffers: &[Vec<u8>],
    dims: &[Dimensions],
    types: &[DataType],
    normalized_ints: bool,
    file: &Path,
    field: &str,
) -> Result<()> {
    let err = |reason: String| Error::scene(file, field, reason);
    let what = format!("accessors[{}]", acc.index());
    if !dims.contains(&acc.dimensions()) || !types.contains(&acc.data_type()) {
        return Err(err(format!(
            "{what} is {:?} {:?}; expected one of {dims:?} with one of {types:?}",
            acc.dimensions(),
            acc.data_type()
        )));
    }
    if normalized_ints && acc.data_type() != DataType::F32 && !acc.normalized() {
        return Err(err(format!(
            "{what}: integer components must be normalized"
        )));
    }
    if acc.count() == 0 {
        return Err(err(format!("{what} has count 0")));
    }
    let elem = acc.size();
    let span =
        |view: &gltf::buffer::View, offset: usize, count: usize, elem: usize| -> Result<()> {
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(err(format!(
                    "bufferViews[{}]: byteStride {stride} < element size {elem}",
                    view.index()
                )));
            }
            // Checked: counts and offsets come from the file.
            let end = stride
                .checked_mul(count - 1)
                .and_then(|x| x.checked_add(offset))
                .and_then(|x| x.checked_add(elem));
            let view_end = view.offset().checked_add(view.length());
            let buf_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
            if end.is_none_or(|e| e > view.length()) || view_end.is_none_or(|e| e > buf_len) {
                return Err(err(format!(
                    "{what}: data runs past the end of bufferViews[{}] or its buffer",
                    view.index()
                )));
            }
            Ok(())
        };
    match acc.view() {
        Some(view) => span(&view, acc.offset(), acc.count(), elem)?,
        None if acc.sparse().is_none() => {
            return Err(err(format!(
                "{what} has neither a bufferView nor sparse data"
            )));
        }
        None => {}
    }
    if let Some(sparse) = acc.sparse() {
        let count = sparse.count();
        if count == 0 || count > acc.count() {
            return Err(err(format!(
                "{what}.sparse.count {count} is 0 or above the accessor count"
            )));
        }
        let idx = sparse.indices();
        span(&idx.view(), idx.offset(), count, idx.index_type().size())?;
        let vals = sparse.values();
        span(&vals.view(), vals.offset(), count, elem)?;
    }
    Ok(())
}

fn same_count(count: usize, n: usize, file: &Path, field: &str) -> Result<()> {
    if count != n {
        return Err(Error::scene(
            file,
            field,
            format!("has {count} elements but POSITION has {n}"),
        ));
    }
    Ok(())
}

fn finite<const N: usize>(v: &[[f32; N]], file: &Path, field: &str) -> Result<()> {
    match v.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
        Some(k) => Err(Error::scene(
            file,
            format!("{field}[{k}]"),
            format!("{:?} is not finite", v[k]),
        )),
        None => Ok(()),
    }
}

/// Triangle list from strip/fan/list indices (glTF winding rules), or `None`
/// when a list does not hold whole triangles or a strip/fan has under 3 vertices.
fn to_list(mode: Mode, raw: &[u32]) -> Option<Vec<u32>> {
    match mode {
        Mode::Triangles if raw.len().is_multiple_of(3) => Some(raw.to_vec()),
        Mode::TriangleStrip if raw.len() >= 3 => Some(
            (0..raw.len() - 2)
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [raw[i], raw[i + 1], raw[i + 2]]
                    } else {
                        [raw[i + 1], raw[i], raw[i + 2]]
                    }
                })
                .collect(),
        ),
        Mode::TriangleFan if raw.len() >= 3 => Some(
            (0..raw.len() - 2)
                .flat_map(|i| [raw[i + 1], raw[i + 2], raw[0]])
                .collect(),
        ),
        _ => None,
    }
}

/// Flat normals (glTF: "client implementations must calculate flat normals"):
/// every triangle gets its own three vertices carrying its face normal,
/// computed in f64. A degenerate (zero-area) triangle, which rasterizes to
/// nothing, gets (0, 0, 1).
fn flat(
    positions: &[[f32; 3]],
    colors: Option<&[[f32; 4]]>,
    texcoords: Option<&[[f32; 2]]>,
    indices: &[u32],
) -> Primitive {
    let mut p = Primitive {
        positions: Vec::with_capacity(indices.len()),
        normals: Vec::with_capacity(indices.len()),
        colors: colors.map(|_| Vec::with_capacity(indices.len())),
        texcoords: texcoords.map(|_| Vec::with_capacity(indices.len())),
        indices: (0..indices.len() as u32).collect(),
    };
    for tri in indices.chunks_exact(3) {
        let v: Vec<glam::DVec3> = tri
            .iter()
            .map(|&i| glam::DVec3::from(positions[i as usize].map(f64::from)))
            .collect();
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let n = if n.length_squared() > 0.0 {
            n.normalize()
        } else {
            glam::DVec3::Z
        };
        let n = n.as_vec3().to_array();
        for &i in tri {
            p.positions.push(positions[i as usize]);
            p.normals.push(n);
            if let (Some(out), Some(c)) = (p.colors.as_mut(), colors) {
                out.push(c[i as usize]);
            }
            if let (Some(out), Some(t)) = (p.texcoords.as_mut(), texcoords) {
                out.push(t[i as usize]);
            }
        }
    }
    p
}
