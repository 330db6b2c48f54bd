//! The lighting pass: a compute pipeline that reads the G-buffer (sampled),
//! the lights and light model from a uniform buffer (GL mode) or the lights
//! from a uniform texel buffer (many-light mode), and writes the lit color into
//! the RGBA32F output image. Tiled many-light mode adds a culling pass
//! (`glsl/cull.comp`) that writes each tile's light mask into a storage
//! buffer, read by the lighting pass; both share one descriptor set.
//!
//! Image layouts: every G-buffer attachment must be in
//! `SHADER_READ_ONLY_OPTIMAL` (it is sampled with `texelFetch`, which reads
//! every format the variants use), the depth buffer (when positions are rebuilt
//! from it) in `READ_ONLY_OPTIMAL`, and the output in `GENERAL` when
//! [`LightingPass::record`] runs; writes to them must be made visible to
//! `COMPUTE_SHADER` reads beforehand. [`LightingPass::record_cull`] records the
//! culling pass and the barrier that makes its masks visible to the lighting
//! pass; it records nothing outside tiled mode.
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::features::Features;
use super::targets::Targets;
use crate::error::{Result, VkContext};
use crate::gpu_types::{GpuLight, GpuMaterialPair, ShadeGlobals, ShadeUniforms};
use crate::lighting::{cutoff, ColorControl, Culling, FogCoord, FogMode, Light, LightingParams};
use crate::shader_defs::{
    BINDING_SHADE_DEPTH, BINDING_SHADE_GBUFFER0, BINDING_SHADE_LIGHTS, BINDING_SHADE_MATERIALS,
    BINDING_SHADE_OUTPUT, BINDING_SHADE_TILES, BINDING_SHADE_UNIFORMS, LIGHT_TEXELS, MAX_GL_LIGHTS,
    SHADE_GROUP_X, SHADE_GROUP_Y, TILE_SIZE,
};
use crate::vk::sync::memory_barrier;
use crate::vk::{shader_module, Buffer, Context};

/// The tile masks of the last frame (see [`LightingPass::tile_masks`]).
pub struct TileMasks<'a> {
    /// The storage buffer.
    pub buffer: &'a Buffer,
    /// Mask words per tile (one bit per light).
    pub mask_words: u32,
    /// Words per tile: the mask, then the summary words.
    pub stride: u32,
    /// Tiles, row-major.
    pub tiles: u64,
}

/// The compute lighting pass.
pub struct LightingPass {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    /// Per frame in flight: a descriptor set, its uniform buffer and (in
    /// many-light mode) its light buffer and view.
    sets: Vec<vk::DescriptorSet>,
    uniforms: Vec<Buffer>,
    table: Option<Buffer>,
    table_view: vk::BufferView,
    sampler: vk::Sampler,
    channels: u32,
    depth: bool,
    many: Option<Culling>,
    /// Many-light mode: the light texel buffers (room for `capacity` lights).
    light_buffers: Vec<Buffer>,
    light_views: Vec<vk::BufferView>,
    capacity: u32,
    /// Tiled mode: the culling pipeline and the tile masks.
    cull_pipeline: vk::Pipeline,
    tiles: Option<Buffer>,
    /// Lights and extent of the last [`LightingPass::update`].
    lights: u32,
    extent: vk::Extent2D,
    /// Buffers replaced while earlier frames may still use them.
    retired: Vec<Buffer>,
    /// The views of the last [`LightingPass::bind_views`]: G-buffer, depth, output.
    views: Option<(Vec<vk::ImageView>, Option<vk::ImageView>, vk::ImageView)>,
    /// Per slot: its set still points at older views / an older tile buffer.
    /// Sets are rewritten only in [`LightingPass::update`] of their own
    /// slot, when the slot's previous frame has completed.
    views_stale: Vec<bool>,
    tiles_stale: Vec<bool>,
}

impl LightingPass {
    /// Creates the variant of `features` (its G-buffer layout and, when
    /// specialized, its compiled-in features) and its descriptor set. With a
    /// material table, `materials` fills it. A failure half way destroys what
    /// was built.
    pub fn new(ctx: &Context, features: &Features, materials: &[GpuMaterialPair]) -> Result<Self> {
        LightingPass::with_frames(ctx, features, materials, 1)
    }

    /// Like [`LightingPass::new`], with per-frame uniforms (and light
    /// buffers) for `frames` frames in flight: [`LightingPass::update`] and
    /// the `record` calls take the frame's slot, `0..frames`.
    pub fn with_frames(
        ctx: &Context,
        features: &Features,
        materials: &[GpuMaterialPair],
        frames: usize,
    ) -> Result<Self> {
        let mut pass = LightingPass {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
            uniforms: Vec::new(),
            table: None,
            table_view: vk::BufferView::null(),
            sampler: vk::Sampler::null(),
            channels: features.channels().len() as u32,
            depth: features.variant.position == super::features::PositionFormat::Depth,
            many: features.many,
            light_buffers: Vec::new(),
            light_views: Vec::new(),
            capacity: features.many_capacity,
            cull_pipeline: vk::Pipeline::null(),
            tiles: None,
            lights: 0,
            extent: vk::Extent2D::default(),
            retired: Vec::new(),
            views: None,
            views_stale: Vec::new(),
            tiles_stale: Vec::new(),
        };
        match pass.build(ctx, features, materials, frames.max(1) as u32) {
            Ok(()) => Ok(pass),
            Err(e) => {
                pass.destroy(ctx);
                Err(e)
            }
        }
    }

    fn build(
        &mut self,
        ctx: &Context,
        features: &Features,
        materials: &[GpuMaterialPair],
        frames: u32,
    ) -> Result<()> {
        let mut bindings = vec![
            binding(
                BINDING_SHADE_UNIFORMS,
                vk::DescriptorType::UNIFORM_BUFFER,
                1,
            ),
            binding(
                BINDING_SHADE_GBUFFER0,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                self.channels,
            ),
            binding(BINDING_SHADE_OUTPUT, vk::DescriptorType::STORAGE_IMAGE, 1),
        ];
        if features.material_table {
            bindings.push(binding(
                BINDING_SHADE_MATERIALS,
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
                1,
            ));
        }
        if self.depth {
            bindings.push(binding(
                BINDING_SHADE_DEPTH,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                1,
            ));
        }
        if self.many.is_some() {
            bindings.push(binding(
                BINDING_SHADE_LIGHTS,
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
                1,
            ));
        }
        if self.many == Some(Culling::Tiled) {
            bindings.push(binding(
                BINDING_SHADE_TILES,
                vk::DescriptorType::STORAGE_BUFFER,
                1,
            ));
            let words = features.many_capacity.div_ceil(32);
            let shared = 4 * (words + words.div_ceil(32) + 6) as u64;
            let max = ctx.properties.limits.max_compute_shared_memory_size as u64;
            if shared > max {
                return Err(crate::Error::MissingFeature(format!(
                    "{shared} bytes of compute shared memory for the tile masks of {} lights (the device has {max})",
                    features.many_capacity
                )));
            }
        }
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        let d = &ctx.device;
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        // SAFETY: valid device and create info.
        self.sampler = unsafe { d.create_sampler(&sampler_info, None) }.vk("vkCreateSampler")?;
        ctx.set_name(self.sampler, "shade.gbuffer_sampler");
        // SAFETY: valid device and create infos (for all unsafe calls below).
        self.set_layout = unsafe { d.create_descriptor_set_layout(&info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        ctx.set_name(self.set_layout, "shade.set0");
        let set_layouts = [self.set_layout];
        let layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        self.layout =
            unsafe { d.create_pipeline_layout(&layout_info, None) }.vk("vkCreatePipelineLayout")?;
        ctx.set_name(self.layout, "shade.layout");
        let defines = features.defines();
        self.pipeline = compute_pipeline(ctx, "shade.comp", &defines, self.layout)?;
        if self.many == Some(Culling::Tiled) {
            self.cull_pipeline = compute_pipeline(ctx, "cull.comp", &defines, self.layout)?;
        }
        let size = |ty, n: u32| vk::DescriptorPoolSize {
            ty,
            descriptor_count: n * frames,
        };
        let sizes = [
            size(vk::DescriptorType::UNIFORM_BUFFER, 1),
            size(vk::DescriptorType::STORAGE_IMAGE, 1),
            size(
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                self.channels + 1,
            ),
            size(vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 2),
            size(vk::DescriptorType::STORAGE_BUFFER, 1),
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(frames)
            .pool_sizes(&sizes);
        self.pool =
            unsafe { d.create_descriptor_pool(&pool_info, None) }.vk("vkCreateDescriptorPool")?;
        ctx.set_name(self.pool, "shade.descriptors");
        let all_layouts = vec![self.set_layout; frames as usize];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&all_layouts);
        self.sets = unsafe { d.allocate_descriptor_sets(&alloc) }.vk("vkAllocateDescriptorSets")?;
        let size = std::mem::size_of::<ShadeUniforms>() as u64;
        let usage = vk::BufferUsageFlags::UNIFORM_BUFFER;
        for (k, set) in self.sets.iter().enumerate() {
            let name = format!("shade.uniforms[{k}]");
            let uniforms = Buffer::new(ctx, &name, size, usage, MemoryLocation::CpuToGpu)?;
            let buffer_info = [vk::DescriptorBufferInfo {
                buffer: uniforms.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }];
            self.uniforms.push(uniforms);
            let write = vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(BINDING_SHADE_UNIFORMS)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&buffer_info);
            unsafe { d.update_descriptor_sets(&[write], &[]) };
        }
        if features.material_table {
            self.build_table(ctx, materials)?;
        }
        if self.many.is_some() {
            self.build_light_buffer(ctx)?;
        }
        Ok(())
    }

    /// The many-light mode's light buffer: a uniform texel buffer (RGBA32F,
    /// [`LIGHT_TEXELS`] per light), written by the host each frame. Texel
    /// buffers are one of lavapipe's fast paths for per-light data.
    fn build_light_buffer(&mut self, ctx: &Context) -> Result<()> {
        let texels = self.capacity as u64 * LIGHT_TEXELS as u64;
        let max = ctx.properties.limits.max_texel_buffer_elements as u64;
        if texels > max {
            return Err(crate::Error::MissingFeature(format!(
                "maxTexelBufferElements >= {texels} for {} lights (the device has {max})",
                self.capacity
            )));
        }
        for (k, set) in self.sets.clone().iter().enumerate() {
            let buffer = Buffer::new(
                ctx,
                &format!("shade.lights[{k}]"),
                texels * 16,
                vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            let info = vk::BufferViewCreateInfo::default()
                .buffer(buffer.raw)
                .format(vk::Format::R32G32B32A32_SFLOAT)
                .offset(0)
                .range(vk::WHOLE_SIZE);
            self.light_buffers.push(buffer);
            // SAFETY: the buffer was created with UNIFORM_TEXEL_BUFFER usage.
            let view =
                unsafe { ctx.device.create_buffer_view(&info, None) }.vk("vkCreateBufferView")?;
            self.light_views.push(view);
            ctx.set_name(view, "shade.lights");
            let views = [view];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(BINDING_SHADE_LIGHTS)
                .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                .texel_buffer_view(&views);
            // SAFETY: the set is not in use yet.
            unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
        }
        Ok(())
    }

    /// Tiled mode: makes the tile-mask buffer hold `bytes`. A smaller one is
    /// retired (frames recorded before may still use it), and every slot's
    /// set is repointed at its slot's next `update`.
    fn ensure_tiles(&mut self, ctx: &Context, bytes: u64) -> Result<()> {
        if self.tiles.as_ref().is_some_and(|t| t.size >= bytes) {
            return Ok(());
        }
        let max = ctx.properties.limits.max_storage_buffer_range as u64;
        if bytes > max {
            return Err(crate::Error::MissingFeature(format!(
                "the tile light masks need {} MiB for {} lights at {}x{} (maxStorageBufferRange is {} MiB); \
                 use fewer lights, a lower resolution or brute-force culling",
                bytes.div_ceil(1 << 20),
                self.lights,
                self.extent.width,
                self.extent.height,
                max >> 20
            )));
        }
        if let Some(old) = self.tiles.take() {
            // Frames recorded before may still read it: freed by the owner
            // once they completed (LightingPass::take_retired).
            self.retired.push(old);
        }
        let tiles = Buffer::new(
            ctx,
            "cull.tile_masks",
            bytes.max(4),
            // TRANSFER_SRC: Renderer::tile_light_counts reads the masks back.
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        self.tiles = Some(tiles);
        self.tiles_stale = vec![true; self.sets.len()];
        Ok(())
    }

    /// The material table as a uniform texel buffer (RGBA32F), one of the fast
    /// paths for per-pixel lookups on lavapipe.
    fn build_table(&mut self, ctx: &Context, materials: &[GpuMaterialPair]) -> Result<()> {
        let one = [GpuMaterialPair::default()];
        let materials = if materials.is_empty() {
            &one[..]
        } else {
            materials
        };
        let texels = materials.len() as u64 * crate::shader_defs::MATERIAL_TABLE_TEXELS as u64;
        let max = ctx.properties.limits.max_texel_buffer_elements as u64;
        if texels > max {
            return Err(crate::Error::MissingFeature(format!(
                "maxTexelBufferElements >= {texels} for a table of {} materials (the device has {max}); \
                 use per-pixel materials (gbuffer.material f32)",
                materials.len()
            )));
        }
        let usage = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let table = Buffer::device_local(
            ctx,
            "shade.materials",
            bytemuck::cast_slice(materials),
            usage,
        )?;
        let info = vk::BufferViewCreateInfo::default()
            .buffer(table.raw)
            .format(vk::Format::R32G32B32A32_SFLOAT)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        self.table = Some(table);
        // SAFETY: the buffer was created with UNIFORM_TEXEL_BUFFER usage.
        self.table_view =
            unsafe { ctx.device.create_buffer_view(&info, None) }.vk("vkCreateBufferView")?;
        ctx.set_name(self.table_view, "shade.materials");
        let views = [self.table_view];
        for set in &self.sets {
            let write = vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(BINDING_SHADE_MATERIALS)
                .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                .texel_buffer_view(&views);
            // SAFETY: the set is not in use yet.
            unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
        }
        Ok(())
    }

    /// Points the descriptor set at `targets` (call again after a resize).
    pub fn bind_targets(&mut self, ctx: &Context, targets: &Targets) -> Result<()> {
        let views: Vec<vk::ImageView> = targets.gbuffer.iter().map(|i| i.view).collect();
        self.bind_views(ctx, &views, Some(targets.depth.view), targets.output.view)
    }

    /// Points the descriptor set at image views the caller owns: one view per
    /// G-buffer channel of the pass's layout ([`Features::channels`], in
    /// order, in the formats of [`Features::format`]; for
    /// [`Features::general`] the seven RGBA32F channels of the exact layout),
    /// the depth buffer when positions are rebuilt from depth, and an RGBA32F
    /// storage image for the result. Layouts when the pass runs: G-buffer
    /// `SHADER_READ_ONLY_OPTIMAL`, depth `READ_ONLY_OPTIMAL`, output
    /// `GENERAL` (see the module docs). Each frame slot's set is repointed at
    /// the slot's next [`LightingPass::update`], so frames in flight keep
    /// the views they were recorded with.
    pub fn bind_views(
        &mut self,
        _ctx: &Context,
        gbuffer: &[vk::ImageView],
        depth: Option<vk::ImageView>,
        output: vk::ImageView,
    ) -> Result<()> {
        if gbuffer.len() as u32 != self.channels {
            return Err(crate::Error::Invalid(format!(
                "the lighting pass reads {} G-buffer attachments, {} views were given",
                self.channels,
                gbuffer.len()
            )));
        }
        if self.depth && depth.is_none() {
            return Err(crate::Error::Invalid(
                "this lighting pass rebuilds positions from depth: a depth view is needed".into(),
            ));
        }
        self.views = Some((gbuffer.to_vec(), depth, output));
        self.views_stale = vec![true; self.sets.len()];
        Ok(())
    }

    /// Rewrites slot `slot`'s set where it points at replaced views or tile
    /// buffer (its previous frame has completed).
    fn flush(&mut self, ctx: &Context, slot: usize) {
        let set = self.sets[slot];
        if self.views_stale.get(slot).copied().unwrap_or(false) {
            if let Some((gbuffer, depth, output)) = &self.views {
                write_views(ctx, set, self.sampler, self.depth, gbuffer, *depth, *output);
            }
            self.views_stale[slot] = false;
        }
        if self.tiles_stale.get(slot).copied().unwrap_or(false) {
            if let Some(tiles) = &self.tiles {
                let info = [vk::DescriptorBufferInfo {
                    buffer: tiles.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }];
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(BINDING_SHADE_TILES)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(&info);
                // SAFETY: the slot's previous frame has completed.
                unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
            }
            self.tiles_stale[slot] = false;
        }
    }

    /// Buffers this pass replaced (tile masks after a resize or more
    /// lights). The owner frees them once every frame recorded before has
    /// completed.
    pub fn take_retired(&mut self) -> Vec<Buffer> {
        std::mem::take(&mut self.retired)
    }

    /// Writes the lights and light model for the next dispatch of frame slot
    /// `slot` (whose previous frame must have completed), and points the
    /// slot's set at the current views. `inv_projection` (clip to eye space,
    /// column-major) rebuilds positions
    /// from depth. In many-light mode, `epsilon` is the cut-off threshold
    /// ([`crate::lighting::ManyLights::epsilon`]; GL mode ignores it).
    pub fn update(
        &mut self,
        ctx: &Context,
        slot: usize,
        params: &LightingParams,
        epsilon: f64,
        extent: vk::Extent2D,
        inv_projection: [f32; 16],
    ) -> Result<()> {
        let mut uniforms = match self.many {
            None => shade_uniforms(params, extent)?,
            Some(_) => {
                let n = params.lights.len();
                if n > self.capacity as usize {
                    return Err(crate::Error::Invalid(format!(
                        "{n} lights given; this lighting pass was built for at most {}",
                        self.capacity
                    )));
                }
                let lights = many_lights(&params.lights, epsilon)?;
                self.light_buffers[slot].write(0, bytemuck::cast_slice(&lights))?;
                let mut u = ShadeUniforms {
                    globals: globals(params, extent),
                    ..Default::default()
                };
                let words = (n as u32).div_ceil(32);
                let summary = words.div_ceil(32);
                u.globals.many = [n as u32, words, extent.width.div_ceil(TILE_SIZE), summary];
                self.lights = n as u32;
                self.extent = extent;
                if self.many == Some(Culling::Tiled) {
                    let tiles = extent.width.div_ceil(TILE_SIZE) as u64
                        * extent.height.div_ceil(TILE_SIZE) as u64;
                    self.ensure_tiles(ctx, tiles * (words + summary) as u64 * 4)?;
                }
                u
            }
        };
        uniforms.inv_projection = inv_projection;
        uniforms.eye_to_world = params
            .eye_to_world
            .unwrap_or(glam::DMat4::IDENTITY)
            .as_mat4()
            .to_cols_array();
        self.flush(ctx, slot);
        self.uniforms[slot].write(0, bytemuck::bytes_of(&uniforms))
    }

    /// Frame slots (frames in flight) this pass was built for.
    pub fn frames(&self) -> usize {
        self.sets.len()
    }

    /// Tiled many-light mode: records the culling pass (one workgroup per
    /// tile) and the barrier before the lighting pass reads its masks.
    /// Records nothing in the other modes. Call [`LightingPass::update`] first.
    pub fn record_cull(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        slot: usize,
        extent: vk::Extent2D,
    ) {
        if self.many != Some(Culling::Tiled) {
            return;
        }
        // The previous frame's culling pass wrote, and its lighting pass read,
        // the masks this pass overwrites.
        memory_barrier(
            ctx,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
        );
        self.dispatch(
            ctx,
            cmd,
            self.cull_pipeline,
            slot,
            extent,
            (TILE_SIZE, TILE_SIZE),
        );
        memory_barrier(
            ctx,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_READ,
            ),
        );
    }

    /// Whether this pass has a culling pass ([`LightingPass::record_cull`]).
    pub fn has_cull(&self) -> bool {
        self.many == Some(Culling::Tiled)
    }

    /// Records the dispatch (one invocation per pixel; one workgroup per tile
    /// in tiled mode).
    pub fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, slot: usize, extent: vk::Extent2D) {
        let group = if self.has_cull() {
            (TILE_SIZE, TILE_SIZE)
        } else {
            (SHADE_GROUP_X, SHADE_GROUP_Y)
        };
        self.dispatch(ctx, cmd, self.pipeline, slot, extent, group);
    }

    /// Binds `pipeline` with slot `slot`'s set and dispatches one workgroup
    /// per `group` pixels of `extent`.
    fn dispatch(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        slot: usize,
        extent: vk::Extent2D,
        group: (u32, u32),
    ) {
        // SAFETY: `cmd` is recording outside a render pass; the set matches the layout.
        unsafe {
            ctx.device
                .cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
            ctx.device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[self.sets[slot]],
                &[],
            );
            ctx.device.cmd_dispatch(
                cmd,
                extent.width.div_ceil(group.0),
                extent.height.div_ceil(group.1),
                1,
            );
        }
    }

    /// Tiled mode: the tile-mask buffer as the last [`LightingPass::update`]
    /// laid it out (for read-back in tests and statistics).
    pub fn tile_masks(&self) -> Option<TileMasks<'_>> {
        let mask_words = self.lights.div_ceil(32);
        self.tiles.as_ref().map(|buffer| TileMasks {
            buffer,
            mask_words,
            stride: mask_words + mask_words.div_ceil(32),
            tiles: self.extent.width.div_ceil(TILE_SIZE) as u64
                * self.extent.height.div_ceil(TILE_SIZE) as u64,
        })
    }

    /// Destroys the pipeline, descriptors and uniform buffer (also of a partly built pass).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: no pending submission uses these objects.
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline(self.cull_pipeline, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device.destroy_descriptor_pool(self.pool, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
        // SAFETY: no pending submission uses the view or the sampler.
        unsafe {
            ctx.device.destroy_buffer_view(self.table_view, None);
            for v in &self.light_views {
                ctx.device.destroy_buffer_view(*v, None);
            }
            ctx.device.destroy_sampler(self.sampler, None);
        }
        for b in self
            .uniforms
            .into_iter()
            .chain(self.light_buffers)
            .chain(self.retired)
            .chain([self.table, self.tiles].into_iter().flatten())
        {
            b.destroy(ctx);
        }
    }
}

fn binding(
    index: u32,
    ty: vk::DescriptorType,
    count: u32,
) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(index)
        .descriptor_type(ty)
        .descriptor_count(count)
        .stage_flags(vk::ShaderStageFlags::COMPUTE)
}

/// Points `set` at the G-buffer, depth and output views.
fn write_views(
    ctx: &Context,
    set: vk::DescriptorSet,
    sampler: vk::Sampler,
    rebuilds_depth: bool,
    gbuffer: &[vk::ImageView],
    depth: Option<vk::ImageView>,
    output: vk::ImageView,
) {
    let gbuffer: Vec<vk::DescriptorImageInfo> = gbuffer
        .iter()
        .map(|view| vk::DescriptorImageInfo {
            image_view: *view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            sampler,
        })
        .collect();
    let depth = [vk::DescriptorImageInfo {
        image_view: depth.unwrap_or(vk::ImageView::null()),
        image_layout: vk::ImageLayout::READ_ONLY_OPTIMAL,
        sampler,
    }];
    let output = [vk::DescriptorImageInfo {
        image_view: output,
        image_layout: vk::ImageLayout::GENERAL,
        ..Default::default()
    }];
    let mut writes = vec![
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(BINDING_SHADE_GBUFFER0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&gbuffer),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(BINDING_SHADE_OUTPUT)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&output),
    ];
    if rebuilds_depth {
        writes.push(
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(BINDING_SHADE_DEPTH)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&depth),
        );
    }
    // SAFETY: the set is not in use by a pending submission.
    unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
}

/// Creates a compute pipeline from `file` with `defines`.
fn compute_pipeline(
    ctx: &Context,
    file: &str,
    defines: &[(String, String)],
    layout: vk::PipelineLayout,
) -> Result<vk::Pipeline> {
    let spirv = super::shaders::compile(file, defines)?;
    let module = shader_module(ctx, file, &spirv)?;
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main");
    let info = vk::ComputePipelineCreateInfo::default()
        .stage(stage)
        .layout(layout);
    // SAFETY: valid device, module and layout.
    let pipeline = unsafe {
        ctx.device
            .create_compute_pipelines(ctx.pipeline_cache, &[info], None)
    }
    .map_err(|(_, r)| r)
    .vk("vkCreateComputePipelines");
    // SAFETY: the module is no longer needed once the pipeline exists.
    unsafe { ctx.device.destroy_shader_module(module, None) };
    let pipeline = pipeline?[0];
    ctx.set_name(pipeline, file);
    Ok(pipeline)
}

/// Light `i` as the shaders read it: values that need more than float32 (the
/// cosine of the cutoff, the unit spot direction, xyz / w) computed in float64.
/// `radius` is the many-light cut-off radius (stored in `spot.z`).
fn gpu_light(i: usize, l: &Light, radius: f32) -> Result<GpuLight> {
    // Positional lights: xyz / w in float64, so a tiny or huge w cannot
    // overflow in the shader; the shader then sees w = 1.
    let position = if l.is_directional() {
        l.position
    } else {
        let w = l.position[3] as f64;
        let p = [0, 1, 2].map(|k| (l.position[k] as f64 / w) as f32);
        if p.iter().any(|c| !c.is_finite()) {
            return Err(crate::Error::Invalid(format!(
                "lights[{i}].position: xyz / w = ({}, {}, {}) / {w} does not fit float32",
                l.position[0], l.position[1], l.position[2]
            )));
        }
        [p[0], p[1], p[2], 1.0]
    };
    // GL spot: its cone and exponent. Warn: its exponent, optional cone and flaps.
    let (is_spot, cone_deg, exponent) = match &l.warn {
        Some(w) => (true, w.cone_deg.unwrap_or(180.0), w.exponent),
        None => (l.spot_cutoff != 180.0, l.spot_cutoff, l.spot_exponent),
    };
    let has_cone = is_spot && cone_deg != 180.0;
    let has_flaps = l.warn.is_some_and(|w| w.has_flaps());
    let flags = has_cone as u32 | (l.attenuation_clamp as u32) << 1 | (has_flaps as u32) << 2;
    let flap = |k: usize, side: usize| match l.warn.and_then(|w| w.flaps[k]) {
        Some(f) => f[side],
        None if side == 0 => f32::NEG_INFINITY,
        None => f32::INFINITY,
    };
    let d = l.spot_direction.map(f64::from);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let dir = if len > 0.0 {
        d.map(|c| (c / len) as f32)
    } else {
        [0.0; 3]
    };
    // cos(90°) is exactly 0 (float64 cos(π/2) is 6e-17, which would move
    // the cone's boundary off the light's plane).
    let cutoff = (cone_deg as f64).to_radians();
    let cos_cutoff = if cone_deg == 90.0 {
        0.0
    } else {
        cutoff.cos() as f32
    };
    let sin2_cutoff = (cutoff.sin() * cutoff.sin()) as f32;
    Ok(GpuLight {
        ambient: l.ambient,
        diffuse: l.diffuse,
        specular: l.specular,
        position,
        spot_direction: [dir[0], dir[1], dir[2], cos_cutoff],
        attenuation: [
            l.attenuation[0],
            l.attenuation[1],
            l.attenuation[2],
            exponent,
        ],
        spot: [is_spot as u32 as f32, sin2_cutoff, radius, flags as f32],
        flap_min: [flap(0, 0), flap(1, 0), flap(2, 0), 0.0],
        flap_max: [flap(0, 1), flap(1, 1), flap(2, 1), 0.0],
    })
}

/// The many-light mode's light buffer contents: every light with its cut-off
/// radius at `epsilon` (float64, rounded up to float32; +inf where the light
/// is never culled).
pub fn many_lights(lights: &[Light], epsilon: f64) -> Result<Vec<GpuLight>> {
    let radii = cutoff::radii(lights, epsilon);
    lights
        .iter()
        .zip(radii)
        .enumerate()
        .map(|(i, (l, r))| gpu_light(i, l, cutoff::radius_f32(r)))
        .collect()
}

/// Prepares the uniform block of GL mode (at most [`MAX_GL_LIGHTS`] lights).
pub fn shade_uniforms(params: &LightingParams, extent: vk::Extent2D) -> Result<ShadeUniforms> {
    if params.lights.len() > MAX_GL_LIGHTS as usize {
        return Err(crate::Error::Invalid(format!(
            "{} lights given; GL mode has at most {MAX_GL_LIGHTS}",
            params.lights.len()
        )));
    }
    let mut u = ShadeUniforms::default();
    for (i, (slot, l)) in u.lights.iter_mut().zip(&params.lights).enumerate() {
        *slot = gpu_light(i, l, f32::INFINITY)?;
    }
    u.globals = globals(params, extent);
    Ok(u)
}

/// The scene-wide uniforms (1/(end − start) of fog in float64).
fn globals(params: &LightingParams, extent: vk::Extent2D) -> ShadeGlobals {
    let m = &params.light_model;
    let (fog_color, fog_params, fog_mode) = match &params.fog {
        None => ([0.0; 4], [0.0; 4], [0u32, 0]),
        Some(f) => {
            let inv_range = 1.0 / (f.end as f64 - f.start as f64);
            let mode = match f.mode {
                FogMode::Linear => 1,
                FogMode::Exp => 2,
                FogMode::Exp2 => 3,
                FogMode::DepthCue => 4,
            };
            let coord = match f.coord {
                FogCoord::EyeZ => 0,
                FogCoord::EyeDistance => 1,
            };
            // GL clamps the fog color to [0, 1] when it is specified.
            let color = f.color.map(|c| c.clamp(0.0, 1.0));
            let params = if f.mode == FogMode::DepthCue {
                // z_b, s_b, (s_f − s_b) / (z_f − z_b), s_f.
                let (sf, sb) = (f.front_scale as f64, f.back_scale as f64);
                let slope = (sf - sb) / (f.start as f64 - f.end as f64);
                [f.end, f.back_scale, slope as f32, f.front_scale]
            } else {
                [f.start, f.end, f.density, inv_range as f32]
            };
            (color, params, [mode, coord])
        }
    };
    ShadeGlobals {
        scene_ambient: m.ambient,
        background: params.background,
        fog_color,
        fog_params,
        model: [
            params.lights.len() as u32,
            m.local_viewer as u32,
            m.two_side as u32,
            (m.color_control == ColorControl::SeparateSpecular) as u32,
        ],
        fog_mode: [fog_mode[0], fog_mode[1], extent.width, extent.height],
        many: [0; 4],
        ext: [
            (m.specular_model == crate::lighting::SpecularModel::Phong) as u32,
            0,
            0,
            0,
        ],
    }
}
