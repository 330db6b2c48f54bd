//! The G-buffer pass: a depth-tested raster pipeline (dynamic rendering) that
//! writes the exact G-buffer (seven RGBA32F attachments, layout in
//! `glsl/shared/types.glsl`) for every mesh of a scene.
//!
//! Resources: one vertex and index buffer per mesh, the material table (storage
//! buffer), the G-buffer uniforms (projection, two-sided and color material
//! state), one sampled image per texture plus a 1×1 white one.
use ash::vk;
use glam::{DMat3, DMat4};
use gpu_allocator::MemoryLocation;

use super::targets::{COLOR_FORMAT, DEPTH_FORMAT};
use super::texture::GpuTexture;
use crate::error::{Error, Result, VkContext};
use crate::gpu_types::{DrawConstants, GbufGlobals, GpuMaterial, GpuMaterialPair, Vertex};
use crate::lighting::Material;
use crate::scene::{ColorMaterialMode, MaterialFace, Projection, Scene};
use crate::shader_defs::{
    BINDING_GBUF_GLOBALS, BINDING_GBUF_MATERIALS, BINDING_GBUF_TEXTURE, GBUFFER_COLOR_ATTACHMENTS,
};
use crate::vk::{shader_module, Buffer, Context};

const VERT_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.vert.spv"));
const FRAG_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.frag.spv"));

struct GpuMesh {
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    constants: DrawConstants,
    cull: vk::CullModeFlags,
    front_face: vk::FrontFace,
    texture_set: vk::DescriptorSet,
}

/// The raster pass and the scene's GPU geometry.
pub struct GBufferPass {
    set_layouts: [vk::DescriptorSetLayout; 2],
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    globals_set: vk::DescriptorSet,
    globals: Buffer,
    materials: Buffer,
    textures: Vec<GpuTexture>,
    white: GpuTexture,
    meshes: Vec<GpuMesh>,
}

impl GBufferPass {
    /// Uploads the scene's meshes, materials and textures and builds the pipeline.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let (set_layouts, layout, pipeline) = create_pipeline(ctx)?;
        let set_count = 2 + scene.textures.len() as u32;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: set_count,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(set_count)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        let pool = unsafe { ctx.device.create_descriptor_pool(&pool_info, None) }
            .vk("vkCreateDescriptorPool")?;
        let globals = Buffer::new(
            ctx,
            "gbuffer.globals",
            std::mem::size_of::<GbufGlobals>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let pairs: Vec<GpuMaterialPair> = scene
            .materials
            .iter()
            .map(|m| GpuMaterialPair {
                front: gpu_material(&m.front),
                back: gpu_material(&m.back),
            })
            .collect();
        let pairs = if pairs.is_empty() {
            vec![GpuMaterialPair::default()]
        } else {
            pairs
        };
        let materials = Buffer::with_data(
            ctx,
            "gbuffer.materials",
            bytemuck::cast_slice(&pairs),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let mut pass = GBufferPass {
            set_layouts,
            layout,
            pipeline,
            pool,
            globals_set: vk::DescriptorSet::null(),
            globals,
            materials,
            textures: Vec::new(),
            white: GpuTexture::white(ctx)?,
            meshes: Vec::new(),
        };
        pass.globals_set = pass.allocate_set(ctx, 0)?;
        pass.write_globals_set(ctx);
        for (i, t) in scene.textures.iter().enumerate() {
            pass.textures
                .push(GpuTexture::new(ctx, &format!("texture[{i}]"), t)?);
        }
        pass.white.set = pass.allocate_set(ctx, 1)?;
        pass.white.write_set(ctx);
        for i in 0..pass.textures.len() {
            let set = pass.allocate_set(ctx, 1)?;
            pass.textures[i].set = set;
            pass.textures[i].write_set(ctx);
        }
        pass.upload_meshes(ctx, scene)?;
        Ok(pass)
    }

    fn allocate_set(&self, ctx: &Context, which: usize) -> Result<vk::DescriptorSet> {
        let layouts = [self.set_layouts[which]];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for every set allocated here.
        Ok(
            unsafe { ctx.device.allocate_descriptor_sets(&info) }.vk("vkAllocateDescriptorSets")?
                [0],
        )
    }

    fn write_globals_set(&self, ctx: &Context) {
        let g = [vk::DescriptorBufferInfo {
            buffer: self.globals.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let m = [vk::DescriptorBufferInfo {
            buffer: self.materials.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(self.globals_set)
                .dst_binding(BINDING_GBUF_GLOBALS)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&g),
            vk::WriteDescriptorSet::default()
                .dst_set(self.globals_set)
                .dst_binding(BINDING_GBUF_MATERIALS)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&m),
        ];
        // SAFETY: the set is not in use.
        unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    fn upload_meshes(&mut self, ctx: &Context, scene: &Scene) -> Result<()> {
        for (i, mesh) in scene.meshes.iter().enumerate() {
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
                return Err(Error::Invalid(format!(
                    "mesh {}: index {bad} out of range",
                    mesh.name
                )));
            }
            let vb = Buffer::with_data(
                ctx,
                &format!("mesh[{i}].vertices"),
                bytemuck::cast_slice(&vertices),
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?;
            let ib = Buffer::with_data(
                ctx,
                &format!("mesh[{i}].indices"),
                bytemuck::cast_slice(&mesh.indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
            );
            let ib = match ib {
                Ok(b) => b,
                Err(e) => {
                    vb.destroy(ctx);
                    return Err(e);
                }
            };
            let det = DMat3::from_mat4(mesh.world).determinant();
            let double_sided = material.map(|m| m.double_sided).unwrap_or(false);
            self.meshes.push(GpuMesh {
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
                texture_set: match texture {
                    Some(t) => self
                        .textures
                        .get(t)
                        .map(|t| t.set)
                        .unwrap_or(self.white.set),
                    None => self.white.set,
                },
            });
        }
        Ok(())
    }

    /// Writes the per-frame uniforms and draw constants for `scene`'s camera.
    pub fn update(&mut self, scene: &Scene, extent: vk::Extent2D) -> Result<()> {
        let aspect = extent.width as f64 / extent.height as f64;
        let projection = projection_matrix(&scene.camera.projection, aspect);
        let cm = scene.color_material;
        let globals = GbufGlobals {
            projection: projection.as_mat4().to_cols_array(),
            flags: [
                scene.lighting.light_model.two_side as u32,
                cm.is_some() as u32,
                cm.map(|c| match c.face {
                    MaterialFace::Front => 0,
                    MaterialFace::Back => 1,
                    MaterialFace::FrontAndBack => 2,
                })
                .unwrap_or(0),
                cm.map(|c| match c.mode {
                    ColorMaterialMode::Ambient => 0,
                    ColorMaterialMode::Diffuse => 1,
                    ColorMaterialMode::Specular => 2,
                    ColorMaterialMode::Emission => 3,
                    ColorMaterialMode::AmbientAndDiffuse => 4,
                })
                .unwrap_or(0),
            ],
        };
        self.globals.write(0, bytemuck::bytes_of(&globals))?;
        for (gpu, mesh) in self.meshes.iter_mut().zip(&scene.meshes) {
            let model_view = scene.camera.view * mesh.world;
            gpu.constants.model_view = model_view.as_mat4().to_cols_array();
            gpu.constants.normal_matrix = normal_matrix(&model_view);
        }
        Ok(())
    }

    /// Records the raster pass. The G-buffer attachments must be in
    /// `COLOR_ATTACHMENT_OPTIMAL` and the depth image in
    /// `DEPTH_ATTACHMENT_OPTIMAL`; all are cleared (position.w = 0 marks background).
    pub fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, targets: &super::targets::Targets) {
        let extent = targets.extent;
        let colors: Vec<vk::RenderingAttachmentInfo> = targets
            .gbuffer
            .iter()
            .map(|img| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(img.view)
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue {
                        color: vk::ClearColorValue { float32: [0.0; 4] },
                    })
            })
            .collect();
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(targets.depth.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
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
        // SAFETY: `cmd` is recording; every bound object belongs to this pass and
        // outlives the submission (the renderer waits for each frame).
        unsafe {
            d.cmd_begin_rendering(cmd, &info);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[area]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[self.globals_set],
                &[],
            );
            for mesh in &self.meshes {
                if mesh.index_count == 0 {
                    continue;
                }
                d.cmd_set_cull_mode(cmd, mesh.cull);
                d.cmd_set_front_face(cmd, mesh.front_face);
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.layout,
                    1,
                    &[mesh.texture_set],
                    &[],
                );
                d.cmd_push_constants(
                    cmd,
                    self.layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::bytes_of(&mesh.constants),
                );
                d.cmd_bind_vertex_buffers(cmd, 0, &[mesh.vertices.raw], &[0]);
                d.cmd_bind_index_buffer(cmd, mesh.indices.raw, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(cmd, mesh.index_count, 1, 0, 0, 0);
            }
            d.cmd_end_rendering(cmd);
        }
    }

    /// Destroys every resource of the pass.
    pub fn destroy(self, ctx: &Context) {
        for m in self.meshes {
            m.vertices.destroy(ctx);
            m.indices.destroy(ctx);
        }
        for t in self.textures {
            t.destroy(ctx);
        }
        self.white.destroy(ctx);
        self.globals.destroy(ctx);
        self.materials.destroy(ctx);
        // SAFETY: no pending submission uses these objects.
        unsafe {
            ctx.device.destroy_descriptor_pool(self.pool, None);
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            for l in self.set_layouts {
                ctx.device.destroy_descriptor_set_layout(l, None);
            }
        }
    }
}

fn gpu_material(m: &Material) -> GpuMaterial {
    GpuMaterial {
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        emission: m.emission,
        params: [m.shininess, 0.0, 0.0, 0.0],
    }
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

type PipelineParts = (
    [vk::DescriptorSetLayout; 2],
    vk::PipelineLayout,
    vk::Pipeline,
);

fn create_pipeline(ctx: &Context) -> Result<PipelineParts> {
    let d = &ctx.device;
    let frag_vert = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let set0 = [
        vk::DescriptorSetLayoutBinding::default()
            .binding(BINDING_GBUF_GLOBALS)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)
            .stage_flags(frag_vert),
        vk::DescriptorSetLayoutBinding::default()
            .binding(BINDING_GBUF_MATERIALS)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT),
    ];
    let set1 = [vk::DescriptorSetLayoutBinding::default()
        .binding(BINDING_GBUF_TEXTURE)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .descriptor_count(1)
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
    // SAFETY: valid device and create infos (for every call in this function).
    let l0 = unsafe {
        d.create_descriptor_set_layout(
            &vk::DescriptorSetLayoutCreateInfo::default().bindings(&set0),
            None,
        )
    }
    .vk("vkCreateDescriptorSetLayout")?;
    let l1 = unsafe {
        d.create_descriptor_set_layout(
            &vk::DescriptorSetLayoutCreateInfo::default().bindings(&set1),
            None,
        )
    }
    .vk("vkCreateDescriptorSetLayout")?;
    let layouts = [l0, l1];
    let push = [vk::PushConstantRange {
        stage_flags: frag_vert,
        offset: 0,
        size: std::mem::size_of::<DrawConstants>() as u32,
    }];
    let layout_info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&layouts)
        .push_constant_ranges(&push);
    let layout =
        unsafe { d.create_pipeline_layout(&layout_info, None) }.vk("vkCreatePipelineLayout")?;
    let vert = shader_module(ctx, "gbuffer.vert", VERT_SPV)?;
    let frag = shader_module(ctx, "gbuffer.frag", FRAG_SPV)?;
    let pipeline = build_graphics_pipeline(ctx, layout, vert, frag);
    unsafe {
        d.destroy_shader_module(vert, None);
        d.destroy_shader_module(frag, None);
    }
    let pipeline = pipeline?;
    ctx.set_name(pipeline, "gbuffer");
    Ok((layouts, layout, pipeline))
}

fn build_graphics_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    vert: vk::ShaderModule,
    frag: vk::ShaderModule,
) -> Result<vk::Pipeline> {
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main"),
    ];
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attr = |location, format, offset| vk::VertexInputAttributeDescription {
        location,
        binding: 0,
        format,
        offset,
    };
    let attributes = [
        attr(0, vk::Format::R32G32B32_SFLOAT, 0),
        attr(1, vk::Format::R32G32B32_SFLOAT, 12),
        attr(2, vk::Format::R32G32B32A32_SFLOAT, 24),
        attr(3, vk::Format::R32G32_SFLOAT, 40),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::LESS);
    let blend_one = vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA);
    let blends = [blend_one; GBUFFER_COLOR_ATTACHMENTS as usize];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blends);
    let dynamic = [
        vk::DynamicState::VIEWPORT,
        vk::DynamicState::SCISSOR,
        vk::DynamicState::CULL_MODE,
        vk::DynamicState::FRONT_FACE,
    ];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
    let formats = [COLOR_FORMAT; GBUFFER_COLOR_ATTACHMENTS as usize];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&formats)
        .depth_attachment_format(DEPTH_FORMAT);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every pointer in `info` lives until the call returns.
    let pipelines = unsafe {
        ctx.device
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    }
    .map_err(|(_, r)| r)
    .vk("vkCreateGraphicsPipelines")?;
    Ok(pipelines[0])
}
