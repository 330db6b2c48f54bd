//! glTF import: a `.gltf`/`.glb` file and its buffers and images become
//! [`GltfScene`] — meshes with their world transforms (f64), GL materials,
//! RGBA8 textures, and the cameras and KHR_lights_punctual lights instanced in
//! the active scene, in world space. Every error names the glTF file and a glTF
//! path (`meshes[0].primitives[1].attributes.NORMAL`).
//!
//! Reads: the glTF file, its `.bin` buffers and images (relative URIs are
//! resolved against the glTF's folder; `data:` URIs of any MIME type are
//! decoded). Morph targets apply with their default weights and skins with
//! their joints' rest transforms; animations are not applied, with a warning
//! ([`GltfScene::warnings`]).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};

mod anim;
pub mod lights;
mod materials;
mod mesh;
mod uri;

use self::anim::Pose;
use self::lights::{GltfCamera, GltfLight};
use self::uri::read_uri;
use super::limits::{self, ReadError};
use super::{Mesh, SceneMaterial, Texture};
use crate::error::{Error, Result};

/// glTF extensions this importer understands (a file may require only these).
const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_specular",
    "KHR_texture_transform",
];

/// Everything a glTF file contributes to a scene, before a scene file applies.
#[derive(Clone, Debug)]
pub struct GltfScene {
    /// The glTF file.
    pub path: PathBuf,
    /// Which nodes were rendered: `scenes[N]`, or `root nodes` for a file without scenes.
    pub scene_label: String,
    /// Number of meshes the file defines (instanced or not).
    pub mesh_count: usize,
    /// One entry per primitive instance of the active scene.
    pub meshes: Vec<Mesh>,
    /// glTF material `i` is entry `i`; when some primitive has no material, a
    /// last entry holds the GL default material.
    pub materials: Vec<SceneMaterial>,
    /// Base color textures, in order of first use.
    pub textures: Vec<Texture>,
    /// Number of cameras the file defines.
    pub camera_count: usize,
    /// Cameras instanced in the active scene, in node traversal order.
    pub cameras: Vec<GltfCamera>,
    /// KHR_lights_punctual lights instanced in the active scene, world space.
    pub lights: Vec<GltfLight>,
    /// World-space bounding box (min, max) of all mesh vertices.
    pub bounds: Option<(DVec3, DVec3)>,
    /// What the file holds that is not applied (unknown extensions in
    /// `extensionsUsed`, textures other than baseColorTexture, skipped
    /// primitives, ...), one message each, naming the file and the glTF path.
    pub warnings: Vec<String>,
}

/// Loads a glTF file. It is not an error here for it to have no meshes (see
/// [`GltfScene::meshes`]); [`super::from_gltf`] and [`super::load`] reject that.
pub fn import(path: &Path) -> Result<GltfScene> {
    import_with(path, None)
}

/// [`import`], with the nodes posed by `animation` (`None`: the rest pose)
/// before skins and morph targets apply.
pub fn import_with(path: &Path, animation: Option<&super::AnimationPick>) -> Result<GltfScene> {
    let (doc, blob) = read_document(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = load_buffers(&doc, path, base, blob)?;
    let mut mats = materials::convert(&doc, path, base, &buffers)?;
    let ignored: Vec<&str> = doc
        .extensions_used()
        .filter(|e| !SUPPORTED_REQUIRED.contains(e))
        .collect();
    let mut warnings = Vec::new();
    if !ignored.is_empty() {
        warnings.push(format!(
            "{}: extensionsUsed: not applied: {}",
            path.display(),
            ignored.join(", ")
        ));
    }
    warnings.append(&mut mats.warnings);
    let poses = pose(&doc, &buffers, animation, path, &mut warnings)?;
    let (roots, scene_label) = roots(&doc);
    let mut out = GltfScene {
        path: path.to_path_buf(),
        scene_label,
        mesh_count: doc.meshes().len(),
        meshes: Vec::new(),
        materials: mats.materials,
        textures: mats.textures,
        camera_count: doc.cameras().len(),
        cameras: Vec::new(),
        lights: Vec::new(),
        bounds: None,
        warnings,
    };
    let mut walk = Walk {
        file: path,
        buffers: &buffers,
        tex_coords: &mats.tex_coords,
        default_material: doc.materials().len(),
        cache: HashMap::new(),
        on_path: vec![false; doc.nodes().len()],
        visits: 0,
        instances: Vec::new(),
        vertices: 0,
        indices: 0,
        out: &mut out,
        uses_default: false,
        doc_nodes: doc.nodes().collect(),
        parents: parents(&doc),
        poses,
        globals: vec![None; doc.nodes().len()],
    };
    walk.all(roots)?;
    if walk.uses_default {
        out.materials.push(SceneMaterial {
            name: None,
            front: Default::default(),
            back: Default::default(),
            double_sided: false,
            base_color_texture: None,
        });
    }
    Ok(out)
}

/// The glTF file's document, checked before the gltf crate validates it
/// ([`precheck`]), and its binary chunk; its required extensions are
/// supported ones.
fn read_document(path: &Path) -> Result<(gltf::Document, Option<Vec<u8>>)> {
    let bytes = match limits::read_capped(path, limits::MAX_GLTF_FILE_BYTES) {
        Ok(b) => b,
        Err(ReadError::Io(source)) => {
            return Err(Error::Io {
                path: path.to_path_buf(),
                source,
            })
        }
        Err(ReadError::TooLarge { size }) => {
            return Err(Error::scene(
                path,
                "(file)",
                format!(
                    "the glTF file {}",
                    ReadError::describe(size, limits::MAX_GLTF_FILE_BYTES)
                ),
            ))
        }
    };
    let gltf =
        gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| gltf_error(path, e))?;
    precheck(gltf.document.as_json(), path)?;
    let doc =
        gltf::Document::from_json(gltf.document.into_json()).map_err(|e| gltf_error(path, e))?;
    for ext in doc.extensions_required() {
        if !SUPPORTED_REQUIRED.contains(&ext) {
            return Err(Error::scene(
                path,
                "extensionsRequired",
                format!("extension {ext} is not supported"),
            ));
        }
    }
    Ok((doc, gltf.blob))
}

/// The nodes' poses of `animation`; without one, the rest pose, with a
/// warning when the file has animations.
fn pose(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    animation: Option<&super::AnimationPick>,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<HashMap<usize, Pose>> {
    Ok(match animation {
        Some(pick) => anim::sample(doc, buffers, pick, path)?.1,
        None => {
            if doc.animations().len() > 0 {
                warnings.push(format!(
                    "{}: animations: {} animation(s) not applied (the rest pose is rendered; --animation and --time pose it)",
                    path.display(),
                    doc.animations().len()
                ));
            }
            HashMap::new()
        }
    })
}

/// What the gltf crate (1.4) assumes without checking, and panics on:
/// validation indexes `accessors` with each primitive's POSITION index before
/// that index is checked; `Image::source` unwraps a `uri` or a `mimeType`
/// (with a `bufferView`); `Camera::projection` unwraps the object its `type`
/// names. So these are checked here, before validating.
fn precheck(root: &gltf::json::Root, file: &Path) -> Result<()> {
    use gltf::json::camera::Type;
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let Some(index) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) else {
                continue;
            };
            if index.value() >= root.accessors.len() {
                return Err(Error::scene(
                    file,
                    format!("meshes[{m}].primitives[{p}].attributes.POSITION"),
                    format!(
                        "accessor {} does not exist (the file has {} accessors)",
                        index.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    for (i, image) in root.images.iter().enumerate() {
        let field = format!("images[{i}]");
        match (&image.buffer_view, &image.uri, &image.mime_type) {
            (None, None, _) => {
                return Err(Error::scene(
                    file,
                    field,
                    "has neither a uri nor a bufferView",
                ))
            }
            (Some(_), _, None) => {
                return Err(Error::scene(
                    file,
                    field + ".mimeType",
                    "missing: an image in a bufferView needs one",
                ))
            }
            _ => {}
        }
    }
    for (i, camera) in root.cameras.iter().enumerate() {
        let (name, present) = match camera.type_ {
            Checked::Valid(Type::Perspective) => ("perspective", camera.perspective.is_some()),
            Checked::Valid(Type::Orthographic) => ("orthographic", camera.orthographic.is_some()),
            Checked::Invalid => continue,
        };
        if !present {
            return Err(Error::scene(
                file,
                format!("cameras[{i}].{name}"),
                format!("missing: the camera's type is \"{name}\""),
            ));
        }
    }
    Ok(())
}

fn gltf_error(path: &Path, e: gltf::Error) -> Error {
    match e {
        gltf::Error::Io(source) => Error::Io {
            path: path.to_path_buf(),
            source,
        },
        gltf::Error::Validation(errors) => {
            let field = errors
                .first()
                .map(|(p, _)| p.to_string())
                .unwrap_or_default();
            let all: Vec<String> = errors.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            Error::scene(path, field, format!("invalid glTF: {}", all.join("; ")))
        }
        gltf::Error::Deserialize(e) => Error::scene(
            path,
            "(json)",
            format!(
                "invalid glTF JSON at line {}, column {}: {e}",
                e.line(),
                e.column()
            ),
        ),
        other => Error::scene(path, "(file)", format!("invalid glTF: {other}")),
    }
}

fn load_buffers(
    doc: &gltf::Document,
    file: &Path,
    base: &Path,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let field = format!("buffers[{}]", buffer.index());
        if buffer.length() as u64 > limits::MAX_BUFFER_BYTES {
            return Err(Error::scene(
                file,
                format!("{field}.byteLength"),
                format!(
                    "{} is above the limit of {} ({})",
                    buffer.length(),
                    limits::MAX_BUFFER_BYTES,
                    limits::human(limits::MAX_BUFFER_BYTES)
                ),
            ));
        }
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::scene(
                    file,
                    &field,
                    "refers to the GLB binary chunk, which is missing",
                )
            })?,
            gltf::buffer::Source::Uri(uri) => read_uri(uri, file, base, &format!("{field}.uri"))?,
        };
        if data.len() < buffer.length() {
            return Err(Error::scene(
                file,
                format!("{field}.byteLength"),
                format!(
                    "is {} but the data holds only {} bytes",
                    buffer.length(),
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The root nodes to render: the default `scene`, else scene 0, else (a file
/// with no scenes) every node that is no other node's child.
fn roots(doc: &gltf::Document) -> (Vec<gltf::Node<'_>>, String) {
    if let Some(s) = doc.default_scene().or_else(|| doc.scenes().next()) {
        return (s.nodes().collect(), format!("scenes[{}]", s.index()));
    }
    let mut is_child = vec![false; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            is_child[c.index()] = true;
        }
    }
    let roots = doc.nodes().filter(|n| !is_child[n.index()]).collect();
    (roots, "root nodes (the file has no scenes)".into())
}

/// A node's local transform as given, checked, in f64: a matrix, or
/// translation, rotation (renormalized) and scale.
enum Local {
    Matrix(DMat4),
    Trs(DVec3, DQuat, DVec3),
}

/// The local transform of a node in f64. Quaternions are renormalized in f64
/// (they are stored as f32); one further than 1e-3 from unit length is an error.
pub(crate) fn local_transform(node: &gltf::Node, file: &Path) -> Result<DMat4> {
    Ok(match local_parts(node, file)? {
        Local::Matrix(m) => m,
        Local::Trs(t, q, s) => DMat4::from_scale_rotation_translation(s, q, t),
    })
}

fn local_parts(node: &gltf::Node, file: &Path) -> Result<Local> {
    let field = format!("nodes[{}]", node.index());
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
            if !m.is_finite() {
                return Err(Error::scene(
                    file,
                    field + ".matrix",
                    "has a non-finite element",
                ));
            }
            Ok(Local::Matrix(m))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let t = DVec3::from(translation.map(f64::from));
            let s = DVec3::from(scale.map(f64::from));
            let q = DQuat::from_array(rotation.map(f64::from));
            if !(t.is_finite() && s.is_finite() && q.is_finite()) {
                return Err(Error::scene(
                    file,
                    field,
                    "translation, rotation or scale is not finite",
                ));
            }
            if (q.length() - 1.0).abs() > 1e-3 {
                return Err(Error::scene(
                    file,
                    field + ".rotation",
                    format!(
                        "quaternion {rotation:?} is not unit length (length {})",
                        q.length()
                    ),
                ));
            }
            Ok(Local::Trs(t, q.normalize(), s))
        }
    }
}

/// Each node's first parent (`None`: a root).
fn parents(doc: &gltf::Document) -> Vec<Option<usize>> {
    let mut p = vec![None; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            if let Some(slot) = p.get_mut(c.index()) {
                slot.get_or_insert(n.index());
            }
        }
    }
    p
}

/// The morph weights of `mesh` on `node` for `targets` targets: the node's
/// `weights`, else the mesh's, else zeros (glTF's defaults). A list of
/// another length, or a weight that is not finite, is an error.
fn morph_weights(
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    targets: usize,
    file: &Path,
) -> Result<Vec<f64>> {
    if targets == 0 {
        return Ok(Vec::new());
    }
    let (given, field) = match (node.weights(), mesh.weights()) {
        (Some(w), _) => (w, format!("nodes[{}].weights", node.index())),
        (None, Some(w)) => (w, format!("meshes[{}].weights", mesh.index())),
        (None, None) => return Ok(vec![0.0; targets]),
    };
    if given.len() != targets {
        return Err(Error::scene(
            file,
            field,
            format!(
                "has {} weights; meshes[{}]'s primitives have {targets} morph targets",
                given.len(),
                mesh.index()
            ),
        ));
    }
    if let Some(k) = given.iter().position(|w| !w.is_finite()) {
        return Err(Error::scene(
            file,
            format!("{field}[{k}]"),
            format!("{} is not finite", given[k]),
        ));
    }
    Ok(given.iter().map(|&w| f64::from(w)).collect())
}

/// Depth-first traversal state of the active scene.
struct Walk<'a> {
    file: &'a Path,
    buffers: &'a [Vec<u8>],
    tex_coords: &'a [Option<materials::TexCoords>],
    default_material: usize,
    cache: HashMap<(usize, usize), mesh::Source>,
    on_path: Vec<bool>,
    /// Nodes with a mesh, with their world transforms, in traversal order.
    instances: Vec<(gltf::Node<'a>, gltf::Mesh<'a>, DMat4)>,
    /// Nodes visited so far (capped by [`limits::MAX_NODE_INSTANCES`]).
    visits: usize,
    /// Vertices and indices of the mesh instances so far (capped by
    /// [`limits::MAX_VERTICES`] and [`limits::MAX_INDICES`]).
    vertices: usize,
    indices: usize,
    out: &'a mut GltfScene,
    uses_default: bool,
    /// Every node of the file, and each one's first parent.
    doc_nodes: Vec<gltf::Node<'a>>,
    parents: Vec<Option<usize>>,
    /// The sampled animation's pose of each node it animates.
    poses: HashMap<usize, Pose>,
    /// Global transforms computed so far (for skins' joints).
    globals: Vec<Option<DMat4>>,
}

impl<'a> Walk<'a> {
    /// Walks the scene from `roots`, checks the meshes' declared sizes, then
    /// instantiates each mesh of the nodes visited.
    fn all(&mut self, roots: Vec<gltf::Node<'a>>) -> Result<()> {
        for node in roots {
            self.node(node, DMat4::IDENTITY, 0)?;
        }
        self.check_declared_sizes()?;
        for (node, mesh, world) in std::mem::take(&mut self.instances) {
            self.mesh(&node, &mesh, world)?;
        }
        Ok(())
    }

    /// Visits a node and its descendants: checks the hierarchy, records its
    /// mesh (read later, see [`Walk::check_declared_sizes`]), camera and light.
    fn node(&mut self, node: gltf::Node<'a>, parent: DMat4, depth: usize) -> Result<()> {
        let field = format!("nodes[{}]", node.index());
        let on_path = self
            .on_path
            .get_mut(node.index())
            .ok_or_else(|| Error::scene(self.file, &field, "is not a node of this file"))?;
        if *on_path {
            return Err(Error::scene(
                self.file,
                field,
                "is its own ancestor: the node hierarchy has a cycle",
            ));
        }
        if depth >= limits::MAX_NODE_DEPTH {
            return Err(Error::scene(
                self.file,
                field,
                format!(
                    "the node hierarchy has more than {} levels",
                    limits::MAX_NODE_DEPTH
                ),
            ));
        }
        self.visits += 1;
        if self.visits > limits::MAX_NODE_INSTANCES {
            return Err(Error::scene(
                self.file,
                field,
                format!(
                    "the active scene instances more than {} nodes (nodes listed as children of several nodes multiply)",
                    limits::MAX_NODE_INSTANCES
                ),
            ));
        }
        *on_path = true;
        let world = parent * self.local(&node)?;
        if let Some(mesh) = node.mesh() {
            self.instances.push((node.clone(), mesh, world));
        }
        if let Some(camera) = node.camera() {
            let c = lights::camera(&camera, node.index(), world, self.file)?;
            self.out.cameras.push(c);
            if let gltf::camera::Projection::Perspective(p) = camera.projection() {
                if let Some(a) = p.aspect_ratio() {
                    self.note(format!(
                        "cameras[{}].perspective.aspectRatio: {a} is not applied (the image's aspect is the resolution's)",
                        camera.index()
                    ));
                }
            }
        }
        if let Some(light) = node.light() {
            let l = lights::light(&light, node.index(), world, self.file)?;
            self.out.lights.push(l);
            if let Some(r) = light.range() {
                self.note(format!(
                    "extensions.KHR_lights_punctual.lights[{}].range: {r} is not applied (GL lights have no cut-off distance)",
                    light.index()
                ));
            }
        }
        for child in node.children() {
            self.node(child, world, depth + 1)?;
        }
        self.on_path[node.index()] = false;
        Ok(())
    }

    /// Records a warning about the file (once per message: a node visited on
    /// several paths gives one).
    fn note(&mut self, what: String) {
        let w = format!("{}: {what}", self.file.display());
        if !self.out.warnings.contains(&w) {
            self.out.warnings.push(w);
        }
    }

    /// A node's local transform, with the sampled animation's translation,
    /// rotation and scale in place of its own where the animation sets them.
    fn local(&self, node: &gltf::Node) -> Result<DMat4> {
        let Some(pose) = self.poses.get(&node.index()) else {
            return local_transform(node, self.file);
        };
        if pose.translation.is_none() && pose.rotation.is_none() && pose.scale.is_none() {
            return local_transform(node, self.file);
        }
        match local_parts(node, self.file)? {
            Local::Matrix(_) => Err(Error::scene(
                self.file,
                format!("nodes[{}].matrix", node.index()),
                "is animated, but glTF animates only nodes given by translation, rotation and scale",
            )),
            Local::Trs(t, r, s) => Ok(DMat4::from_scale_rotation_translation(
                pose.scale.unwrap_or(s),
                pose.rotation.unwrap_or(r),
                pose.translation.unwrap_or(t),
            )),
        }
    }

    /// A skin's joint matrices: each joint's global transform times its
    /// inverse bind matrix (identity when the skin has none).
    fn joint_matrices(&mut self, skin: &gltf::Skin) -> Result<Vec<DMat4>> {
        let field = format!("skins[{}].inverseBindMatrices", skin.index());
        // JOINTS_n index joints with u16: more could never be used.
        if skin.joints().len() > 1 << 16 {
            return Err(Error::scene(
                self.file,
                format!("skins[{}].joints", skin.index()),
                format!(
                    "has {} joints, above the limit of 65536 (JOINTS_n are at most u16)",
                    skin.joints().len()
                ),
            ));
        }
        let joints: Vec<gltf::Node> = skin.joints().collect();
        let inverse: Vec<DMat4> = match skin.inverse_bind_matrices() {
            None => vec![DMat4::IDENTITY; joints.len()],
            Some(acc) => {
                use gltf::accessor::{DataType, Dimensions};
                mesh::check(
                    &acc,
                    self.buffers,
                    &[Dimensions::Mat4],
                    &[DataType::F32],
                    false,
                    self.file,
                    &field,
                )?;
                if acc.count() < joints.len() {
                    return Err(Error::scene(
                        self.file,
                        field,
                        format!("has {} matrices for {} joints", acc.count(), joints.len()),
                    ));
                }
                let buffers = self.buffers;
                let m: Vec<[[f32; 4]; 4]> = skin
                    .reader(|b| buffers.get(b.index()).map(Vec::as_slice))
                    .read_inverse_bind_matrices()
                    .ok_or_else(|| {
                        Error::scene(self.file, &field, "cannot read the accessor data")
                    })?
                    .collect();
                let m: Vec<DMat4> = m
                    .iter()
                    .map(|c| DMat4::from_cols_array_2d(&c.map(|r| r.map(f64::from))))
                    .collect();
                if let Some(k) = m.iter().position(|x| !x.is_finite()) {
                    return Err(Error::scene(
                        self.file,
                        format!("{field}[{k}]"),
                        "has a non-finite element",
                    ));
                }
                m
            }
        };
        let mut out = Vec::with_capacity(joints.len());
        for (j, ibm) in joints.iter().zip(inverse) {
            out.push(self.global(j.index())? * ibm);
        }
        Ok(out)
    }

    /// Node `index`'s global transform: its ancestors' local transforms
    /// composed (a node that is a child of several takes the first).
    /// Memoized: each node's is computed once.
    fn global(&mut self, index: usize) -> Result<DMat4> {
        // The chain up to the first ancestor already known (or the root).
        let mut chain = Vec::new();
        let mut at = Some(index);
        while let Some(i) = at {
            if self.globals.get(i).is_some_and(Option::is_some) {
                break;
            }
            if i >= self.doc_nodes.len() {
                return Err(Error::scene(
                    self.file,
                    format!("nodes[{i}]"),
                    "is not a node of this file",
                ));
            }
            chain.push(i);
            if chain.len() > limits::MAX_NODE_DEPTH {
                return Err(Error::scene(
                    self.file,
                    format!("nodes[{index}]"),
                    "its ancestors form a cycle or more than the node depth limit",
                ));
            }
            at = self.parents[i];
        }
        let mut m = at.and_then(|i| self.globals[i]).unwrap_or(DMat4::IDENTITY);
        for &i in chain.iter().rev() {
            let node = self.doc_nodes[i].clone();
            m *= self.local(&node)?;
            self.globals[i] = Some(m);
        }
        Ok(m)
    }

    /// The vertex and index counts the accessors declare, over all mesh
    /// instances, against [`limits::MAX_VERTICES`] and [`limits::MAX_INDICES`],
    /// before any accessor is read.
    fn check_declared_sizes(&self) -> Result<()> {
        let (mut vertices, mut indices) = (0usize, 0usize);
        for (node, mesh, _) in &self.instances {
            for prim in mesh.primitives() {
                let (v, i) = mesh::declared_size(&prim);
                vertices = vertices.saturating_add(v);
                indices = indices.saturating_add(i);
            }
            let (what, n, cap) = if vertices > limits::MAX_VERTICES {
                ("vertices", vertices, limits::MAX_VERTICES)
            } else if indices > limits::MAX_INDICES {
                ("list indices", indices, limits::MAX_INDICES)
            } else {
                continue;
            };
            return Err(Error::scene(
                self.file,
                format!("nodes[{}].mesh", node.index()),
                format!(
                    "with this instance of meshes[{}], the active scene's mesh instances declare {n} {what} in all, above the limit of {cap} per file",
                    mesh.index()
                ),
            ));
        }
        Ok(())
    }

    fn mesh(&mut self, node: &gltf::Node, mesh: &gltf::Mesh, world: DMat4) -> Result<()> {
        // The node's skin's joint matrices, once for all its primitives.
        let joints = match node.skin() {
            Some(skin) => Some((skin.index(), self.joint_matrices(&skin)?)),
            None => None,
        };
        for prim in mesh.primitives() {
            let key = (mesh.index(), prim.index());
            let material = prim.material().index();
            let tex_coord = material.and_then(|m| self.tex_coords.get(m).copied().flatten());
            if !self.cache.contains_key(&key) {
                let field = format!("meshes[{}].primitives[{}]", key.0, key.1);
                let p = mesh::read(&prim, self.buffers, tex_coord, self.file, &field)?;
                self.cache.insert(key, p);
            }
            let Some(source) = self.cache.get(&key) else {
                continue;
            };
            let pose = self.poses.get(&node.index());
            let weights = instance_weights(pose, node, mesh, source, self.file)?;
            let skin = skin_joints(joints.as_ref(), source, key, node, self.file)?;
            let p = &source.instance(&weights, skin);
            // A skinned mesh is in world space: its node's transform is not
            // applied (glTF 2.0, "Skins").
            let world = if skin.is_some() {
                DMat4::IDENTITY
            } else {
                world
            };
            let field = || format!("nodes[{}].mesh", node.index());
            let (vertices, indices) = (p.positions.len(), p.indices.len());
            let max = (limits::MAX_VERTICES, limits::MAX_INDICES);
            add_capped(
                &mut self.vertices,
                vertices,
                max.0,
                "vertices",
                self.file,
                field,
            )?;
            add_capped(
                &mut self.indices,
                indices,
                max.1,
                "indices",
                self.file,
                field,
            )?;
            self.uses_default |= material.is_none();
            let name = format!(
                "{} / {} / {}",
                mesh.name()
                    .map_or(format!("meshes[{}]", key.0), str::to_string),
                key.1,
                node.name()
                    .map_or(format!("nodes[{}]", node.index()), str::to_string),
            );
            let material = material.unwrap_or(self.default_material);
            push_mesh(self.out, name, p, world, material);
        }
        Ok(())
    }
}

/// The morph weights of `node`'s instance of `mesh`: the animation's, else
/// the node's or the mesh's own.
fn instance_weights(
    pose: Option<&Pose>,
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    source: &mesh::Source,
    file: &Path,
) -> Result<Vec<f64>> {
    match pose.and_then(|p| p.weights.as_ref()) {
        Some(w) if w.len() == source.targets.len() => Ok(w.clone()),
        Some(w) => Err(Error::scene(
            file,
            format!("nodes[{}]", node.index()),
            format!(
                "the animation sets {} morph weights; meshes[{}] has {} targets",
                w.len(),
                mesh.index(),
                source.targets.len()
            ),
        )),
        None => morph_weights(node, mesh, source.targets.len(), file),
    }
}

/// The joint matrices a skinned primitive `key` uses, after checking that
/// its joint indices are within the skin's joints.
fn skin_joints<'j>(
    joints: Option<&'j (usize, Vec<DMat4>)>,
    source: &mesh::Source,
    key: (usize, usize),
    node: &gltf::Node,
    file: &Path,
) -> Result<Option<&'j [DMat4]>> {
    let Some((skin, joints)) = joints else {
        return Ok(None);
    };
    let bad = source
        .max_joint()
        .filter(|&(j, _)| j as usize >= joints.len());
    if let Some((j, set)) = bad {
        return Err(Error::scene(
            file,
            format!(
                "meshes[{}].primitives[{}].attributes.JOINTS_{set}",
                key.0, key.1
            ),
            format!(
                "joint {j} is out of range: nodes[{}].skin (skins[{skin}]) has {} joints",
                node.index(),
                joints.len()
            ),
        ));
    }
    Ok(Some(joints.as_slice()))
}

/// Adds `n` to the running `total` of the mesh instances' `what`, which must
/// stay within `max`.
fn add_capped(
    total: &mut usize,
    n: usize,
    max: usize,
    what: &str,
    file: &Path,
    field: impl Fn() -> String,
) -> Result<()> {
    *total = total.saturating_add(n);
    if *total > max {
        return Err(Error::scene(
            file,
            field(),
            format!("the mesh instances hold more than {max} {what} in all"),
        ));
    }
    Ok(())
}

/// Adds an instance of a primitive, in world space by `world`, to the scene.
fn push_mesh(
    out: &mut GltfScene,
    name: String,
    p: &mesh::Primitive,
    world: DMat4,
    material: usize,
) {
    for v in &p.positions {
        let w = world.transform_point3(DVec3::from(v.map(f64::from)));
        out.bounds = Some(match out.bounds {
            Some((lo, hi)) => (lo.min(w), hi.max(w)),
            None => (w, w),
        });
    }
    out.meshes.push(Mesh {
        name,
        positions: p.positions.clone(),
        normals: p.normals.clone(),
        colors: p.colors.clone(),
        texcoords: p.texcoords.clone(),
        topology: p.topology,
        indices: p.indices.clone(),
        world,
        material,
    });
}
