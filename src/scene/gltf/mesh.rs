//! One glTF primitive → vertex arrays and a list of triangles, lines or
//! points, with every accessor checked before the `gltf` crate's reader
//! touches it (type, count, bounds), every float checked finite, morph
//! targets applied with a node's weights, and flat normals computed where a
//! triangle primitive has no NORMAL (points and lines get GL's current
//! normal, (0, 0, 1)).

use std::path::Path;

use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use super::materials::TexCoords;
use crate::error::{Error, Result};
use crate::scene::limits::{MAX_INDICES, MAX_VERTICES};
use crate::scene::Topology;

/// Vertex arrays of one primitive and the list its indices make.
#[derive(Clone, Debug)]
pub(crate) struct Primitive {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub colors: Option<Vec<[f32; 4]>>,
    pub texcoords: Option<Vec<[f32; 2]>>,
    pub topology: Topology,
    pub indices: Vec<u32>,
}

/// One primitive as read, before a node's morph weights apply: indexed
/// vertex arrays (NORMAL as given, if given) and its morph targets.
#[derive(Clone, Debug)]
pub(crate) struct Source {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    colors: Option<Vec<[f32; 4]>>,
    texcoords: Option<Vec<[f32; 2]>>,
    topology: Topology,
    indices: Vec<u32>,
    /// Per morph target: its POSITION and NORMAL displacements, if given.
    pub targets: Vec<Target>,
    /// Per JOINTS_n / WEIGHTS_n set: each vertex's four joints and weights.
    pub influences: Vec<Influences>,
}

/// One JOINTS_n / WEIGHTS_n pair: per vertex, four joint indices (into the
/// skin's `joints`) and their weights.
#[derive(Clone, Debug)]
pub(crate) struct Influences {
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
}

impl Source {
    /// The largest joint index of any vertex with a nonzero weight, and the
    /// JOINTS_n set holding it (`None`: no JOINTS_n).
    pub fn max_joint(&self) -> Option<(u16, usize)> {
        self.influences
            .iter()
            .enumerate()
            .flat_map(|(n, s)| {
                s.joints
                    .iter()
                    .zip(&s.weights)
                    .flat_map(move |(j, w)| (0..4).filter(|&c| w[c] != 0.0).map(move |c| (j[c], n)))
            })
            .max()
    }

    fn skin(
        &self,
        joints: &[glam::DMat4],
        positions: &mut [[f32; 3]],
        mut normals: Option<&mut Vec<[f32; 3]>>,
    ) -> Vec<bool> {
        use glam::{DMat3, DMat4, DVec3};
        let mut mirrored = vec![false; positions.len()];
        for (k, p) in positions.iter_mut().enumerate() {
            let mut m = DMat4::ZERO;
            let mut sum = 0.0;
            for set in &self.influences {
                for c in 0..4 {
                    let w = f64::from(set.weights[k][c]);
                    if w != 0.0 {
                        m += joints[set.joints[k][c] as usize] * w;
                        sum += w;
                    }
                }
            }
            // A vertex no joint moves stays where it is.
            let m = if sum > 0.0 {
                m * (1.0 / sum)
            } else {
                DMat4::IDENTITY
            };
            *p = m
                .transform_point3(DVec3::from(p.map(f64::from)))
                .as_vec3()
                .to_array();
            mirrored[k] = DMat3::from_mat4(m).determinant() < 0.0;
            if let Some(ns) = normals.as_deref_mut() {
                // The cofactor matrix is det · M⁻ᵀ: its sign is corrected so
                // that a mirroring skin keeps normals on their side (as the
                // G-buffer pass's normal matrix does).
                let a = DMat3::from_mat4(m);
                let cofactor = DMat3::from_cols(
                    a.y_axis.cross(a.z_axis),
                    a.z_axis.cross(a.x_axis),
                    a.x_axis.cross(a.y_axis),
                );
                let sign = if a.determinant() < 0.0 { -1.0 } else { 1.0 };
                let n = sign * (cofactor * DVec3::from(ns[k].map(f64::from)));
                if n.length_squared() > 0.0 && n.is_finite() {
                    ns[k] = n.normalize().as_vec3().to_array();
                }
            }
        }
        mirrored
    }
}

/// A morph target's displacements (one per vertex).
#[derive(Clone, Debug)]
pub(crate) struct Target {
    positions: Option<Vec<[f32; 3]>>,
    normals: Option<Vec<[f32; 3]>>,
}

impl Source {
    /// The primitive with morph `weights` applied (one per target; none or
    /// all zero: the base shape): positions and normals displaced in f64,
    /// normals renormalized (a normal the weights cancel keeps its base
    /// direction). Without NORMAL, flat normals are computed from the
    /// displaced positions.
    ///
    /// With `skin` (the joint matrices of the node's skin: each joint's
    /// global transform times its inverse bind matrix), each vertex is then
    /// moved by the weighted sum of its joints' matrices (linear blend
    /// skinning, in f64; the weights are divided by their sum), normals by
    /// that sum's cofactor matrix, into world space. Every joint index must
    /// be below `skin.len()` ([`Source::max_joint`]).
    pub fn instance(&self, weights: &[f64], skin: Option<&[glam::DMat4]>) -> Primitive {
        let active: Vec<(f64, &Target)> = weights
            .iter()
            .zip(&self.targets)
            .filter(|(w, _)| **w != 0.0)
            .map(|(w, t)| (*w, t))
            .collect();
        let mut positions = self.positions.clone();
        let mut normals = self.normals.clone();
        if !active.is_empty() {
            for (k, p) in positions.iter_mut().enumerate() {
                let mut v = glam::DVec3::from(p.map(f64::from));
                for (w, t) in &active {
                    if let Some(d) = &t.positions {
                        v += *w * glam::DVec3::from(d[k].map(f64::from));
                    }
                }
                *p = v.as_vec3().to_array();
            }
            if let Some(ns) = normals.as_mut() {
                for (k, n) in ns.iter_mut().enumerate() {
                    let base = glam::DVec3::from(n.map(f64::from));
                    let mut v = base;
                    for (w, t) in &active {
                        if let Some(d) = &t.normals {
                            v += *w * glam::DVec3::from(d[k].map(f64::from));
                        }
                    }
                    let v = if v.length_squared() > 0.0 && v.is_finite() {
                        v
                    } else {
                        base
                    };
                    *n = v.normalize().as_vec3().to_array();
                }
            }
        }
        let mut normals = match (normals, self.topology) {
            (Some(n), _) => Some(n),
            // GL's current normal, which a glTF does not set: (0, 0, 1) in
            // object space (skinned like any normal).
            (None, Topology::Points | Topology::Lines) => {
                Some(vec![[0.0, 0.0, 1.0]; positions.len()])
            }
            (None, Topology::Triangles) => None,
        };
        let mut indices = self.indices.clone();
        if let Some(joints) = skin {
            let mirrored = self.skin(joints, &mut positions, normals.as_mut());
            // A triangle that the skin mirrors (at its first corner) would
            // turn its back to the side its normals face: it is re-wound,
            // as a mirroring node transform re-winds a whole mesh.
            if self.topology == Topology::Triangles {
                for t in indices.chunks_exact_mut(3) {
                    if mirrored[t[0] as usize] {
                        t.swap(1, 2);
                    }
                }
            }
        }
        match normals {
            Some(normals) => Primitive {
                positions,
                normals,
                colors: self.colors.clone(),
                texcoords: self.texcoords.clone(),
                topology: self.topology,
                indices,
            },
            None => flat(
                &positions,
                self.colors.as_deref(),
                self.texcoords.as_deref(),
                &indices,
            ),
        }
    }
}

/// Reads a primitive. `tex_coord`: the TEXCOORD set its material's base
/// color texture uses and its KHR_texture_transform, if it has one. `field`
/// is `meshes[i].primitives[j]`.
pub(crate) fn read(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    tex_coord: Option<TexCoords>,
    file: &Path,
    field: &str,
) -> Result<Source> {
    let p = Prim {
        prim,
        buffers,
        file,
        field,
    };
    let mode = p.prim.mode();
    let positions = p.positions()?;
    let n = positions.len();
    let normals = p.normals(n)?;
    let colors = p.colors(n)?;
    let texcoords = tex_coord.map(|t| p.texcoords(t, n)).transpose()?;
    let raw = p.indices(n)?;
    let (topology, indices) = p.list(mode, &raw, normals.is_none())?;
    let targets = p.targets(n)?;
    let influences = p.influences(n)?;
    Ok(Source {
        positions,
        normals,
        colors,
        texcoords,
        topology,
        indices,
        targets,
        influences,
    })
}

/// One primitive being read, with what every step's messages name.
struct Prim<'a> {
    prim: &'a gltf::Primitive<'a>,
    buffers: &'a [Vec<u8>],
    file: &'a Path,
    /// `meshes[i].primitives[j]`.
    field: &'a str,
}

impl<'a> Prim<'a> {
    fn err(&self, f: String, reason: String) -> Error {
        Error::scene(self.file, f, reason)
    }

    /// `meshes[i].primitives[j].attributes.NAME`.
    fn attr(&self, name: &str) -> String {
        format!("{}.attributes.{name}", self.field)
    }

    fn reader(
        &self,
    ) -> gltf::mesh::Reader<'a, 'a, impl Fn(gltf::Buffer<'a>) -> Option<&'a [u8]> + Clone> {
        let buffers = self.buffers;
        self.prim
            .reader(move |b| buffers.get(b.index()).map(Vec::as_slice))
    }

    fn unreadable(&self, f: String) -> Error {
        self.err(f, "cannot read the accessor data".into())
    }

    /// POSITION: required, at most [`MAX_VERTICES`], finite.
    fn positions(&self) -> Result<Vec<[f32; 3]>> {
        let f = self.attr("POSITION");
        let acc = self
            .prim
            .get(&Semantic::Positions)
            .ok_or_else(|| self.err(f.clone(), "missing: a primitive needs positions".into()))?;
        let n = acc.count();
        if n > MAX_VERTICES {
            return Err(self.err(
                f,
                format!(
                    "accessors[{}] has {n} vertices, above the limit of {MAX_VERTICES}",
                    acc.index()
                ),
            ));
        }
        let (dims, types) = (&[Dimensions::Vec3], &[DataType::F32]);
        check(&acc, self.buffers, dims, types, false, self.file, &f)?;
        let v: Vec<[f32; 3]> = self
            .reader()
            .read_positions()
            .ok_or_else(|| self.unreadable(f.clone()))?
            .collect();
        finite(&v, self.file, &f)?;
        Ok(v)
    }

    /// NORMAL, if present: `n` finite non-zero vectors.
    fn normals(&self, n: usize) -> Result<Option<Vec<[f32; 3]>>> {
        let Some(acc) = self.prim.get(&Semantic::Normals) else {
            return Ok(None);
        };
        let f = self.attr("NORMAL");
        let (dims, types) = (&[Dimensions::Vec3], &[DataType::F32]);
        check(&acc, self.buffers, dims, types, false, self.file, &f)?;
        same_count(acc.count(), n, self.file, &f)?;
        let v: Vec<[f32; 3]> = self
            .reader()
            .read_normals()
            .ok_or_else(|| self.unreadable(f.clone()))?
            .collect();
        finite(&v, self.file, &f)?;
        if let Some(k) = v.iter().position(|x| x.iter().all(|c| *c == 0.0)) {
            return Err(self.err(format!("{f}[{k}]"), "is the zero vector".into()));
        }
        Ok(Some(v))
    }

    /// COLOR_0, if present, as linear RGBA.
    fn colors(&self, n: usize) -> Result<Option<Vec<[f32; 4]>>> {
        let Some(acc) = self.prim.get(&Semantic::Colors(0)) else {
            return Ok(None);
        };
        let f = self.attr("COLOR_0");
        let dims = [Dimensions::Vec3, Dimensions::Vec4];
        let types = [DataType::F32, DataType::U8, DataType::U16];
        check(&acc, self.buffers, &dims, &types, true, self.file, &f)?;
        same_count(acc.count(), n, self.file, &f)?;
        let v: Vec<[f32; 4]> = self
            .reader()
            .read_colors(0)
            .ok_or_else(|| self.unreadable(f.clone()))?
            .into_rgba_f32()
            .collect();
        finite(&v, self.file, &f)?;
        Ok(Some(v))
    }

    /// JOINTS_n and WEIGHTS_n, n = 0, 1, ... while both are given (`n`
    /// vertices each; joints u8 or u16, weights float or normalized u8/u16,
    /// finite and not negative).
    fn influences(&self, n: usize) -> Result<Vec<Influences>> {
        let mut out = Vec::new();
        for set in 0u32.. {
            let joints = self.prim.get(&Semantic::Joints(set));
            let weights = self.prim.get(&Semantic::Weights(set));
            let (jf, wf) = (
                self.attr(&format!("JOINTS_{set}")),
                self.attr(&format!("WEIGHTS_{set}")),
            );
            let (joints, weights) = match (joints, weights) {
                (None, None) => break,
                (Some(_), None) => {
                    return Err(self.err(wf, "missing: JOINTS_n needs its WEIGHTS_n".into()))
                }
                (None, Some(_)) => {
                    return Err(self.err(jf, "missing: WEIGHTS_n needs its JOINTS_n".into()))
                }
                (Some(j), Some(w)) => (j, w),
            };
            if (set as usize + 1).saturating_mul(n) > MAX_VERTICES {
                return Err(self.err(
                    jf,
                    format!("{} JOINTS_n sets of {n} vertices exceed the limit of {MAX_VERTICES} vertices", set + 1),
                ));
            }
            let vec4 = [Dimensions::Vec4];
            check(
                &joints,
                self.buffers,
                &vec4,
                &[DataType::U8, DataType::U16],
                false,
                self.file,
                &jf,
            )?;
            same_count(joints.count(), n, self.file, &jf)?;
            let wtypes = [DataType::F32, DataType::U8, DataType::U16];
            check(&weights, self.buffers, &vec4, &wtypes, true, self.file, &wf)?;
            same_count(weights.count(), n, self.file, &wf)?;
            let j: Vec<[u16; 4]> = self
                .reader()
                .read_joints(set)
                .ok_or_else(|| self.unreadable(jf.clone()))?
                .into_u16()
                .collect();
            let w: Vec<[f32; 4]> = self
                .reader()
                .read_weights(set)
                .ok_or_else(|| self.unreadable(wf.clone()))?
                .into_f32()
                .collect();
            finite(&w, self.file, &wf)?;
            if let Some(k) = w.iter().position(|x| x.iter().any(|c| *c < 0.0)) {
                return Err(self.err(
                    format!("{wf}[{k}]"),
                    format!("{:?} has a negative weight", w[k]),
                ));
            }
            out.push(Influences {
                joints: j,
                weights: w,
            });
        }
        Ok(out)
    }

    /// The morph targets' POSITION and NORMAL displacements (`n` each,
    /// finite; TANGENT is not used).
    fn targets(&self, n: usize) -> Result<Vec<Target>> {
        let targets = self.prim.morph_targets().len();
        // Each target's arrays are read into memory of their own: the
        // vertices of all of them count against the per-file cap.
        if targets.saturating_mul(n) > MAX_VERTICES {
            return Err(self.err(
                format!("{}.targets", self.field),
                format!("{targets} morph targets of {n} vertices exceed the limit of {MAX_VERTICES} vertices"),
            ));
        }
        let mut out = Vec::new();
        for (k, target) in self.prim.morph_targets().enumerate() {
            let read = |name: &str, acc: Option<gltf::Accessor>| -> Result<Option<Vec<[f32; 3]>>> {
                let Some(acc) = acc else { return Ok(None) };
                let f = format!("{}.targets[{k}].{name}", self.field);
                let (dims, types) = (&[Dimensions::Vec3], &[DataType::F32]);
                // Checked before the reader is built: it assumes the type,
                // a nonzero count and data in bounds.
                check(&acc, self.buffers, dims, types, false, self.file, &f)?;
                same_count(acc.count(), n, self.file, &f)?;
                let buffers = self.buffers;
                let v: Vec<[f32; 3]> = gltf::accessor::Iter::new(acc, |b: gltf::Buffer| {
                    buffers.get(b.index()).map(Vec::as_slice)
                })
                .ok_or_else(|| self.unreadable(f.clone()))?
                .collect();
                finite(&v, self.file, &f)?;
                Ok(Some(v))
            };
            out.push(Target {
                positions: read("POSITION", target.positions())?,
                normals: read("NORMAL", target.normals())?,
            });
        }
        Ok(out)
    }

    /// TEXCOORD_`t.set`, which the material's base color texture needs,
    /// through its KHR_texture_transform.
    fn texcoords(&self, t: TexCoords, n: usize) -> Result<Vec<[f32; 2]>> {
        let set = t.set;
        let f = self.attr(&format!("TEXCOORD_{set}"));
        let acc = self.prim.get(&Semantic::TexCoords(set)).ok_or_else(|| {
            self.err(
                f.clone(),
                "missing: the material's baseColorTexture uses this set".into(),
            )
        })?;
        let types = [DataType::F32, DataType::U8, DataType::U16];
        check(
            &acc,
            self.buffers,
            &[Dimensions::Vec2],
            &types,
            true,
            self.file,
            &f,
        )?;
        same_count(acc.count(), n, self.file, &f)?;
        let v: Vec<[f32; 2]> = self
            .reader()
            .read_tex_coords(set)
            .ok_or_else(|| self.unreadable(f.clone()))?
            .into_f32()
            .collect();
        finite(&v, self.file, &f)?;
        if t.transform.is_some() {
            let v: Vec<[f32; 2]> = v.iter().map(|uv| t.apply(*uv)).collect();
            let tf = format!("{f} (through KHR_texture_transform)");
            finite(&v, self.file, &tf)?;
            return Ok(v);
        }
        Ok(v)
    }

    /// The indices as given (absent: 0..n), each below `n`.
    fn indices(&self, n: usize) -> Result<Vec<u32>> {
        let Some(acc) = self.prim.indices() else {
            return Ok((0..n as u32).collect());
        };
        let f = format!("{}.indices", self.field);
        if acc.count() > MAX_INDICES {
            return Err(self.err(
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
            self.buffers,
            &[Dimensions::Scalar],
            &types,
            false,
            self.file,
            &f,
        )?;
        let v: Vec<u32> = self
            .reader()
            .read_indices()
            .ok_or_else(|| self.unreadable(f.clone()))?
            .into_u32()
            .collect();
        if let Some(k) = v.iter().position(|&i| i as usize >= n) {
            return Err(self.err(
                format!("{f}[{k}]"),
                format!("{} is out of range ({n} vertices)", v[k]),
            ));
        }
        Ok(v)
    }

    /// The list the indices make: strips and fans become triangle lists of
    /// 3 (k - 2) indices, line strips and loops line lists of 2 (k - 1) and
    /// 2 k; the caps are checked before converting (`flat`: no NORMAL, so a
    /// triangle list gets one vertex per index).
    fn list(&self, mode: Mode, raw: &[u32], flat: bool) -> Result<(Topology, Vec<u32>)> {
        let list_len = list_len(mode, raw.len());
        let flat = flat && topology(mode) == Topology::Triangles;
        let list_field = || {
            if self.prim.indices().is_some() {
                format!("{}.indices", self.field)
            } else {
                self.attr("POSITION")
            }
        };
        if list_len > MAX_INDICES {
            return Err(self.err(
                list_field(),
                format!("the {mode:?} primitive becomes {list_len} list indices, above the limit of {MAX_INDICES}"),
            ));
        }
        // Flat normals give every index its own vertex.
        if flat && list_len > MAX_VERTICES {
            return Err(self.err(
                list_field(),
                format!("without NORMAL, flat shading gives {list_len} vertices, above the limit of {MAX_VERTICES}"),
            ));
        }
        let what = match topology(mode) {
            Topology::Triangles => "triangles",
            Topology::Lines => "lines",
            Topology::Points => "points",
        };
        to_list(mode, raw)
            .map(|l| (topology(mode), l))
            .ok_or_else(|| {
                self.err(
                    list_field(),
                    format!("{} vertices do not make whole {mode:?} {what}", raw.len()),
                )
            })
    }
}

/// What a glTF mode draws.
fn topology(mode: Mode) -> Topology {
    match mode {
        Mode::Points => Topology::Points,
        Mode::Lines | Mode::LineStrip | Mode::LineLoop => Topology::Lines,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => Topology::Triangles,
    }
}

/// The list indices `k` indices of `mode` become.
fn list_len(mode: Mode, k: usize) -> usize {
    match mode {
        Mode::Points | Mode::Lines | Mode::Triangles => k,
        Mode::LineStrip => k.saturating_sub(1).saturating_mul(2),
        Mode::LineLoop => k.saturating_mul(2),
        Mode::TriangleStrip | Mode::TriangleFan => k.saturating_sub(2).saturating_mul(3),
    }
}

/// The (vertex, list index) counts a primitive declares, from the accessor
/// counts alone (nothing is read): strips, fans and loops count their list
/// indices, and a triangle primitive without NORMAL gives every index its
/// own vertex (flat normals).
pub(crate) fn declared_size(prim: &gltf::Primitive) -> (usize, usize) {
    let n = prim.get(&Semantic::Positions).map_or(0, |a| a.count());
    let k = prim.indices().map_or(n, |a| a.count());
    let list = list_len(prim.mode(), k);
    let flat =
        prim.get(&Semantic::Normals).is_none() && topology(prim.mode()) == Topology::Triangles;
    (if flat { list } else { n }, list)
}

/// Checks an accessor before reading it, so the reader can neither panic nor
/// read out of bounds.
pub(crate) fn check(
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

/// The list of triangles, lines or points from the indices of `mode` (glTF
/// winding rules for strips and fans), or `None` when a list does not hold
/// whole triangles or lines, a strip or fan has under 3 vertices, a line strip
/// or loop under 2, or a point list none.
fn to_list(mode: Mode, raw: &[u32]) -> Option<Vec<u32>> {
    match mode {
        Mode::Points if !raw.is_empty() => Some(raw.to_vec()),
        Mode::Lines if raw.len().is_multiple_of(2) && !raw.is_empty() => Some(raw.to_vec()),
        Mode::LineStrip if raw.len() >= 2 => {
            Some(raw.windows(2).flat_map(|w| [w[0], w[1]]).collect())
        }
        Mode::LineLoop if raw.len() >= 2 => Some(
            (0..raw.len())
                .flat_map(|i| [raw[i], raw[(i + 1) % raw.len()]])
                .collect(),
        ),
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
        topology: Topology::Triangles,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One counter-clockwise triangle in z = 0 (normal +Z), weighted fully
    /// to joint 0.
    fn triangle(normals: bool) -> Source {
        Source {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            normals: normals.then(|| vec![[0.0, 0.0, 1.0]; 3]),
            colors: None,
            texcoords: None,
            topology: Topology::Triangles,
            indices: vec![0, 1, 2],
            targets: Vec::new(),
            influences: vec![Influences {
                joints: vec![[0; 4]; 3],
                weights: vec![[1.0, 0.0, 0.0, 0.0]; 3],
            }],
        }
    }

    /// The normal of triangle `t`'s winding (counter-clockwise seen from it).
    fn face_normal(p: &Primitive, t: usize) -> glam::DVec3 {
        let v =
            |k: usize| glam::DVec3::from(p.positions[p.indices[3 * t + k] as usize].map(f64::from));
        (v(1) - v(0)).cross(v(2) - v(0)).normalize()
    }

    #[test]
    fn a_mirroring_skin_keeps_normals_and_winding_on_one_side() {
        let mirror = [glam::DMat4::from_scale(glam::DVec3::new(-1.0, 1.0, 1.0))];
        for normals in [true, false] {
            let p = triangle(normals).instance(&[], Some(&mirror));
            assert!(p.positions.contains(&[-1.0, 0.0, 0.0]), "{:?}", p.positions);
            // Mirrored in x, the triangle still faces +Z: its normals say so,
            // and its winding is counter-clockwise seen from +Z.
            assert!(
                p.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]),
                "{:?}",
                p.normals
            );
            assert!(
                face_normal(&p, 0).abs_diff_eq(glam::DVec3::Z, 1e-12),
                "{:?}",
                p.indices
            );
        }
        // Unmirrored, the winding stays as given.
        let turn = [glam::DMat4::from_rotation_z(0.5)];
        assert_eq!(triangle(true).instance(&[], Some(&turn)).indices, [0, 1, 2]);
    }
}
