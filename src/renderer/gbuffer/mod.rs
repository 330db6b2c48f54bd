//! The G-buffer pass: a depth-tested raster pipeline (dynamic rendering) that
//! writes the G-buffer of a pipeline's layout (the exact one: seven RGBA32F attachments, layout in
//! `glsl/shared/types.glsl`) for every mesh of a scene.
//!
//! Resources: one vertex and index buffer per mesh, the material table (storage
//! buffer), the G-buffer uniforms (projection, two-sided and color material
//! state), one sampled image per texture plus a 1×1 white one.
pub mod data;
pub use data::GBufferData;
mod pipeline;
pub mod targets;
mod texture;

use ash::vk;
use glam::{DMat3, DMat4};
use gpu_allocator::MemoryLocation;

use self::pipeline::{create_pipeline, PipelineParts};
use self::texture::GpuTexture;
use crate::error::{Error, Result, VkContext};
use crate::gpu_types::{DrawConstants, GbufGlobals, GpuMaterialPair, Vertex};
use crate::renderer::features::Features;
use crate::renderer::pack;
use crate::scene::{Camera, ColorMaterial, Mesh, Projection, Scene, Topology};
use crate::setup_timing::{Phase, SetupClock};
use crate::shader_defs::{BINDING_GBUF_GLOBALS, BINDING_GBUF_MATERIALS};
use crate::vk::guard::Guard;
use crate::vk::{Buffer, Context};

struct GpuMesh {
    /// Model to world space (the draw constants follow the camera each frame).
    world: DMat4,
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    constants: DrawConstants,
    cull: vk::CullModeFlags,
    front_face: vk::FrontFace,
    texture_set: vk::DescriptorSet,
    topology: Topology,
}

/// The raster pass and the scene's GPU geometry. Built step by step; a
/// failure half way destroys what was built, so no object leaks.
pub struct GBufferPass {
    pipeline: PipelineParts,
    pool: vk::DescriptorPool,
    /// Per frame in flight: the globals uniform buffer and its set.
    globals_sets: Vec<vk::DescriptorSet>,
    globals: Vec<Buffer>,
    materials: Option<Buffer>,
    textures: Vec<GpuTexture>,
    white: Option<GpuTexture>,
    meshes: Vec<GpuMesh>,
    /// The depth-only measurement floor (feature `bench-floors`): no colors.
    depth_only: bool,
}

/// Whether `scene` draws lines and points (each needs a pipeline of its own).
fn topologies(scene: &Scene) -> [bool; 2] {
    let has = |t: Topology| scene.meshes.iter().any(|m| m.topology == t);
    [has(Topology::Lines), has(Topology::Points)]
}

impl GBufferPass {
    /// Uploads the scene's meshes (device-local), materials and textures and
    /// builds the pipeline, with per-frame uniforms for `frames` frames in
    /// flight (at least 1).
    pub fn new(ctx: &Context, scene: &Scene, features: &Features, frames: usize) -> Result<Self> {
        GBufferPass::timed(ctx, scene, features, frames, &SetupClock::off())
    }

    /// [`GBufferPass::new`], with its shader compilation, pipeline creation
    /// and uploads accounted on `clock`.
    pub(crate) fn timed(
        ctx: &Context,
        scene: &Scene,
        features: &Features,
        frames: usize,
        clock: &SetupClock,
    ) -> Result<Self> {
        // SAFETY: nothing is submitted with the pass before it is kept; its
        // null handles let a failure destroy what was built.
        let mut pass = unsafe { Guard::new(ctx, GBufferPass::unbuilt(features)) };
        pass.build(ctx, scene, features, frames.max(1) as u32, clock)?;
        Ok(pass.keep())
    }

    /// Only the pass's layouts and pipelines for `scene` (those
    /// [`GBufferPass::new`] builds, with the same code), no uploads and no
    /// memory: for pipeline statistics on a compile-only device.
    pub(crate) fn pipelines_only(
        ctx: &Context,
        scene: &Scene,
        features: &Features,
    ) -> Result<Self> {
        // SAFETY: as in `timed`.
        let mut pass = unsafe { Guard::new(ctx, GBufferPass::unbuilt(features)) };
        create_pipeline(
            ctx,
            &mut pass.pipeline,
            features,
            topologies(scene),
            &SetupClock::off(),
        )?;
        Ok(pass.keep())
    }

    /// The pass's pipelines by name: triangles, and lines and points where
    /// the scene draws them.
    pub(crate) fn pipelines(&self) -> Vec<(&'static str, vk::Pipeline)> {
        [
            "G-buffer (triangles)",
            "G-buffer (lines)",
            "G-buffer (points)",
        ]
        .into_iter()
        .zip(self.pipeline.pipelines)
        .filter(|(_, p)| *p != vk::Pipeline::null())
        .collect()
    }

    /// The pass of `features` with null handles, nothing built.
    fn unbuilt(features: &Features) -> Self {
        GBufferPass {
            pipeline: PipelineParts::default(),
            pool: vk::DescriptorPool::null(),
            globals_sets: Vec::new(),
            globals: Vec::new(),
            materials: None,
            textures: Vec::new(),
            white: None,
            meshes: Vec::new(),
            depth_only: features.depth_only(),
        }
    }

    fn build(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        features: &Features,
        frames: u32,
        clock: &SetupClock,
    ) -> Result<()> {
        create_pipeline(ctx, &mut self.pipeline, features, topologies(scene), clock)?;
        let set_count = frames + 1 + scene.textures.len() as u32;
        let size = |ty, descriptor_count| vk::DescriptorPoolSize {
            ty,
            descriptor_count,
        };
        let sizes = [
            size(vk::DescriptorType::UNIFORM_BUFFER, frames),
            size(vk::DescriptorType::STORAGE_BUFFER, frames),
            size(vk::DescriptorType::COMBINED_IMAGE_SAMPLER, set_count),
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(set_count)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        self.pool = unsafe { ctx.device.create_descriptor_pool(&pool_info, None) }
            .vk("vkCreateDescriptorPool")?;
        crate::vk::live::pool_created(self.pool);
        ctx.set_name(self.pool, "gbuffer.descriptors");
        let globals_size = std::mem::size_of::<GbufGlobals>() as u64;
        let usage = vk::BufferUsageFlags::UNIFORM_BUFFER;
        for k in 0..frames {
            self.globals.push(Buffer::new(
                ctx,
                &format!("gbuffer.globals[{k}]"),
                globals_size,
                usage,
                MemoryLocation::CpuToGpu,
            )?);
        }
        let pairs = material_pairs(scene);
        let pairs = if pairs.is_empty() {
            vec![GpuMaterialPair::default()]
        } else {
            pairs
        };
        let bytes = bytemuck::cast_slice(&pairs);
        self.materials = Some(clock.measure(Phase::Upload, || {
            Buffer::device_local(
                ctx,
                "gbuffer.materials",
                bytes,
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )
        })?);
        for k in 0..frames as usize {
            let set = self.allocate_set(ctx, 0)?;
            self.globals_sets.push(set);
            self.write_globals_set(ctx, k);
        }
        self.white = Some(GpuTexture::white(ctx)?);
        let set = self.allocate_set(ctx, 1)?;
        self.white.as_mut().expect("just created").bind(ctx, set);
        let srgb = scene.color_space == crate::scene::ColorSpace::Linear;
        for (i, t) in scene.textures.iter().enumerate() {
            let name = format!("texture[{i}]");
            let texture = clock.measure(Phase::Upload, || GpuTexture::new(ctx, &name, t, srgb))?;
            self.textures.push(texture);
            let set = self.allocate_set(ctx, 1)?;
            self.textures[i].bind(ctx, set);
        }
        for (i, mesh) in scene.meshes.iter().enumerate() {
            let gpu = clock.measure(Phase::Upload, || self.upload_mesh(ctx, scene, i, mesh))?;
            self.meshes.push(gpu);
        }
        Ok(())
    }

    fn allocate_set(&self, ctx: &Context, which: usize) -> Result<vk::DescriptorSet> {
        let layouts = [self.pipeline.set_layouts[which]];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for every set allocated here.
        let set = unsafe { ctx.device.allocate_descriptor_sets(&info) }
            .vk("vkAllocateDescriptorSets")?[0];
        crate::vk::live::sets_allocated(self.pool, 1);
        Ok(set)
    }

    fn write_globals_set(&self, ctx: &Context, slot: usize) {
        let info = |b: &Buffer| {
            [vk::DescriptorBufferInfo {
                buffer: b.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }]
        };
        let g = info(&self.globals[slot]);
        let m = info(self.materials.as_ref().expect("created"));
        let set = self.globals_sets[slot];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(BINDING_GBUF_GLOBALS)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&g),
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(BINDING_GBUF_MATERIALS)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&m),
        ];
        // SAFETY: the set is not in use.
        unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    fn upload_mesh(&self, ctx: &Context, scene: &Scene, i: usize, mesh: &Mesh) -> Result<GpuMesh> {
        let material = scene.materials.get(mesh.material);
        let texture = material
            .and_then(|m| m.base_color_texture)
            .filter(|_| mesh.texcoords.is_some());
        let vertices: Vec<Vertex> = (0..mesh.positions.len())
            .map(|v| Vertex {
                position: mesh.positions[v],
                normal: mesh.normals.get(v).copied().unwrap_or([0.0; 3]),
                color: mesh
                    .colors
                    .as_ref()
                    .and_then(|c| c.get(v).copied())
                    .unwrap_or([1.0; 4]),
                uv: mesh
                    .texcoords
                    .as_ref()
                    .and_then(|c| c.get(v).copied())
                    .unwrap_or([0.0; 2]),
            })
            .collect();
        if let Some(&bad) = mesh
            .indices
            .iter()
            .find(|&&ix| ix as usize >= vertices.len())
        {
            return Err(Error::scene(
                &scene.source,
                format!("meshes[{i}] ({})", mesh.name),
                format!(
                    "index {bad} is out of range for {} vertices",
                    vertices.len()
                ),
            ));
        }
        let usage = vk::BufferUsageFlags::VERTEX_BUFFER;
        let vb = Buffer::device_local(
            ctx,
            &format!("mesh[{i}].vertices"),
            bytemuck::cast_slice(&vertices),
            usage,
        )?;
        // SAFETY: nothing was submitted with the new buffer.
        let vb = unsafe { Guard::new(ctx, vb) };
        let usage = vk::BufferUsageFlags::INDEX_BUFFER;
        let ib = Buffer::device_local(
            ctx,
            &format!("mesh[{i}].indices"),
            bytemuck::cast_slice(&mesh.indices),
            usage,
        )?;
        let vb = vb.keep();
        // The winding the rasterizer sees: a mirroring camera view flips it too.
        let det = DMat3::from_mat4(scene.camera.view * mesh.world).determinant();
        let double_sided = material.map(|m| m.double_sided).unwrap_or(false);
        let white = self.white.as_ref().expect("created before meshes").set;
        Ok(GpuMesh {
            world: mesh.world,
            vertices: vb,
            indices: ib,
            index_count: mesh.indices.len() as u32,
            constants: DrawConstants {
                model_view: [0.0; 16],
                normal_matrix: [[0.0; 4]; 3],
                draw: [
                    mesh.material as u32,
                    mesh.colors.is_some() as u32,
                    texture.is_some() as u32,
                    0,
                ],
            },
            cull: if double_sided {
                vk::CullModeFlags::NONE
            } else {
                vk::CullModeFlags::BACK
            },
            // A mirroring transform reverses the winding (glTF 2.0 specification).
            front_face: if det < 0.0 {
                vk::FrontFace::CLOCKWISE
            } else {
                vk::FrontFace::COUNTER_CLOCKWISE
            },
            texture_set: texture
                .and_then(|t| self.textures.get(t))
                .map(|t| t.set)
                .unwrap_or(white),
            topology: mesh.topology,
        })
    }

    /// Writes frame slot `slot`'s uniforms and the draw constants for
    /// `camera`, two-sided lighting and color material `cm` (the slot's
    /// previous frame must have completed).
    pub fn update(
        &mut self,
        slot: usize,
        camera: &Camera,
        two_side: bool,
        cm: Option<ColorMaterial>,
        extent: vk::Extent2D,
    ) -> Result<()> {
        let aspect = extent.width as f64 / extent.height as f64;
        let projection = projection_matrix(&camera.projection, aspect);
        let projection = projection.as_mat4().to_cols_array();
        let globals: GbufGlobals = pack::gbuffer_globals(projection, two_side, cm);
        self.globals[slot].write(0, bytemuck::bytes_of(&globals))?;
        for gpu in self.meshes.iter_mut() {
            let model_view = camera.view * gpu.world;
            gpu.constants.model_view = model_view.as_mat4().to_cols_array();
            gpu.constants.normal_matrix = normal_matrix(&model_view);
        }
        Ok(())
    }

    /// Records the raster pass. The G-buffer attachments must be in
    /// `COLOR_ATTACHMENT_OPTIMAL` and the depth image in
    /// `ATTACHMENT_OPTIMAL`; all are cleared (position.w = 0 marks background).
    ///
    /// # Safety
    /// `cmd` is a command buffer of this pass's device in the recording
    /// state, outside a render pass; [`GBufferPass::update`] ran for `slot`
    /// since the slot's last frame; `targets` are in the layouts above and,
    /// like this pass, stay alive until the submission completes.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        slot: usize,
        targets: &targets::Targets,
    ) {
        let extent = targets.extent;
        // A measurement floor's pipeline draws depth only.
        let color_targets = if self.depth_only {
            &[][..]
        } else {
            &targets.gbuffer[..]
        };
        let colors: Vec<vk::RenderingAttachmentInfo> = color_targets
            .iter()
            .map(|img| color_attachment(img.view))
            .collect();
        let depth = depth_attachment(targets.depth.view);
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        let info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colors)
            .depth_attachment(&depth);
        // Negative height: +Y of eye space points up in the image, as in GL, and
        // counter-clockwise stays the front face.
        let viewport = vk::Viewport {
            x: 0.0,
            y: extent.height as f32,
            width: extent.width as f32,
            height: -(extent.height as f32),
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = &ctx.device;
        // SAFETY: as this function's contract says; every bound object
        // belongs to this pass.
        unsafe {
            d.cmd_begin_rendering(cmd, &info);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[area]);
            self.draw_meshes(d, cmd, slot);
            d.cmd_end_rendering(cmd);
        }
    }

    /// Records the draws of every mesh, each with its pipeline (topology),
    /// face culling, texture set and push constants.
    ///
    /// # Safety
    /// As [`GBufferPass::record`], inside its rendering.
    unsafe fn draw_meshes(&self, d: &ash::Device, cmd: vk::CommandBuffer, slot: usize) {
        let layout = self.pipeline.layout;
        let graphics = vk::PipelineBindPoint::GRAPHICS;
        // SAFETY: as this function's contract says.
        unsafe {
            let mut bound = Topology::Triangles;
            d.cmd_bind_pipeline(cmd, graphics, self.pipeline.pipeline(bound));
            let globals = [self.globals_sets[slot]];
            d.cmd_bind_descriptor_sets(cmd, graphics, layout, 0, &globals, &[]);
            for mesh in &self.meshes {
                if mesh.index_count == 0 {
                    continue;
                }
                if mesh.topology != bound {
                    bound = mesh.topology;
                    d.cmd_bind_pipeline(cmd, graphics, self.pipeline.pipeline(bound));
                }
                d.cmd_set_cull_mode(cmd, mesh.cull);
                d.cmd_set_front_face(cmd, mesh.front_face);
                let texture = [mesh.texture_set];
                d.cmd_bind_descriptor_sets(cmd, graphics, layout, 1, &texture, &[]);
                let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
                let constants = bytemuck::bytes_of(&mesh.constants);
                d.cmd_push_constants(cmd, layout, stages, 0, constants);
                d.cmd_bind_vertex_buffers(cmd, 0, &[mesh.vertices.raw], &[0]);
                d.cmd_bind_index_buffer(cmd, mesh.indices.raw, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(cmd, mesh.index_count, 1, 0, 0, 0);
            }
        }
    }

    /// Destroys every resource of the pass (also a partly built one).
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        crate::vk::live::pool_destroyed(self.pool);
        // SAFETY: as this function's contract says (the pool's sets go with
        // it).
        unsafe {
            for m in self.meshes {
                m.vertices.destroy(ctx);
                m.indices.destroy(ctx);
            }
            for t in self.textures {
                t.destroy(ctx);
            }
            for b in self.globals.into_iter().chain(self.materials) {
                b.destroy(ctx);
            }
            if let Some(w) = self.white {
                w.destroy(ctx);
            }
            ctx.device.destroy_descriptor_pool(self.pool, None);
            self.pipeline.destroy(ctx);
        }
    }
}

/// The scene's materials as the GPU reads them (front and back per
/// material; empty for a scene without materials).
pub fn material_pairs(scene: &Scene) -> Vec<GpuMaterialPair> {
    if scene.materials.is_empty() {
        return Vec::new();
    }
    pack::material_table(scene.materials.iter().map(|m| (&m.front, &m.back)))
}

/// Eye to clip space for Vulkan (depth in [0, 1]); the image's Y flip is done
/// by the viewport.
pub fn projection_matrix(p: &Projection, aspect: f64) -> DMat4 {
    match *p {
        Projection::Perspective { yfov, znear, zfar } => {
            DMat4::perspective_rh(yfov, aspect, znear, zfar)
        }
        Projection::Orthographic {
            xmag,
            ymag,
            znear,
            zfar,
        } => DMat4::orthographic_rh(-xmag, xmag, -ymag, ymag, znear, zfar),
    }
}

/// The normal matrix of `model_view`: the cofactor matrix of its 3×3 part, times
/// the sign of its determinant. It equals the inverse transpose up to a positive
/// scale (normals are renormalized per pixel), and stays finite for singular
/// transforms where the inverse does not exist.
pub fn normal_matrix(model_view: &DMat4) -> [[f32; 4]; 3] {
    let m = DMat3::from_mat4(*model_view);
    let (c0, c1, c2) = (m.x_axis, m.y_axis, m.z_axis);
    // Columns of the cofactor matrix: cof(M) = [c1×c2, c2×c0, c0×c1] as rows of
    // M⁻¹ times det, i.e. the inverse transpose's columns times det.
    let cof = DMat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
    let sign = if m.determinant() < 0.0 { -1.0 } else { 1.0 };
    let n = cof * sign;
    let col = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
    [col(n.x_axis), col(n.y_axis), col(n.z_axis)]
}

/// A G-buffer attachment of the raster pass: cleared to 0 (position.w = 0
/// marks background), stored.
fn color_attachment(view: vk::ImageView) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        })
}

/// The depth attachment: cleared to 1, and stored, because the lighting pass
/// may rebuild positions from depth.
fn depth_attachment(view: vk::ImageView) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        })
}
