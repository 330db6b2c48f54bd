//! The lighting pass: a compute pipeline that reads the G-buffer (sampled, or
//! as storage images: [`GBufferRead`]),
//! the lights and light model from a uniform buffer (GL mode) or the lights
//! from a uniform texel buffer (many-light mode), and writes the lit color into
//! the RGBA32F output image. It owns its descriptor sets (one per frame slot),
//! their uniform and light buffers, the material table and which views each
//! set points at. Tiled many-light mode adds the culling pass
//! ([`super::cull::CullPass`]), a pass of its own that the frame records
//! before this one, built on this pass's pipeline layout: both share this
//! pass's descriptor sets ([`ShadePass::layout`], [`ShadePass::set`]). What
//! the buffers hold is packed by [`super::pack`].
//!
//! Image layouts: every G-buffer attachment must be in
//! `SHADER_READ_ONLY_OPTIMAL` (it is sampled with `texelFetch`, which reads
//! every format the variants use), or in `GENERAL` with `STORAGE` usage
//! where the features read it as storage images
//! ([`super::features::GBufferRead::Storage`], RGBA32F layouts only), the depth buffer (when positions are rebuilt
//! from depth) in `READ_ONLY_OPTIMAL`, and the output in `GENERAL` when
//! [`ShadePass::record`] runs; writes to them must be made visible to
//! `COMPUTE_SHADER` reads beforehand (the culling pass reads the same views).
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::cull::{self, CullInputs};
use super::features::{Features, GBufferRead, PositionFormat};
use super::gbuffer::targets::{gbuffer_read_layout, Targets};
use super::pack;
use crate::error::{Error, Result, VkContext};
use crate::gpu_types::{GpuMaterialPair, ShadeUniforms};
use crate::lighting::{Culling, LightingParams};
use crate::setup_timing::{Phase, SetupClock};
use crate::shader_defs::{
    BINDING_SHADE_DEPTH, BINDING_SHADE_GBUFFER0, BINDING_SHADE_LIGHTS, BINDING_SHADE_MATERIALS,
    BINDING_SHADE_OUTPUT, BINDING_SHADE_TILES, BINDING_SHADE_UNIFORMS, LIGHT_TEXELS,
    MATERIAL_TABLE_TEXELS, SHADE_GROUP_X, SHADE_GROUP_Y, TILE_SIZE,
};
use crate::vk::descriptors::{self, binding};
use crate::vk::guard::Guard;
use crate::vk::pipeline::{compute_pipeline, pipeline_layout, set_layout};
use crate::vk::{Buffer, Context};

/// What one frame's lighting reads besides the G-buffer.
#[derive(Clone, Copy, Debug)]
pub struct ShadeInputs<'a> {
    /// Lights, light model, fog and background.
    pub params: &'a LightingParams,
    /// Many-light mode's cut-off threshold
    /// ([`crate::lighting::ManyLights::epsilon`]; GL mode ignores it).
    pub epsilon: f64,
    /// The output's size.
    pub extent: vk::Extent2D,
    /// Clip to eye space (column-major), to rebuild positions from depth.
    pub inv_projection: [f32; 16],
}

/// The views of the last [`ShadePass::bind_views`].
struct BoundViews {
    gbuffer: Vec<vk::ImageView>,
    depth: Option<vk::ImageView>,
    output: vk::ImageView,
}

/// The compute lighting pass.
pub struct ShadePass {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// Tiled mode, passes built for more than `TILE_QUAD_THRESHOLD` lights:
    /// the pipeline that lights the tiles with a slice of more lights than
    /// that (`SHADE_QUAD_PASS` 1; null otherwise).
    quad_pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    /// Per frame in flight: a descriptor set, its uniform buffer and (in
    /// many-light mode) its light buffer and view.
    sets: Vec<vk::DescriptorSet>,
    uniforms: Vec<Buffer>,
    light_buffers: Vec<Buffer>,
    light_views: Vec<vk::BufferView>,
    table: Option<Buffer>,
    table_view: vk::BufferView,
    sampler: vk::Sampler,
    channels: u32,
    /// How the G-buffer is read: its descriptor type and layout.
    read: GBufferRead,
    depth: bool,
    many: Option<Culling>,
    /// Many-light mode: the light buffers' room, in lights.
    capacity: u32,
    views: Option<BoundViews>,
    /// The depth-only floor (feature `bench-floors`): no lighting dispatch.
    no_dispatch: bool,
    /// Pixels per invocation in GL mode (`features::DeviceClass`).
    pixels_x: u32,
    /// Per slot: its set still points at older views. Sets are rewritten
    /// only in [`ShadePass::update`] of their own slot, when the slot's
    /// previous frame has completed.
    views_stale: Vec<bool>,
}

impl ShadePass {
    /// Creates the variant of `features` (its G-buffer layout and, when
    /// specialized, its compiled-in features) and its descriptor set. With a
    /// material table, `materials` fills it. A failure half way destroys what
    /// was built.
    pub fn new(ctx: &Context, features: &Features, materials: &[GpuMaterialPair]) -> Result<Self> {
        ShadePass::with_frames(ctx, features, materials, 1)
    }

    /// Like [`ShadePass::new`], with per-frame uniforms (and light
    /// buffers) for `frames` frames in flight: [`ShadePass::update`] and
    /// the `record` calls take the frame's slot, `0..frames`.
    pub fn with_frames(
        ctx: &Context,
        features: &Features,
        materials: &[GpuMaterialPair],
        frames: usize,
    ) -> Result<Self> {
        ShadePass::timed(ctx, features, materials, frames, &SetupClock::off())
    }

    /// [`ShadePass::with_frames`], with its shader compilation, pipeline
    /// creation and upload accounted on `clock`.
    pub(super) fn timed(
        ctx: &Context,
        features: &Features,
        materials: &[GpuMaterialPair],
        frames: usize,
        clock: &SetupClock,
    ) -> Result<Self> {
        // SAFETY: nothing is submitted with the pass before it is kept; its
        // null handles let a failure destroy what was built.
        let mut pass = unsafe { Guard::new(ctx, ShadePass::unbuilt(features)) };
        pass.build_pipelines(ctx, features, clock)?;
        pass.build_resources(ctx, features, materials, frames.max(1) as u32, clock)?;
        Ok(pass.keep())
    }

    /// Only the pass's layouts and pipelines (the ones
    /// [`ShadePass::with_frames`] builds, with the same code), no
    /// descriptor sets and no memory: for pipeline statistics on a
    /// compile-only device.
    pub(crate) fn pipelines_only(ctx: &Context, features: &Features) -> Result<Self> {
        // SAFETY: as in `timed`.
        let mut pass = unsafe { Guard::new(ctx, ShadePass::unbuilt(features)) };
        pass.build_pipelines(ctx, features, &SetupClock::off())?;
        Ok(pass.keep())
    }

    /// The pass's pipelines by name: the lighting pass, and the long-list
    /// pass where tiled mode has one.
    pub(crate) fn pipelines(&self) -> Vec<(&'static str, vk::Pipeline)> {
        let mut v = vec![("lighting", self.pipeline)];
        if self.quad_pipeline != vk::Pipeline::null() {
            v.push(("lighting (long lists)", self.quad_pipeline));
        }
        v
    }

    /// The pass of `features` with null handles, nothing built.
    fn unbuilt(features: &Features) -> Self {
        ShadePass {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            quad_pipeline: vk::Pipeline::null(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
            uniforms: Vec::new(),
            light_buffers: Vec::new(),
            light_views: Vec::new(),
            table: None,
            table_view: vk::BufferView::null(),
            sampler: vk::Sampler::null(),
            channels: features.channels().len() as u32,
            read: features.layout.read,
            depth: features.layout.variant.position == PositionFormat::Depth,
            many: features.permutation.many,
            capacity: features.permutation.many_capacity,
            views: None,
            views_stale: Vec::new(),
            no_dispatch: features.depth_only(),
            pixels_x: features.device_class.pixels_per_invocation(),
        }
    }

    /// Builds the sampler, the layouts and the pipelines into `self` (whose
    /// null handles let a failure destroy what was built).
    fn build_pipelines(
        &mut self,
        ctx: &Context,
        features: &Features,
        clock: &SetupClock,
    ) -> Result<()> {
        if self.many == Some(Culling::Tiled) {
            let (capacity, class) = (features.permutation.many_capacity, features.device_class);
            cull::check_shared_memory(ctx, capacity, class)?;
        }
        let device_controls = super::features::FloatControls::of(ctx);
        if !features.float_controls.supported_by(device_controls) {
            return Err(Error::Unsupported(format!(
                "the lighting pass declares the float controls {}, which {} does not support (it has: {}); \
                 build its features with FloatControls::of(ctx)",
                features.float_controls.name(),
                ctx.device_name(),
                device_controls.name()
            )));
        }
        self.sampler = gbuffer_sampler(ctx)?;
        self.set_layout = set_layout(ctx, "shade.set0", &self.bindings(features))?;
        self.layout = pipeline_layout(ctx, "shade.layout", &[self.set_layout], &[])?;
        let defines = features.defines();
        let shader = features.lighting_shader();
        let pipeline = |name: &str, spirv: &[u32]| {
            clock.measure(Phase::PipelineCreation, || {
                compute_pipeline(ctx, name, spirv, self.layout)
            })
        };
        let spirv = clock.spirv(ctx, shader, &defines)?;
        self.pipeline = pipeline(shader, &spirv)?;
        if self.many == Some(Culling::Tiled)
            && features.permutation.many_capacity > crate::shader_defs::TILE_QUAD_THRESHOLD
        {
            let mut quad = defines.clone();
            quad.push(("SHADE_QUAD_PASS".into(), "1".into()));
            // The floors' shader too (`bench-floors`): the second dispatch
            // of a floor is its floor again, as the first.
            let spirv = clock.spirv(ctx, shader, &quad)?;
            self.quad_pipeline = pipeline("shade.comp (long lists)", &spirv)?;
        }
        Ok(())
    }

    /// Builds the descriptor sets, uniforms, material table and light
    /// buffers into `self`, after [`ShadePass::build_pipelines`].
    fn build_resources(
        &mut self,
        ctx: &Context,
        features: &Features,
        materials: &[GpuMaterialPair],
        frames: u32,
        clock: &SetupClock,
    ) -> Result<()> {
        self.build_sets(ctx, frames)?;
        self.build_uniforms(ctx)?;
        if features.layout.material_table {
            clock.measure(Phase::Upload, || self.build_table(ctx, materials))?;
        }
        if self.many.is_some() {
            self.build_light_buffers(ctx)?;
        }
        self.views_stale = vec![false; self.sets.len()];
        Ok(())
    }

    /// The set layout's bindings for this variant.
    fn bindings(&self, features: &Features) -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let one = |index, ty| binding(index, ty, 1, compute);
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let texel = vk::DescriptorType::UNIFORM_TEXEL_BUFFER;
        let mut bindings = vec![
            one(BINDING_SHADE_UNIFORMS, vk::DescriptorType::UNIFORM_BUFFER),
            binding(
                BINDING_SHADE_GBUFFER0,
                gbuffer_descriptor(self.read),
                self.channels,
                compute,
            ),
            one(BINDING_SHADE_OUTPUT, vk::DescriptorType::STORAGE_IMAGE),
        ];
        if features.layout.material_table {
            bindings.push(one(BINDING_SHADE_MATERIALS, texel));
        }
        if self.depth {
            bindings.push(one(BINDING_SHADE_DEPTH, sampled));
        }
        if self.many.is_some() {
            bindings.push(one(BINDING_SHADE_LIGHTS, texel));
        }
        if self.many == Some(Culling::Tiled) {
            bindings.push(one(BINDING_SHADE_TILES, vk::DescriptorType::STORAGE_BUFFER));
        }
        bindings
    }

    /// The descriptor pool and one set per frame slot.
    fn build_sets(&mut self, ctx: &Context, frames: u32) -> Result<()> {
        let size = |ty, n: u32| vk::DescriptorPoolSize {
            ty,
            descriptor_count: n * frames,
        };
        let sizes = [
            size(vk::DescriptorType::UNIFORM_BUFFER, 1),
            size(vk::DescriptorType::STORAGE_IMAGE, self.channels + 1),
            size(
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                self.channels + 1,
            ),
            size(vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 2),
            size(vk::DescriptorType::STORAGE_BUFFER, 1),
        ];
        self.pool = descriptors::pool(ctx, "shade.descriptors", frames, &sizes)?;
        let layouts = vec![self.set_layout; frames as usize];
        self.sets = descriptors::allocate(ctx, self.pool, &layouts)?;
        Ok(())
    }

    /// Each slot's uniform buffer, bound to its set.
    fn build_uniforms(&mut self, ctx: &Context) -> Result<()> {
        let size = std::mem::size_of::<ShadeUniforms>() as u64;
        let usage = vk::BufferUsageFlags::UNIFORM_BUFFER;
        for (k, set) in self.sets.iter().enumerate() {
            let name = format!("shade.uniforms[{k}]");
            let uniforms = Buffer::new(ctx, &name, size, usage, MemoryLocation::CpuToGpu)?;
            let ty = vk::DescriptorType::UNIFORM_BUFFER;
            descriptors::write_buffer(ctx, *set, BINDING_SHADE_UNIFORMS, ty, &uniforms);
            self.uniforms.push(uniforms);
        }
        Ok(())
    }

    /// The many-light mode's light buffers: uniform texel buffers (RGBA32F,
    /// [`LIGHT_TEXELS`] per light), written by the host each frame. Texel
    /// buffers are one of lavapipe's fast paths for per-light data.
    fn build_light_buffers(&mut self, ctx: &Context) -> Result<()> {
        let texels = self.capacity as u64 * LIGHT_TEXELS as u64;
        let max = ctx.properties.limits.max_texel_buffer_elements as u64;
        if texels > max {
            return Err(Error::MissingFeature(format!(
                "maxTexelBufferElements >= {texels} for {} lights (the device has {max})",
                self.capacity
            )));
        }
        for (k, set) in self.sets.iter().enumerate() {
            let buffer = Buffer::new(
                ctx,
                &format!("shade.lights[{k}]"),
                texels * 16,
                vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            self.light_buffers.push(buffer);
            let view = descriptors::rgba32f_view(ctx, "shade.lights", &self.light_buffers[k])?;
            self.light_views.push(view);
            descriptors::write_texel_buffer(ctx, *set, BINDING_SHADE_LIGHTS, view);
        }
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
        let texels = materials.len() as u64 * MATERIAL_TABLE_TEXELS as u64;
        let max = ctx.properties.limits.max_texel_buffer_elements as u64;
        if texels > max {
            return Err(Error::MissingFeature(format!(
                "maxTexelBufferElements >= {texels} for a table of {} materials (the device has {max}); \
                 use per-pixel materials (gbuffer.material f32)",
                materials.len()
            )));
        }
        let usage = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let bytes = bytemuck::cast_slice(materials);
        let table = self
            .table
            .insert(Buffer::device_local(ctx, "shade.materials", bytes, usage)?);
        self.table_view = descriptors::rgba32f_view(ctx, "shade.materials", table)?;
        for set in &self.sets {
            descriptors::write_texel_buffer(ctx, *set, BINDING_SHADE_MATERIALS, self.table_view);
        }
        Ok(())
    }

    /// Points the descriptor sets at `targets` (call again after a resize).
    /// The targets must outlive every frame recorded with them.
    pub fn bind_targets(&mut self, targets: &Targets) -> Result<()> {
        if targets.read != self.read {
            return Err(Error::invalid(
                "targets",
                format!(
                    "the lighting pass reads the G-buffer as {:?}, the targets were made for {:?}",
                    self.read, targets.read
                ),
            ));
        }
        let views: Vec<vk::ImageView> = targets.gbuffer.iter().map(|i| i.view).collect();
        // SAFETY: the views are the targets', valid; the owner keeps the
        // targets alive until the frames recorded with them completed.
        unsafe { self.bind_views(&views, Some(targets.depth.view), targets.output.view) }
    }

    /// Points the descriptor sets at image views the caller owns: one view per
    /// G-buffer channel of the pass's layout ([`Features::channels`], in
    /// order, in the formats of [`Features::format`]; for
    /// [`Features::general`] the seven RGBA32F channels of the exact layout),
    /// the depth buffer when positions are rebuilt from depth, and an RGBA32F
    /// storage image for the result. Each frame slot's set is repointed at
    /// the slot's next [`ShadePass::update`], so frames in flight keep
    /// the views they were recorded with. The counts are checked.
    ///
    /// # Safety
    /// The views are valid views of this pass's device, in the formats above
    /// (the G-buffer views of sampled images, or of images with `STORAGE`
    /// usage where the features read them as storage images
    /// ([`GBufferRead::Storage`]); the output of a storage image),
    /// and stay alive until every frame recorded with them has completed.
    /// When the pass runs they are in the layouts of the module docs.
    pub unsafe fn bind_views(
        &mut self,
        gbuffer: &[vk::ImageView],
        depth: Option<vk::ImageView>,
        output: vk::ImageView,
    ) -> Result<()> {
        if gbuffer.len() as u32 != self.channels {
            return Err(Error::invalid(
                "gbuffer",
                format!(
                    "the lighting pass reads {} G-buffer attachments, {} views were given",
                    self.channels,
                    gbuffer.len()
                ),
            ));
        }
        if self.depth && depth.is_none() {
            return Err(Error::invalid(
                "depth",
                "this lighting pass rebuilds positions from depth: a depth view is needed",
            ));
        }
        self.views = Some(BoundViews {
            gbuffer: gbuffer.to_vec(),
            depth,
            output,
        });
        self.views_stale.fill(true);
        Ok(())
    }

    /// Rewrites slot `slot`'s set where it points at replaced views.
    ///
    /// # Safety
    /// The slot's previous frame has completed.
    unsafe fn flush(&mut self, ctx: &Context, slot: usize) {
        let set = self.sets[slot];
        if self.views_stale[slot] {
            if let Some(views) = &self.views {
                write_views(ctx, set, self.sampler, self.read, self.depth, views);
            }
            self.views_stale[slot] = false;
        }
    }

    /// Writes the lights and light model for the next dispatch of frame slot
    /// `slot`, and points the slot's set at the current views. In tiled
    /// mode, returns what the culling pass of the frame needs
    /// ([`super::cull::CullPass::update`]).
    ///
    /// # Safety
    /// The slot's previous frame has completed (its set, uniform and light
    /// buffers are not in use), and the views of the last
    /// [`ShadePass::bind_views`] are still alive.
    pub unsafe fn update(
        &mut self,
        ctx: &Context,
        slot: usize,
        inputs: &ShadeInputs,
    ) -> Result<Option<CullInputs>> {
        let extent = [inputs.extent.width, inputs.extent.height];
        let mut cull = None;
        let mut uniforms = match self.many {
            None => pack::shade_uniforms(inputs.params, extent)?,
            Some(culling) => {
                let many =
                    pack::many_uniforms(inputs.params, inputs.epsilon, extent, self.capacity)?;
                self.light_buffers[slot].write(0, bytemuck::cast_slice(&many.lights))?;
                if culling == Culling::Tiled {
                    cull = Some(CullInputs {
                        lights: many.uniforms.globals.many[0],
                        order: many.order,
                        extent: inputs.extent,
                    });
                }
                many.uniforms
            }
        };
        uniforms.inv_projection = inputs.inv_projection;
        uniforms.eye_to_world = inputs
            .params
            .eye_to_world
            .unwrap_or(glam::DMat4::IDENTITY)
            .as_mat4()
            .to_cols_array();
        // SAFETY: as this function's contract says.
        unsafe { self.flush(ctx, slot) };
        self.uniforms[slot].write(0, bytemuck::bytes_of(&uniforms))?;
        Ok(cull)
    }

    /// Frame slots (frames in flight) this pass was built for.
    pub fn frames(&self) -> usize {
        self.sets.len()
    }

    /// The pipeline layout, which the culling pass shares.
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }

    /// Frame slot `slot`'s descriptor set, which the culling pass of the
    /// slot's frames binds too.
    pub fn set(&self, slot: usize) -> vk::DescriptorSet {
        self.sets[slot]
    }

    /// Whether this pass lights tiles after a culling pass (tiled
    /// many-light mode).
    pub fn tiled(&self) -> bool {
        self.many == Some(Culling::Tiled)
    }

    /// Records the dispatch (one invocation per pixel, two side by side in GL
    /// mode; one workgroup per tile in tiled mode; none for the depth-only
    /// floor).
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass, on this pass's device;
    /// [`ShadePass::update`] ran for `slot` since the slot's last frame;
    /// the bound views are in the layouts of the module docs, with their
    /// writes visible to `COMPUTE_SHADER`; the submission completes before
    /// the slot is updated again or the pass is destroyed. In tiled mode the
    /// culling pass of this frame was recorded before, in the same command
    /// stream.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        slot: usize,
        extent: vk::Extent2D,
    ) {
        if self.no_dispatch {
            return;
        }
        // Pixels per workgroup (glsl/shade.comp): one tile in tiled mode; in
        // GL mode each invocation shades `pixels_x` pixels side by side.
        let group = if self.tiled() {
            (TILE_SIZE, TILE_SIZE)
        } else if self.many.is_none() {
            (SHADE_GROUP_X * self.pixels_x, SHADE_GROUP_Y)
        } else {
            (SHADE_GROUP_X, SHADE_GROUP_Y)
        };
        let (pipeline, set) = (self.pipeline, self.sets[slot]);
        // SAFETY: as this function's contract says.
        unsafe { cull::dispatch(ctx, cmd, pipeline, self.layout, set, extent, group) };
        if self.quad_pipeline != vk::Pipeline::null() {
            // The tiles the first dispatch left. It writes none of their
            // pixels; the barrier orders the two writes to the image for the
            // validation layer's synchronization checks.
            let storage = |access| (vk::PipelineStageFlags2::COMPUTE_SHADER, access);
            let write = vk::AccessFlags2::SHADER_STORAGE_WRITE;
            // SAFETY: as this function's contract says.
            unsafe { crate::vk::sync::memory_barrier(ctx, cmd, storage(write), storage(write)) };
            let quad = self.quad_pipeline;
            // SAFETY: as this function's contract says.
            unsafe { cull::dispatch(ctx, cmd, quad, self.layout, set, extent, group) };
        }
    }

    /// Destroys the pipelines, descriptors and buffers (also of a partly
    /// built pass).
    ///
    /// # Safety
    /// No pending submission uses the pass (every frame recorded with it has
    /// completed).
    pub unsafe fn destroy(self, ctx: &Context) {
        let d = &ctx.device;
        use crate::vk::live;
        live::destroyed(self.pipeline);
        live::destroyed(self.quad_pipeline);
        live::pool_destroyed(self.pool);
        live::destroyed(self.table_view);
        self.light_views.iter().for_each(|v| live::destroyed(*v));
        live::destroyed(self.sampler);
        // SAFETY: as this function's contract says; null handles are skipped.
        unsafe {
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline(self.quad_pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_pool(self.pool, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
            d.destroy_buffer_view(self.table_view, None);
            for v in &self.light_views {
                d.destroy_buffer_view(*v, None);
            }
            d.destroy_sampler(self.sampler, None);
        }
        let buffers = self.uniforms.into_iter().chain(self.light_buffers);
        for b in buffers.chain(self.table) {
            // SAFETY: as this function's contract says.
            unsafe { b.destroy(ctx) };
        }
    }
}

/// The nearest-neighbour, clamped sampler the G-buffer is fetched with.
fn gbuffer_sampler(ctx: &Context) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::NEAREST)
        .min_filter(vk::Filter::NEAREST)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
    // SAFETY: valid device and create info.
    let sampler = unsafe { ctx.device.create_sampler(&info, None) }.vk("vkCreateSampler")?;
    crate::vk::live::created(sampler);
    ctx.set_name(sampler, "shade.gbuffer_sampler");
    Ok(sampler)
}

/// Points `set` at the G-buffer, depth and output views (the set is not in
/// use by a pending submission).
fn write_views(
    ctx: &Context,
    set: vk::DescriptorSet,
    sampler: vk::Sampler,
    read: GBufferRead,
    rebuilds_depth: bool,
    views: &BoundViews,
) {
    let sampled = |image_view, image_layout| vk::DescriptorImageInfo {
        image_view,
        image_layout,
        sampler,
    };
    let (layout, _) = gbuffer_read_layout(read);
    let gbuffer: Vec<vk::DescriptorImageInfo> = views
        .gbuffer
        .iter()
        .map(|view| match read {
            GBufferRead::Sampled => sampled(*view, layout),
            GBufferRead::Storage => vk::DescriptorImageInfo {
                image_view: *view,
                image_layout: layout,
                ..Default::default()
            },
        })
        .collect();
    let ty = gbuffer_descriptor(read);
    descriptors::write_images(ctx, set, BINDING_SHADE_GBUFFER0, ty, &gbuffer);
    let combined = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
    let output = [vk::DescriptorImageInfo {
        image_view: views.output,
        image_layout: vk::ImageLayout::GENERAL,
        ..Default::default()
    }];
    let storage = vk::DescriptorType::STORAGE_IMAGE;
    descriptors::write_images(ctx, set, BINDING_SHADE_OUTPUT, storage, &output);
    if rebuilds_depth {
        let depth = views.depth.unwrap_or(vk::ImageView::null());
        let depth = [sampled(depth, vk::ImageLayout::READ_ONLY_OPTIMAL)];
        descriptors::write_images(ctx, set, BINDING_SHADE_DEPTH, combined, &depth);
    }
}

/// The descriptor type of the G-buffer binding read as `read`.
fn gbuffer_descriptor(read: GBufferRead) -> vk::DescriptorType {
    match read {
        GBufferRead::Sampled => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        GBufferRead::Storage => vk::DescriptorType::STORAGE_IMAGE,
    }
}
