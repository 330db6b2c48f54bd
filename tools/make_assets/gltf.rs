//! A minimal glTF 2.0 writer: one external `.bin` buffer, external PNG images,
//! non-interleaved vertex attributes, one primitive per mesh.
//!
//! GL specular and shininess go into `materials[i].extras` as
//! `{"specular": [r, g, b, a], "shininess": n}` (the loader reads them there).

use crate::json::J;
use crate::mesh::Mesh;
use anyhow::Result;
use glam::{DQuat, DVec3};
use std::path::Path;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
/// Sampler constants.
pub const LINEAR: u32 = 9729;
pub const REPEAT: u32 = 10497;
pub const MIRRORED_REPEAT: u32 = 33648;

/// A glTF material with the GL extras.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub base_color: [f32; 4],
    pub emissive: [f32; 3],
    pub specular: [f32; 4],
    pub shininess: f32,
    pub double_sided: bool,
    /// Index of a texture made with [`Gltf::texture`].
    pub texture: Option<usize>,
    /// KHR_texture_transform of the base color texture: offset, rotation
    /// (radians), scale.
    pub texture_transform: Option<([f32; 2], f32, [f32; 2])>,
}

impl Material {
    /// A matte material of the given base color.
    pub fn matte(name: &str, base_color: [f32; 4]) -> Material {
        Material {
            name: name.to_string(),
            base_color,
            emissive: [0.0; 3],
            specular: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
            double_sided: false,
            texture: None,
            texture_transform: None,
        }
    }

    /// Sets GL specular (grey level `ks`) and shininess.
    pub fn shiny(mut self, ks: f32, shininess: f32) -> Material {
        self.specular = [ks, ks, ks, 1.0];
        self.shininess = shininess;
        self
    }
}

/// A morph target: POSITION displacements and optional NORMAL ones.
pub type MorphTarget = (Vec<[f32; 3]>, Option<Vec<[f32; 3]>>);

/// The accessors of one uploaded mesh, reusable by several glTF meshes.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    attributes: [Option<usize>; 4],
    indices: usize,
}

/// A glTF document under construction.
#[derive(Default)]
pub struct Gltf {
    bin: Vec<u8>,
    views: Vec<J>,
    accessors: Vec<J>,
    meshes: Vec<J>,
    materials: Vec<J>,
    nodes: Vec<J>,
    textures: Vec<J>,
    images: Vec<J>,
    samplers: Vec<J>,
    /// `extensionsUsed` (repeats are dropped when written).
    extensions: Vec<&'static str>,
    skins: Vec<J>,
    /// The scene's root nodes (`None`: every node).
    pub roots: Option<Vec<usize>>,
}

impl Gltf {
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let view = J::obj()
            .with("buffer", 0usize)
            .with("byteOffset", self.bin.len())
            .with("byteLength", bytes.len())
            .with("target", target);
        self.bin.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    fn floats<const N: usize>(&mut self, data: &[[f32; N]], kind: &str, bounds: bool) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.view(&bytes, ARRAY_BUFFER);
        let mut acc = J::obj()
            .with("bufferView", view)
            .with("componentType", FLOAT)
            .with("count", data.len())
            .with("type", kind);
        if bounds {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            acc.set("min", lo).set("max", hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn indices(&mut self, indices: &[u32], wide: bool) -> usize {
        let bytes: Vec<u8> = if wide {
            indices.iter().flat_map(|i| i.to_le_bytes()).collect()
        } else {
            indices
                .iter()
                .flat_map(|&i| u16::try_from(i).expect("u16 index").to_le_bytes())
                .collect()
        };
        let view = self.view(&bytes, ELEMENT_ARRAY_BUFFER);
        let ty = if wide { UNSIGNED_INT } else { UNSIGNED_SHORT };
        let acc = J::obj()
            .with("bufferView", view)
            .with("componentType", ty)
            .with("count", indices.len())
            .with("type", "SCALAR");
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// Uploads a mesh's vertex and index data.
    pub fn geometry(&mut self, m: &Mesh) -> Geometry {
        assert_eq!(m.positions.len(), m.normals.len());
        let pos = self.floats(&m.positions, "VEC3", true);
        let nrm = self.floats(&m.normals, "VEC3", false);
        let col = m.colors.as_ref().map(|c| self.floats(c, "VEC4", false));
        let uv = m.uvs.as_ref().map(|t| self.floats(t, "VEC2", false));
        let indices = self.indices(&m.indices, m.wide_indices);
        Geometry {
            attributes: [Some(pos), Some(nrm), col, uv],
            indices,
        }
    }

    /// Adds a material; returns its index.
    pub fn material(&mut self, m: &Material) -> usize {
        let mut pbr = J::obj().with("baseColorFactor", m.base_color);
        if let Some(t) = m.texture {
            let mut info = J::obj().with("index", t);
            if let Some((offset, rotation, scale)) = m.texture_transform {
                let tt = J::obj()
                    .with("offset", offset)
                    .with("rotation", rotation)
                    .with("scale", scale);
                info.set("extensions", J::obj().with("KHR_texture_transform", tt));
                self.extensions.push("KHR_texture_transform");
            }
            pbr.set("baseColorTexture", info);
        }
        pbr.set("metallicFactor", 0.0f32)
            .set("roughnessFactor", 1.0f32);
        let mut j = J::obj()
            .with("name", m.name.as_str())
            .with("pbrMetallicRoughness", pbr);
        if m.emissive != [0.0; 3] {
            j.set("emissiveFactor", m.emissive);
        }
        if m.double_sided {
            j.set("doubleSided", true);
        }
        let extras = J::obj()
            .with("specular", m.specular)
            .with("shininess", m.shininess);
        j.set("extras", extras);
        self.materials.push(j);
        self.materials.len() - 1
    }

    /// Adds a texture reading the PNG at `uri` (relative to the .gltf).
    pub fn texture(&mut self, uri: &str, filter: u32, wrap: [u32; 2]) -> usize {
        self.images
            .push(J::obj().with("uri", uri).with("mimeType", "image/png"));
        self.samplers.push(
            J::obj()
                .with("magFilter", filter)
                .with("minFilter", filter)
                .with("wrapS", wrap[0])
                .with("wrapT", wrap[1]),
        );
        let t = J::obj()
            .with("sampler", self.samplers.len() - 1)
            .with("source", self.images.len() - 1);
        self.textures.push(t);
        self.textures.len() - 1
    }

    /// Adds a one-primitive mesh drawing `g` with material `material`.
    pub fn mesh(&mut self, name: &str, g: Geometry, material: usize) -> usize {
        self.mesh_with_mode(name, g, material, 4)
    }

    /// Uploads `positions` (no normals) and `indices` as one primitive of
    /// glTF `mode` (0 points, 1 lines, 2 line loop, 3 line strip, 4-6
    /// triangles) in a mesh of its own.
    pub fn bare_mesh(
        &mut self,
        name: &str,
        positions: &[[f32; 3]],
        indices: &[u32],
        material: usize,
        mode: u32,
    ) -> usize {
        let pos = self.floats(positions, "VEC3", true);
        let indices = self.indices(indices, false);
        let g = Geometry {
            attributes: [Some(pos), None, None, None],
            indices,
        };
        self.mesh_with_mode(name, g, material, mode)
    }

    /// Adds JOINTS_0 (u16) and WEIGHTS_0 (float) to mesh `mesh`'s primitive.
    pub fn influences(&mut self, mesh: usize, joints: &[[u16; 4]], weights: &[[f32; 4]]) {
        let bytes: Vec<u8> = joints
            .iter()
            .flatten()
            .flat_map(|j| j.to_le_bytes())
            .collect();
        let view = self.view(&bytes, ARRAY_BUFFER);
        self.accessors.push(
            J::obj()
                .with("bufferView", view)
                .with("componentType", UNSIGNED_SHORT)
                .with("count", joints.len())
                .with("type", "VEC4"),
        );
        let j = self.accessors.len() - 1;
        let w = self.floats(weights, "VEC4", false);
        self.with_primitive(mesh, |prim| {
            if let J::Obj(fields) = prim {
                for (k, v) in fields.iter_mut() {
                    if k == "attributes" {
                        v.set("JOINTS_0", j).set("WEIGHTS_0", w);
                    }
                }
            }
        });
    }

    /// Adds a skin: its joints (node indices) and their inverse bind
    /// matrices (column-major); returns its index.
    pub fn skin(&mut self, joints: Vec<usize>, inverse_bind: &[[f32; 16]]) -> usize {
        let acc = self.floats(inverse_bind, "MAT4", false);
        self.skins.push(
            J::obj()
                .with("inverseBindMatrices", acc)
                .with("joints", joints),
        );
        self.skins.len() - 1
    }

    /// Adds a node as given; returns its index.
    pub fn push_node(&mut self, node: J) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    fn with_primitive(&mut self, mesh: usize, f: impl FnOnce(&mut J)) {
        if let J::Obj(fields) = &mut self.meshes[mesh] {
            for (k, v) in fields.iter_mut() {
                if k == "primitives" {
                    if let J::Arr(prims) = v {
                        f(&mut prims[0]);
                        return;
                    }
                }
            }
        }
    }

    /// Adds morph targets (POSITION and, where given, NORMAL displacements,
    /// one pair per target) to mesh `mesh`'s primitive, and the mesh's
    /// default `weights`.
    pub fn morph(&mut self, mesh: usize, targets: &[MorphTarget], weights: &[f32]) {
        let accessors: Vec<J> = targets
            .iter()
            .map(|(p, n)| {
                let mut t = J::obj().with("POSITION", self.floats(p, "VEC3", true));
                if let Some(n) = n {
                    t.set("NORMAL", self.floats(n, "VEC3", false));
                }
                t
            })
            .collect();
        self.with_primitive(mesh, |prim| {
            prim.set("targets", J::Arr(accessors));
        });
        self.meshes[mesh].set("weights", weights.to_vec());
    }

    fn mesh_with_mode(&mut self, name: &str, g: Geometry, material: usize, mode: u32) -> usize {
        let mut attrs = J::obj();
        let names = ["POSITION", "NORMAL", "COLOR_0", "TEXCOORD_0"];
        for (key, acc) in names.iter().zip(g.attributes) {
            if let Some(acc) = acc {
                attrs.set(key, acc);
            }
        }
        let prim = J::obj()
            .with("attributes", attrs)
            .with("indices", g.indices)
            .with("material", material)
            .with("mode", mode);
        self.meshes.push(
            J::obj()
                .with("name", name)
                .with("primitives", J::Arr(vec![prim])),
        );
        self.meshes.len() - 1
    }

    /// Adds a root node instancing `mesh`; identity parts are left out.
    pub fn node(&mut self, name: &str, mesh: usize, t: DVec3, r: DQuat, s: f64) {
        let mut node = J::obj().with("name", name).with("mesh", mesh);
        if t != DVec3::ZERO {
            node.set("translation", t);
        }
        if r != DQuat::IDENTITY {
            node.set("rotation", r.to_array());
        }
        if s != 1.0 {
            node.set("scale", [s, s, s]);
        }
        self.nodes.push(node);
    }

    /// Writes `<dir>/<stem>.gltf` and `<dir>/<stem>.bin`.
    pub fn write(self, dir: &Path, stem: &str) -> Result<()> {
        let bin_name = format!("{stem}.bin");
        let roots: Vec<usize> = self
            .roots
            .clone()
            .unwrap_or_else(|| (0..self.nodes.len()).collect());
        let mut doc = J::obj()
            .with(
                "asset",
                J::obj()
                    .with("version", "2.0")
                    .with("generator", "deferlight make-assets"),
            )
            .with("scene", 0usize)
            .with("scenes", J::Arr(vec![J::obj().with("nodes", roots)]))
            .with("nodes", J::Arr(self.nodes))
            .with("meshes", J::Arr(self.meshes))
            .with("materials", J::Arr(self.materials));
        let mut extensions = self.extensions.clone();
        extensions.sort_unstable();
        extensions.dedup();
        if !extensions.is_empty() {
            doc.set("extensionsUsed", extensions);
        }
        if !self.skins.is_empty() {
            doc.set("skins", J::Arr(self.skins));
        }
        if !self.textures.is_empty() {
            doc.set("textures", J::Arr(self.textures))
                .set("images", J::Arr(self.images))
                .set("samplers", J::Arr(self.samplers));
        }
        let buffer = J::obj()
            .with("uri", bin_name.as_str())
            .with("byteLength", self.bin.len());
        doc.set("buffers", J::Arr(vec![buffer]))
            .set("bufferViews", J::Arr(self.views))
            .set("accessors", J::Arr(self.accessors));
        std::fs::write(dir.join(format!("{stem}.gltf")), doc.pretty())?;
        std::fs::write(dir.join(bin_name), &self.bin)?;
        Ok(())
    }
}
