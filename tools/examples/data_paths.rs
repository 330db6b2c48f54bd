//! Experiment: the data paths of the lighting pass on the device (written for
//! lavapipe). Every variant is one full-frame compute dispatch, timed with
//! GPU timestamps around the dispatch only; the variants are interleaved run
//! by run (round robin, the starting variant rotating each round) so that the
//! noise of a shared machine hits all of them alike.
//!
//! Sections:
//! - `floor`: empty body (bounds test and return), several group shapes;
//! - `store`: a constant (or per-pixel) colour stored into each output kind;
//! - `read`: the position and normal planes read through each read path, summed
//!   and stored into an rgba8 image (so the loads are live);
//! - `shape`: the `read` sampler2D body with other workgroup shapes and with
//!   2 or 4 pixels per invocation;
//! - `branch`: a small `x^e` with a branch against a branch-free form.
//!
//! Before timing, the outputs of the read, shape and branch variants are
//! compared with the sampler2D variant's (same pixels expected), so no variant
//! is timed while skipping pixels or reading the wrong data.
//!
//! Run (validation layer on; any validation message fails the run):
//! `VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json \
//!  cargo run --release -p deferlight-cli --example data_paths -- --runs 30`
//!
//! Results and conclusions: docs/experiments/data-paths.md.

use std::path::PathBuf;

use anyhow::{bail, ensure, Context as _, Result};
use ash::vk;
use clap::Parser;
use deferlight::vk::sync::{self, ImageTransition};
use deferlight::vk::timing::Timestamps;
use deferlight::vk::{
    shader_module, Buffer, Context, ContextOptions, Image, Validation, ValidationLog,
};
use gpu_allocator::MemoryLocation;

// Links glslang and SPIRV-Tools beside Debian's libshaderc (see build-support/).
extern crate shaderc_link;

#[derive(Parser)]
#[command(
    about = "Times the lighting pass's data paths (output stores, G-buffer reads, \
                   dispatch shapes, branches) as full-frame compute dispatches"
)]
struct Args {
    /// Timed runs of every variant (interleaved round robin).
    #[arg(long, default_value_t = 30)]
    runs: usize,
    /// Untimed dispatches of every variant first (the driver compiles at the
    /// first dispatch).
    #[arg(long, default_value_t = 3)]
    warmup: usize,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 1920)]
    width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Also write the summary table as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Only variants whose `section/label` contains this substring, e.g.
    /// `store/SSBO` (repeatable; the empty-body floor is always kept: it is
    /// the ratio's reference).
    #[arg(long)]
    only: Vec<String>,
    /// Write every variant's GLSL into this folder (one `.comp` file each).
    #[arg(long)]
    dump_glsl: Option<PathBuf>,
}

// ---------------------------------------------------------------- resources

/// Every buffer and image a variant may bind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Res {
    /// Output storage image R32G32B32A32_SFLOAT.
    OutF32,
    /// Output storage image R8G8B8A8_UNORM.
    Out8,
    /// Output storage buffer, 4 bytes per pixel.
    OutU32,
    /// Output storage buffer, 16 bytes per pixel.
    OutVec4,
    /// Output storage texel buffer R8G8B8A8_UNORM.
    OutTexel8,
    /// Position plane, RGBA32F image.
    PosImg,
    /// Normal plane, RGBA32F image.
    NrmImg,
    /// Position plane, vec4 storage buffer (also the texel buffer's memory).
    PosBuf,
    /// Normal plane, vec4 storage buffer.
    NrmBuf,
    /// Uniform texel buffer view (RGBA32F) of `PosBuf`.
    PosTexel,
    /// Uniform texel buffer view (RGBA32F) of `NrmBuf`.
    NrmTexel,
    /// Packed plane: RGBA32UI image (position bits, octahedral normal).
    PackedImg,
    /// Normal plane, RGBA16F image.
    Nrm16Img,
    /// Staging storage buffer of the packed plane (filled, then copied).
    PackedBuf,
    /// Staging storage buffer of the RGBA16F normal plane.
    Nrm16Buf,
}

struct Resources {
    images: Vec<(Res, Image)>,
    buffers: Vec<(Res, Buffer)>,
    views: Vec<(Res, vk::BufferView)>,
    sampler: vk::Sampler,
}

impl Resources {
    fn image(&self, r: Res) -> &Image {
        &self.images.iter().find(|(k, _)| *k == r).expect("image").1
    }
    fn buffer(&self, r: Res) -> &Buffer {
        &self
            .buffers
            .iter()
            .find(|(k, _)| *k == r)
            .expect("buffer")
            .1
    }
    fn view(&self, r: Res) -> vk::BufferView {
        self.views.iter().find(|(k, _)| *k == r).expect("view").1
    }

    fn new(ctx: &Context, width: u32, height: u32) -> Result<Self> {
        let pixels = width as u64 * height as u64;
        let extent = vk::Extent2D { width, height };
        let mut images = Vec::new();
        let out_usage = vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        let in_usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        for (r, name, format, usage) in [
            (
                Res::OutF32,
                "out.rgba32f",
                vk::Format::R32G32B32A32_SFLOAT,
                out_usage,
            ),
            (
                Res::Out8,
                "out.rgba8",
                vk::Format::R8G8B8A8_UNORM,
                out_usage,
            ),
            (
                Res::PosImg,
                "in.position",
                vk::Format::R32G32B32A32_SFLOAT,
                in_usage | vk::ImageUsageFlags::STORAGE,
            ),
            (
                Res::NrmImg,
                "in.normal",
                vk::Format::R32G32B32A32_SFLOAT,
                in_usage | vk::ImageUsageFlags::STORAGE,
            ),
            (
                Res::PackedImg,
                "in.packed",
                vk::Format::R32G32B32A32_UINT,
                in_usage,
            ),
            (
                Res::Nrm16Img,
                "in.normal16f",
                vk::Format::R16G16B16A16_SFLOAT,
                in_usage,
            ),
        ] {
            images.push((r, Image::new(ctx, name, format, extent, usage)?));
        }
        let mut buffers = Vec::new();
        let ssbo = vk::BufferUsageFlags::STORAGE_BUFFER;
        for (r, name, bytes, usage) in [
            (Res::OutU32, "out.u32", 4, ssbo),
            (Res::OutVec4, "out.vec4", 16, ssbo),
            (
                Res::OutTexel8,
                "out.texel_rgba8",
                4,
                vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER,
            ),
            (
                Res::PosBuf,
                "in.position.buf",
                16,
                ssbo | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_SRC,
            ),
            (
                Res::NrmBuf,
                "in.normal.buf",
                16,
                ssbo | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_SRC,
            ),
            (
                Res::PackedBuf,
                "in.packed.buf",
                16,
                ssbo | vk::BufferUsageFlags::TRANSFER_SRC,
            ),
            (
                Res::Nrm16Buf,
                "in.normal16f.buf",
                8,
                ssbo | vk::BufferUsageFlags::TRANSFER_SRC,
            ),
        ] {
            let b = Buffer::new(ctx, name, pixels * bytes, usage, MemoryLocation::GpuOnly)?;
            buffers.push((r, b));
        }
        let mut res = Resources {
            images,
            buffers,
            views: Vec::new(),
            sampler: vk::Sampler::null(),
        };
        for (r, of, format) in [
            (Res::OutTexel8, Res::OutTexel8, vk::Format::R8G8B8A8_UNORM),
            (Res::PosTexel, Res::PosBuf, vk::Format::R32G32B32A32_SFLOAT),
            (Res::NrmTexel, Res::NrmBuf, vk::Format::R32G32B32A32_SFLOAT),
        ] {
            let info = vk::BufferViewCreateInfo::default()
                .buffer(res.buffer(of).raw)
                .format(format)
                .offset(0)
                .range(vk::WHOLE_SIZE);
            // SAFETY: valid device; the buffer was created with the texel usage.
            let view = unsafe { ctx.device.create_buffer_view(&info, None) }
                .context("vkCreateBufferView")?;
            res.views.push((r, view));
        }
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: valid device and create info.
        res.sampler =
            unsafe { ctx.device.create_sampler(&info, None) }.context("vkCreateSampler")?;
        Ok(res)
    }

    fn destroy(self, ctx: &Context) {
        // SAFETY: the device is idle (every submission was waited for).
        unsafe {
            ctx.device.destroy_sampler(self.sampler, None);
            for (_, v) in &self.views {
                ctx.device.destroy_buffer_view(*v, None);
            }
        }
        for (_, b) in self.buffers {
            b.destroy(ctx);
        }
        for (_, i) in self.images {
            i.destroy(ctx);
        }
    }
}

/// Every image in GENERAL layout; the inputs filled with plausible,
/// non-constant data by a compute pass (into storage buffers) and copies into
/// the images; made visible to every later compute read.
fn fill_inputs(ctx: &Context, res: &Resources, fill: &Pipe, w: u32, h: u32) -> Result<()> {
    ctx.submit_and_wait(|cmd| {
        let to_general: Vec<ImageTransition> = [Res::OutF32, Res::Out8]
            .iter()
            .map(|r| ImageTransition {
                image: res.image(*r).raw,
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::GENERAL,
                src_stage: vk::PipelineStageFlags2::NONE,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
                dst_access: vk::AccessFlags2::SHADER_STORAGE_WRITE,
            })
            .collect();
        sync::transition(ctx, cmd, &to_general);
        fill.record(ctx, cmd, w, h);
        let inputs = [Res::PosImg, Res::NrmImg, Res::PackedImg, Res::Nrm16Img];
        let to_dst: Vec<ImageTransition> = inputs
            .iter()
            .map(|r| ImageTransition {
                image: res.image(*r).raw,
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::NONE,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_WRITE,
            })
            .collect();
        sync::transition(ctx, cmd, &to_dst);
        sync::memory_barrier(
            ctx,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
        );
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            })];
        for (from, to) in [
            (Res::PosBuf, Res::PosImg),
            (Res::NrmBuf, Res::NrmImg),
            (Res::PackedBuf, Res::PackedImg),
            (Res::Nrm16Buf, Res::Nrm16Img),
        ] {
            // SAFETY: the buffer holds w*h texels of the image's format size.
            unsafe {
                ctx.device.cmd_copy_buffer_to_image(
                    cmd,
                    res.buffer(from).raw,
                    res.image(to).raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                )
            };
        }
        let to_read: Vec<ImageTransition> = inputs
            .iter()
            .map(|r| ImageTransition {
                image: res.image(*r).raw,
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                new_layout: vk::ImageLayout::GENERAL,
                src_stage: vk::PipelineStageFlags2::COPY,
                src_access: vk::AccessFlags2::TRANSFER_WRITE,
                dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
                dst_access: vk::AccessFlags2::SHADER_READ,
            })
            .collect();
        sync::transition(ctx, cmd, &to_read);
        // The buffers the fill pass wrote are read as SSBOs and texel buffers.
        sync::memory_barrier(
            ctx,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_READ,
            ),
        );
        Ok(())
    })?;
    Ok(())
}

// ---------------------------------------------------------------- pipelines

/// A compute pipeline with its own descriptor set (binding i = bindings[i]).
struct Pipe {
    module: vk::ShaderModule,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    set: vk::DescriptorSet,
    /// Pixels covered by one workgroup, x and y.
    covers: (u32, u32),
}

impl Pipe {
    fn new(
        ctx: &Context,
        pool: vk::DescriptorPool,
        res: &Resources,
        label: &str,
        glsl: &str,
        bindings: &[(vk::DescriptorType, Res)],
        covers: (u32, u32),
    ) -> Result<Self> {
        let words = compile(label, glsl)?;
        let module = shader_module(ctx, label, &words)?;
        let layout_bindings: Vec<vk::DescriptorSetLayoutBinding> = bindings
            .iter()
            .enumerate()
            .map(|(i, (ty, _))| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(*ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings);
        // SAFETY: valid device and create infos throughout; every object made
        // here is destroyed in `destroy`.
        unsafe {
            let set_layout = ctx.device.create_descriptor_set_layout(&info, None)?;
            let push = [vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::COMPUTE)
                .offset(0)
                .size(8)];
            let set_layouts = [set_layout];
            let layout = ctx.device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&set_layouts)
                    .push_constant_ranges(&push),
                None,
            )?;
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(module)
                .name(c"main");
            let pipeline = ctx
                .device
                .create_compute_pipelines(
                    ctx.pipeline_cache,
                    &[vk::ComputePipelineCreateInfo::default()
                        .stage(stage)
                        .layout(layout)],
                    None,
                )
                .map_err(|(_, e)| e)?[0];
            ctx.set_name(pipeline, label);
            let set = ctx.device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(pool)
                    .set_layouts(&set_layouts),
            )?[0];
            for (i, (ty, r)) in bindings.iter().enumerate() {
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32)
                    .descriptor_type(*ty);
                match *ty {
                    vk::DescriptorType::STORAGE_IMAGE
                    | vk::DescriptorType::COMBINED_IMAGE_SAMPLER => {
                        let info = [vk::DescriptorImageInfo {
                            sampler: res.sampler,
                            image_view: res.image(*r).view,
                            image_layout: vk::ImageLayout::GENERAL,
                        }];
                        ctx.device
                            .update_descriptor_sets(&[write.image_info(&info)], &[]);
                    }
                    vk::DescriptorType::STORAGE_BUFFER => {
                        let info = [vk::DescriptorBufferInfo {
                            buffer: res.buffer(*r).raw,
                            offset: 0,
                            range: vk::WHOLE_SIZE,
                        }];
                        ctx.device
                            .update_descriptor_sets(&[write.buffer_info(&info)], &[]);
                    }
                    vk::DescriptorType::UNIFORM_TEXEL_BUFFER
                    | vk::DescriptorType::STORAGE_TEXEL_BUFFER => {
                        let view = [res.view(*r)];
                        ctx.device
                            .update_descriptor_sets(&[write.texel_buffer_view(&view)], &[]);
                    }
                    other => bail!("descriptor type {other:?} not handled"),
                }
            }
            Ok(Pipe {
                module,
                set_layout,
                layout,
                pipeline,
                set,
                covers,
            })
        }
    }

    /// Records the full-frame dispatch.
    fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, w: u32, h: u32) {
        let size = [w as i32, h as i32];
        let bytes: Vec<u8> = size.iter().flat_map(|v| v.to_ne_bytes()).collect();
        // SAFETY: `cmd` is recording outside a render pass; the set matches the
        // layout; the push range is 8 bytes.
        unsafe {
            let d = &ctx.device;
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[self.set],
                &[],
            );
            d.cmd_push_constants(cmd, self.layout, vk::ShaderStageFlags::COMPUTE, 0, &bytes);
            d.cmd_dispatch(cmd, w.div_ceil(self.covers.0), h.div_ceil(self.covers.1), 1);
        }
    }

    fn destroy(self, ctx: &Context) {
        // SAFETY: the device is idle; the set goes with the pool.
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline_layout(self.layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
            ctx.device.destroy_shader_module(self.module, None);
        }
    }
}

/// GLSL to SPIR-V with the library's options (Vulkan 1.3, performance).
fn compile(label: &str, glsl: &str) -> Result<Vec<u32>> {
    let compiler = shaderc::Compiler::new().context("shaderc compiler")?;
    let mut options = shaderc::CompileOptions::new().context("shaderc options")?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    let artifact = compiler
        .compile_into_spirv(
            glsl,
            shaderc::ShaderKind::Compute,
            label,
            "main",
            Some(&options),
        )
        .map_err(|e| {
            let numbered: String = glsl
                .lines()
                .enumerate()
                .map(|(i, l)| format!("{:4} {l}\n", i + 1))
                .collect();
            anyhow::anyhow!("{label}: {e}\n{numbered}")
        })?;
    Ok(artifact.as_binary().to_vec())
}

// ---------------------------------------------------------------- shaders

const FILL: &str = r#"
layout(std430, set = 0, binding = 0) writeonly buffer P { vec4 pos[]; };
layout(std430, set = 0, binding = 1) writeonly buffer N { vec4 nrm[]; };
layout(std430, set = 0, binding = 2) writeonly buffer K { uvec4 pk[]; };
layout(std430, set = 0, binding = 3) writeonly buffer H { uvec2 nrm16[]; };
float sign_nz(float v) { return v >= 0.0 ? 1.0 : -1.0; }
vec2 oct_encode(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    return n.z >= 0.0 ? n.xy : (1.0 - abs(n.yx)) * vec2(sign_nz(n.x), sign_nz(n.y));
}
float hash01(ivec2 px) {
    uint h = uint(px.x) * 1973u + uint(px.y) * 9277u + 26699u;
    h = (h ^ 61u) ^ (h >> 16); h *= 9u; h ^= h >> 4; h *= 0x27d4eb2du; h ^= h >> 15;
    return float(h >> 8) / 16777216.0;
}
void shade(ivec2 px) {
    uint i = uint(px.y) * uint(pc.size.x) + uint(px.x);
    vec2 uv = (vec2(px) + 0.5) / vec2(pc.size);
    // A bumpy wall 5 units in front of the eye, seen through a 4:2.25 frustum.
    vec3 p = vec3((uv.x - 0.5) * 4.0, (0.5 - uv.y) * 2.25, -5.0 - sin(uv.x * 17.0) * cos(uv.y * 11.0));
    vec3 n = normalize(vec3(sin(uv.x * 23.0 + uv.y * 5.0), cos(uv.y * 19.0), 1.5 + sin(uv.x * 7.0) - (uv.y > 0.7 ? 3.0 : 0.0)));
    // w: a facing/material code like the renderer's; the normal's w a per-pixel hash.
    float code = float(1 + 4 * ((px.x / 7 + px.y / 5) % 8));
    float r = hash01(px);
    pos[i] = vec4(p, code);
    nrm[i] = vec4(n, r);
    pk[i] = uvec4(floatBitsToUint(p), packSnorm2x16(oct_encode(n)));
    nrm16[i] = uvec2(packHalf2x16(n.xy), packHalf2x16(vec2(n.z, r)));
}
"#;

/// The store every read variant ends with (rgba8, all eight components live).
const OUT8: &str = "layout(set = 0, binding = 0, rgba8) writeonly uniform image2D out8;\n";
const SUM_STORE: &str = r#"
void store_sum(ivec2 px, vec4 p, vec4 n, float a) {
    vec4 s = p * 0.05 + n * 0.5;
    imageStore(out8, px, vec4(s.xyz + 0.01 * s.w + 0.5, a));
}
"#;

/// Declarations and `load(px, p, n)` of each read path (bindings 1 and 2
/// after the output at 0).
fn read_path(path: ReadPath) -> (&'static str, Vec<(vk::DescriptorType, Res)>) {
    use vk::DescriptorType as D;
    match path {
        ReadPath::Sampler => (
            r#"
layout(set = 0, binding = 1) uniform sampler2D gpos;
layout(set = 0, binding = 2) uniform sampler2D gnrm;
void load(ivec2 px, out vec4 p, out vec4 n) { p = texelFetch(gpos, px, 0); n = texelFetch(gnrm, px, 0); }
"#,
            vec![
                (D::COMBINED_IMAGE_SAMPLER, Res::PosImg),
                (D::COMBINED_IMAGE_SAMPLER, Res::NrmImg),
            ],
        ),
        ReadPath::Image => (
            r#"
layout(set = 0, binding = 1, rgba32f) readonly uniform image2D gpos;
layout(set = 0, binding = 2, rgba32f) readonly uniform image2D gnrm;
void load(ivec2 px, out vec4 p, out vec4 n) { p = imageLoad(gpos, px); n = imageLoad(gnrm, px); }
"#,
            vec![
                (D::STORAGE_IMAGE, Res::PosImg),
                (D::STORAGE_IMAGE, Res::NrmImg),
            ],
        ),
        ReadPath::Ssbo => (
            r#"
layout(std430, set = 0, binding = 1) readonly buffer P { vec4 pos[]; };
layout(std430, set = 0, binding = 2) readonly buffer N { vec4 nrm[]; };
void load(ivec2 px, out vec4 p, out vec4 n) {
    int i = px.y * pc.size.x + px.x;
    p = pos[i]; n = nrm[i];
}
"#,
            vec![
                (D::STORAGE_BUFFER, Res::PosBuf),
                (D::STORAGE_BUFFER, Res::NrmBuf),
            ],
        ),
        ReadPath::TexelBuffer => (
            r#"
layout(set = 0, binding = 1) uniform samplerBuffer gpos;
layout(set = 0, binding = 2) uniform samplerBuffer gnrm;
void load(ivec2 px, out vec4 p, out vec4 n) {
    int i = px.y * pc.size.x + px.x;
    p = texelFetch(gpos, i); n = texelFetch(gnrm, i);
}
"#,
            vec![
                (D::UNIFORM_TEXEL_BUFFER, Res::PosTexel),
                (D::UNIFORM_TEXEL_BUFFER, Res::NrmTexel),
            ],
        ),
        ReadPath::Packed => (
            r#"
layout(set = 0, binding = 1) uniform usampler2D gpk;
vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -t : t, n.y >= 0.0 ? -t : t);
    return normalize(n);
}
// 16 B/px: no room for the position's code (w) or the normal's w here.
void load(ivec2 px, out vec4 p, out vec4 n) {
    uvec4 q = texelFetch(gpk, px, 0);
    p = vec4(uintBitsToFloat(q.xyz), 0.0);
    n = vec4(oct_decode(unpackSnorm2x16(q.w)), 0.0);
}
"#,
            vec![(D::COMBINED_IMAGE_SAMPLER, Res::PackedImg)],
        ),
        ReadPath::Half => (
            r#"
layout(set = 0, binding = 1) uniform sampler2D gpos;
layout(set = 0, binding = 2) uniform sampler2D gnrm;  // RGBA16F
void load(ivec2 px, out vec4 p, out vec4 n) { p = texelFetch(gpos, px, 0); n = texelFetch(gnrm, px, 0); }
"#,
            vec![
                (D::COMBINED_IMAGE_SAMPLER, Res::PosImg),
                (D::COMBINED_IMAGE_SAMPLER, Res::Nrm16Img),
            ],
        ),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ReadPath {
    Sampler,
    Image,
    Ssbo,
    TexelBuffer,
    Packed,
    Half,
}

const SERIES_POW: &str = r#"
// log(1 - t) for small t (|error| < t^6/6).
float log1m_series(float t) { return -t * (1.0 + t * (0.5 + t * (1.0 / 3.0 + t * (0.25 + t * 0.2)))); }
float pow_plain(float x, float e) { return pow(x, e); }
float pow_branchy(float x, float e) {
    float t = 1.0 - x;
    if (t < 0.1) {
        return exp(e * log1m_series(t));
    } else {
        return pow(x, e);
    }
}
float pow_branchfree(float x, float e) {
    float t = 1.0 - x;
    return exp(e * (t < 0.1 ? log1m_series(t) : log(x)));
}
"#;

/// A full shader: header (group size, push constants), declarations, and a
/// main that calls `shade(px)` for `per` pixels (a block of per.0 x per.1).
fn shader(group: (u32, u32), per: (u32, u32), decls: &str) -> String {
    let (gx, gy) = group;
    let (ppx, ppy) = per;
    format!(
        r#"#version 460
#extension GL_EXT_control_flow_attributes : enable
layout(local_size_x = {gx}, local_size_y = {gy}) in;
layout(push_constant) uniform Push {{ ivec2 size; }} pc;
{decls}
void main() {{
    ivec2 base = ivec2(gl_GlobalInvocationID.xy) * ivec2({ppx}, {ppy});
    [[unroll]] for (int j = 0; j < {ppy}; ++j) {{
        [[unroll]] for (int i = 0; i < {ppx}; ++i) {{
            ivec2 px = base + ivec2(i, j);
            if (px.x < pc.size.x && px.y < pc.size.y) shade(px);
        }}
    }}
}}
"#
    )
}

/// What a variant's output is checked against before timing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Check {
    /// Not checked.
    None,
    /// The reference itself (the sampler2D read into rgba8): every pixel's
    /// alpha must be 1.
    Reference,
    /// RGB equal to the reference's, within `tol` units of 1/255.
    SameRgb(u8),
    /// Compared and reported, not required to match (other data).
    Report,
}

struct Variant {
    section: &'static str,
    label: String,
    what: String,
    glsl: String,
    bindings: Vec<(vk::DescriptorType, Res)>,
    group: (u32, u32),
    per: (u32, u32),
    check: Check,
}

fn variants() -> Vec<Variant> {
    use vk::DescriptorType as D;
    let mut v = Vec::new();
    let g8 = (8, 8);
    let one = (1, 1);
    let mut add = |section: &'static str,
                   label: &str,
                   what: &str,
                   decls: String,
                   bindings: Vec<(D, Res)>,
                   group: (u32, u32),
                   per: (u32, u32),
                   check: Check| {
        v.push(Variant {
            section,
            label: label.to_string(),
            what: what.to_string(),
            glsl: shader(group, per, &decls),
            bindings,
            group,
            per,
            check,
        })
    };
    // 1. Floors.
    let empty = "void shade(ivec2 px) {}\n".to_string();
    for (label, group) in [
        ("empty 8x8", g8),
        ("empty 8x8 (repeat)", g8),
        ("empty 4x4", (4, 4)),
        ("empty 16x16", (16, 16)),
    ] {
        add(
            "floor",
            label,
            "bounds test and return",
            empty.clone(),
            vec![],
            group,
            one,
            Check::None,
        );
    }
    // 2. Output stores.
    let c = "vec4(0.25, 0.5, 0.75, 1.0)";
    let varying = "vec4(vec2(px) / vec2(pc.size), 0.0, 1.0)";
    for (label, what, decl, body, binding) in [
        (
            "image rgba32f, constant",
            "imageStore of a constant, R32G32B32A32_SFLOAT storage image",
            "layout(set = 0, binding = 0, rgba32f) writeonly uniform image2D o;",
            format!("imageStore(o, px, {c});"),
            (D::STORAGE_IMAGE, Res::OutF32),
        ),
        (
            "image rgba32f, per pixel",
            "imageStore of vec4(px/size, 0, 1), R32G32B32A32_SFLOAT",
            "layout(set = 0, binding = 0, rgba32f) writeonly uniform image2D o;",
            format!("imageStore(o, px, {varying});"),
            (D::STORAGE_IMAGE, Res::OutF32),
        ),
        (
            "image rgba8, constant",
            "imageStore of a constant, R8G8B8A8_UNORM storage image",
            "layout(set = 0, binding = 0, rgba8) writeonly uniform image2D o;",
            format!("imageStore(o, px, {c});"),
            (D::STORAGE_IMAGE, Res::Out8),
        ),
        (
            "image rgba8, per pixel",
            "imageStore of vec4(px/size, 0, 1), R8G8B8A8_UNORM",
            "layout(set = 0, binding = 0, rgba8) writeonly uniform image2D o;",
            format!("imageStore(o, px, {varying});"),
            (D::STORAGE_IMAGE, Res::Out8),
        ),
        (
            "SSBO uint (packUnorm4x8)",
            "o[y*w+x] = packUnorm4x8(constant), 4 B/px storage buffer",
            "layout(std430, set = 0, binding = 0) writeonly buffer O { uint o[]; };",
            format!("o[px.y * pc.size.x + px.x] = packUnorm4x8({c});"),
            (D::STORAGE_BUFFER, Res::OutU32),
        ),
        (
            "SSBO uint, per pixel",
            "o[y*w+x] = packUnorm4x8(vec4(px/size, 0, 1)), 4 B/px",
            "layout(std430, set = 0, binding = 0) writeonly buffer O { uint o[]; };",
            format!("o[px.y * pc.size.x + px.x] = packUnorm4x8({varying});"),
            (D::STORAGE_BUFFER, Res::OutU32),
        ),
        (
            "SSBO vec4",
            "o[y*w+x] = constant, 16 B/px storage buffer",
            "layout(std430, set = 0, binding = 0) writeonly buffer O { vec4 o[]; };",
            format!("o[px.y * pc.size.x + px.x] = {c};"),
            (D::STORAGE_BUFFER, Res::OutVec4),
        ),
        (
            "texel buffer rgba8",
            "imageStore(imageBuffer, y*w+x, constant), R8G8B8A8_UNORM storage texel buffer",
            "layout(set = 0, binding = 0, rgba8) writeonly uniform imageBuffer o;",
            format!("imageStore(o, px.y * pc.size.x + px.x, {c});"),
            (D::STORAGE_TEXEL_BUFFER, Res::OutTexel8),
        ),
    ] {
        add(
            "store",
            label,
            what,
            format!("{decl}\nvoid shade(ivec2 px) {{ {body} }}\n"),
            vec![binding],
            g8,
            one,
            Check::None,
        );
    }
    // 3. G-buffer reads (position + normal, summed, stored to rgba8).
    let read_body = |path: ReadPath, alpha: &str, extra: &str| -> (String, Vec<(D, Res)>) {
        let (decl, mut bindings) = read_path(path);
        let mut all = vec![(D::STORAGE_IMAGE, Res::Out8)];
        all.append(&mut bindings);
        let body = format!(
            "{OUT8}{decl}{SUM_STORE}{extra}\nvoid shade(ivec2 px) {{\n    vec4 p, n;\n    load(px, p, n);\n    store_sum(px, p, n, {alpha});\n}}\n"
        );
        (body, all)
    };
    for (label, what, path, bytes, check) in [
        (
            "sampler2D texelFetch",
            "two RGBA32F sampled images, texelFetch (the renderer's path)",
            ReadPath::Sampler,
            32,
            Check::Reference,
        ),
        (
            "image2D imageLoad",
            "two RGBA32F storage images (readonly), imageLoad",
            ReadPath::Image,
            32,
            Check::SameRgb(0),
        ),
        (
            "SSBO vec4",
            "two vec4 storage buffers, index y*w+x",
            ReadPath::Ssbo,
            32,
            Check::SameRgb(0),
        ),
        (
            "samplerBuffer texelFetch",
            "two RGBA32F uniform texel buffers, texelFetch(buf, y*w+x)",
            ReadPath::TexelBuffer,
            32,
            Check::SameRgb(0),
        ),
        (
            "packed RGBA32UI (16 B)",
            "one RGBA32UI plane: position bits xyz + octahedral normal (packSnorm2x16), usampler2D",
            ReadPath::Packed,
            16,
            Check::Report,
        ),
        (
            "RGBA32F pos + RGBA16F normal (24 B)",
            "position RGBA32F + normal RGBA16F, sampler2D texelFetch",
            ReadPath::Half,
            24,
            Check::SameRgb(2),
        ),
    ] {
        let (decls, bindings) = read_body(path, "1.0", "");
        add(
            "read",
            label,
            &format!("{what}; {bytes} B/px read + 4 B/px rgba8 store"),
            decls,
            bindings,
            g8,
            one,
            check,
        );
    }
    {
        // The renderer's combination today: sampler2D reads, RGBA32F output.
        let (decl, mut bindings) = read_path(ReadPath::Sampler);
        let mut all = vec![(D::STORAGE_IMAGE, Res::OutF32)];
        all.append(&mut bindings);
        let decls = format!(
            "layout(set = 0, binding = 0, rgba32f) writeonly uniform image2D o;\n{decl}\nvoid shade(ivec2 px) {{\n    vec4 p, n;\n    load(px, p, n);\n    vec4 s = p * 0.05 + n * 0.5;\n    imageStore(o, px, vec4(s.xyz + 0.01 * s.w + 0.5, 1.0));\n}}\n"
        );
        add(
            "read",
            "sampler2D texelFetch -> rgba32f out",
            "as `sampler2D texelFetch` but stored into the RGBA32F image (the renderer's output today)",
            decls,
            all,
            g8,
            one,
            Check::None,
        );
    }
    // 4. Dispatch shape with the sampler2D read body.
    for group in [(8, 8), (16, 8), (8, 16), (32, 2), (16, 16), (4, 4), (64, 1)] {
        let (decls, bindings) = read_body(ReadPath::Sampler, "1.0", "");
        let note = if group == (8, 8) {
            " (= read sampler2D; a repeat)"
        } else {
            ""
        };
        add(
            "shape",
            &format!("group {}x{}, 1 px/inv{note}", group.0, group.1),
            "sampler2D read body",
            decls,
            bindings,
            group,
            one,
            Check::SameRgb(0),
        );
    }
    for (per, what) in [((2, 1), "2 px/inv (2x1)"), ((2, 2), "4 px/inv (2x2)")] {
        let (decls, bindings) = read_body(ReadPath::Sampler, "1.0", "");
        add(
            "shape",
            &format!("group 8x8, {what}"),
            "sampler2D read body, unrolled over adjacent pixels",
            decls,
            bindings,
            g8,
            per,
            Check::SameRgb(0),
        );
    }
    // 5. Branchy against branch-free x^e, 16 per pixel on per-pixel inputs.
    for (label, f, what) in [
        (
            "pow(x, e) x16",
            "pow_plain",
            "16 x pow(x, e): the plain function",
        ),
        (
            "branchy x^e x16",
            "pow_branchy",
            "16 x (t < 0.1 ? exp(e*series(t)) : pow(x, e)) as if/else",
        ),
        (
            "branch-free x^e x16",
            "pow_branchfree",
            "16 x exp(e * (t < 0.1 ? series(t) : log(x)))",
        ),
    ] {
        let extra = format!(
            "{SERIES_POW}\nfloat many_pow(vec4 n) {{\n    float acc = 0.0;\n    for (int i = 0; i < 16; ++i) {{\n        float x = fract(n.w + float(i) * 0.618034);\n        float e = 1.0 + 63.0 * fract(n.w * 7.0 + float(i) * 0.37);\n        acc += {f}(x, e);\n    }}\n    return acc;\n}}\n"
        );
        let (decls, bindings) = read_body(ReadPath::Sampler, "many_pow(n) * 0.0625", &extra);
        add(
            "branch",
            label,
            &format!("sampler2D read body + {what}"),
            decls,
            bindings,
            g8,
            one,
            Check::SameRgb(0),
        );
    }
    v
}

// ---------------------------------------------------------------- timing

fn time_once(ctx: &Context, ts: &Timestamps, p: &Pipe, w: u32, h: u32) -> Result<f64> {
    ctx.submit_and_wait(|cmd| {
        ts.reset(ctx, cmd);
        ts.write(ctx, cmd, 0, false);
        p.record(ctx, cmd, w, h);
        ts.write(ctx, cmd, 0, true);
        Ok(())
    })?;
    Ok(ts.read_ms(ctx)?[0])
}

/// Clears the rgba8 output, runs `p`, and reads the output back.
fn output8(
    ctx: &Context,
    res: &Resources,
    readback: &Buffer,
    p: &Pipe,
    w: u32,
    h: u32,
) -> Result<Vec<u8>> {
    let out = res.image(Res::Out8).raw;
    let layout = |cmd,
                  old,
                  new,
                  src: (vk::PipelineStageFlags2, vk::AccessFlags2),
                  dst: (vk::PipelineStageFlags2, vk::AccessFlags2)| {
        sync::transition(
            ctx,
            cmd,
            &[ImageTransition {
                image: out,
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: old,
                new_layout: new,
                src_stage: src.0,
                src_access: src.1,
                dst_stage: dst.0,
                dst_access: dst.1,
            }],
        )
    };
    let compute_write = (
        vk::PipelineStageFlags2::COMPUTE_SHADER,
        vk::AccessFlags2::SHADER_STORAGE_WRITE,
    );
    ctx.submit_and_wait(|cmd| {
        layout(
            cmd,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            compute_write,
            (
                vk::PipelineStageFlags2::CLEAR,
                vk::AccessFlags2::TRANSFER_WRITE,
            ),
        );
        // SAFETY: `cmd` is recording; the image is in TRANSFER_DST_OPTIMAL.
        unsafe {
            ctx.device.cmd_clear_color_image(
                cmd,
                out,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: [0.0; 4] },
                &[deferlight::vk::full_range(vk::ImageAspectFlags::COLOR)],
            )
        };
        layout(
            cmd,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::GENERAL,
            (
                vk::PipelineStageFlags2::CLEAR,
                vk::AccessFlags2::TRANSFER_WRITE,
            ),
            compute_write,
        );
        p.record(ctx, cmd, w, h);
        layout(
            cmd,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            compute_write,
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
        );
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            })];
        // SAFETY: the buffer holds w*h*4 bytes.
        unsafe {
            ctx.device.cmd_copy_image_to_buffer(
                cmd,
                out,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.raw,
                &region,
            )
        };
        sync::copies_to_host(ctx, cmd);
        // Later dispatches write the image again (write after read).
        layout(
            cmd,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            vk::ImageLayout::GENERAL,
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
            compute_write,
        );
        Ok(())
    })?;
    Ok(readback.read()?.to_vec())
}

/// Linear-interpolated percentile of sorted samples.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn check_formats(ctx: &Context, pixels: u64) -> Result<()> {
    use vk::FormatFeatureFlags as F;
    for (format, optimal, buffer) in [
        (
            vk::Format::R32G32B32A32_SFLOAT,
            F::SAMPLED_IMAGE | F::STORAGE_IMAGE | F::TRANSFER_DST,
            F::UNIFORM_TEXEL_BUFFER,
        ),
        (
            vk::Format::R8G8B8A8_UNORM,
            F::STORAGE_IMAGE | F::TRANSFER_SRC | F::TRANSFER_DST,
            F::STORAGE_TEXEL_BUFFER,
        ),
        (
            vk::Format::R32G32B32A32_UINT,
            F::SAMPLED_IMAGE | F::TRANSFER_DST,
            F::empty(),
        ),
        (
            vk::Format::R16G16B16A16_SFLOAT,
            F::SAMPLED_IMAGE | F::TRANSFER_DST,
            F::empty(),
        ),
    ] {
        // SAFETY: valid physical device.
        let props = unsafe {
            ctx.instance
                .get_physical_device_format_properties(ctx.physical_device, format)
        };
        ensure!(
            props.optimal_tiling_features.contains(optimal),
            "{format:?} lacks {optimal:?} (optimal tiling) on this device"
        );
        ensure!(
            props.buffer_features.contains(buffer),
            "{format:?} lacks {buffer:?} (buffers) on this device"
        );
    }
    let limits = ctx.properties.limits;
    ensure!(
        limits.max_texel_buffer_elements as u64 >= pixels,
        "maxTexelBufferElements {} < {pixels} pixels",
        limits.max_texel_buffer_elements
    );
    ensure!(
        limits.max_storage_buffer_range as u64 >= pixels * 16,
        "maxStorageBufferRange {} < {} bytes",
        limits.max_storage_buffer_range,
        pixels * 16
    );
    Ok(())
}

struct Row {
    section: &'static str,
    label: String,
    median: f64,
    p10: f64,
    p90: f64,
    ratio: f64,
    ns_px: f64,
    check: String,
}

fn main() {
    // Lavapipe at a non-default LP_NATIVE_VECTOR_WIDTH needs a shader cache
    // of its own (deferlight::vk::lavapipe). SAFETY: one thread, before
    // Vulkan is loaded.
    unsafe { deferlight::vk::lavapipe::use_cache_for_width() };
    let args = Args::parse();
    let fail = |e: anyhow::Error| -> ! {
        eprintln!("data_paths: error: {e:#}");
        std::process::exit(1)
    };
    if args.runs == 0 || args.width == 0 || args.height == 0 {
        fail(anyhow::anyhow!(
            "--runs, --width and --height must be at least 1"
        ));
    }
    // The validation layer is required, whatever DEFERLIGHT_VALIDATION says.
    let options = ContextOptions {
        validation: Validation::Required,
        ..ContextOptions::from_env()
    };
    let ctx = Context::new(&options)
        .context("creating the Vulkan context")
        .unwrap_or_else(|e| fail(e));
    let log = ctx.validation_log();
    if let Err(e) = experiment(&ctx, &args) {
        // Exit without tearing down: the objects of a half-finished run would
        // only add leak reports to the messages that matter.
        fail(e);
    }
    drop(ctx);
    // Teardown messages (leaked objects) count too.
    if let Err(e) = no_messages(&log, "at teardown") {
        fail(e);
    }
}

/// Fails when the validation layer reported anything.
fn no_messages(log: &ValidationLog, when: &str) -> Result<()> {
    let messages = log.messages();
    if messages.is_empty() {
        return Ok(());
    }
    bail!(
        "{} validation message(s) {when}; the first: {}",
        messages.len(),
        messages[0]
    )
}

fn experiment(ctx: &Context, args: &Args) -> Result<()> {
    let (w, h) = (args.width, args.height);
    let pixels = w as u64 * h as u64;
    let log = ctx.validation_log();
    let fail_on_messages = |when: &str| no_messages(&log, when);
    check_formats(ctx, pixels)?;
    let load_start = loadavg();

    let mut all = variants();
    if !args.only.is_empty() {
        all.retain(|v| {
            let name = format!("{}/{}", v.section, v.label);
            v.label == "empty 8x8" || args.only.iter().any(|o| name.contains(o.as_str()))
        });
    }
    if let Some(dir) = &args.dump_glsl {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for v in &all {
            let name: String = format!("{}_{}", v.section, v.label)
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let path = dir.join(format!("{name}.comp"));
            std::fs::write(&path, &v.glsl)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let res = Resources::new(ctx, w, h)?;
    let mut counts: Vec<(vk::DescriptorType, u32)> = Vec::new();
    let fill_bindings = vec![
        (vk::DescriptorType::STORAGE_BUFFER, Res::PosBuf),
        (vk::DescriptorType::STORAGE_BUFFER, Res::NrmBuf),
        (vk::DescriptorType::STORAGE_BUFFER, Res::PackedBuf),
        (vk::DescriptorType::STORAGE_BUFFER, Res::Nrm16Buf),
    ];
    for (ty, _) in all
        .iter()
        .flat_map(|v| v.bindings.iter())
        .chain(fill_bindings.iter())
    {
        match counts.iter_mut().find(|(t, _)| t == ty) {
            Some((_, n)) => *n += 1,
            None => counts.push((*ty, 1)),
        }
    }
    let sizes: Vec<vk::DescriptorPoolSize> = counts
        .iter()
        .map(|(ty, n)| vk::DescriptorPoolSize {
            ty: *ty,
            descriptor_count: *n,
        })
        .collect();
    // SAFETY: valid device and create info.
    let pool = unsafe {
        ctx.device.create_descriptor_pool(
            &vk::DescriptorPoolCreateInfo::default()
                .max_sets(all.len() as u32 + 1)
                .pool_sizes(&sizes),
            None,
        )
    }
    .context("vkCreateDescriptorPool")?;

    let fill = Pipe::new(
        ctx,
        pool,
        &res,
        "fill",
        &shader((8, 8), (1, 1), FILL),
        &fill_bindings,
        (8, 8),
    )?;
    eprintln!("data_paths: compiling {} variants", all.len());
    let mut pipes = Vec::new();
    for v in &all {
        let covers = (v.group.0 * v.per.0, v.group.1 * v.per.1);
        pipes.push(Pipe::new(
            ctx,
            pool,
            &res,
            &v.label,
            &v.glsl,
            &v.bindings,
            covers,
        )?);
    }
    fill_inputs(ctx, &res, &fill, w, h)?;
    fail_on_messages("while setting up")?;

    let ts = Timestamps::new(ctx, 1)?.context("the queue has no timestamps")?;
    eprintln!(
        "data_paths: warm-up ({} dispatches per variant)",
        args.warmup
    );
    for _ in 0..args.warmup {
        for p in &pipes {
            time_once(ctx, &ts, p, w, h)?;
        }
    }

    // Output checks against the reference (the sampler2D read into rgba8).
    let readback = Buffer::new(
        ctx,
        "readback",
        pixels * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    let mut checks = vec![String::new(); all.len()];
    let reference = all.iter().position(|v| v.check == Check::Reference);
    if let Some(r) = reference {
        let want = output8(ctx, &res, &readback, &pipes[r], w, h)?;
        let uncovered = want.chunks(4).filter(|px| px[3] != 255).count();
        ensure!(
            uncovered == 0,
            "reference variant left {uncovered} pixels unwritten"
        );
        checks[r] = "reference".into();
        for (i, v) in all.iter().enumerate() {
            let tol = match v.check {
                Check::SameRgb(t) => Some(t),
                Check::Report => None,
                Check::None | Check::Reference => continue,
            };
            let got = output8(ctx, &res, &readback, &pipes[i], w, h)?;
            let mut max_diff = 0u8;
            let mut differing = 0usize;
            for (a, b) in want.chunks(4).zip(got.chunks(4)) {
                let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
                max_diff = max_diff.max(d);
                differing += (d > 0) as usize;
            }
            checks[i] = if max_diff == 0 {
                "same".into()
            } else {
                format!("max diff {max_diff}/255 at {differing} px")
            };
            if let Some(t) = tol {
                ensure!(
                    max_diff <= t,
                    "{}: output differs from the reference: {}",
                    v.label,
                    checks[i]
                );
            }
        }
    }
    readback.destroy(ctx);
    fail_on_messages("while checking outputs")?;

    eprintln!(
        "data_paths: timing {} variants x {} runs, interleaved",
        all.len(),
        args.runs
    );
    let mut samples = vec![Vec::with_capacity(args.runs); all.len()];
    for run in 0..args.runs {
        for k in 0..pipes.len() {
            let i = (run + k) % pipes.len();
            samples[i].push(time_once(ctx, &ts, &pipes[i], w, h)?);
        }
    }
    let load_end = loadavg();
    fail_on_messages("while timing")?;

    let floor_index = all
        .iter()
        .position(|v| v.label == "empty 8x8")
        .context("the empty floor variant")?;
    let stats: Vec<(f64, f64, f64)> = samples
        .iter_mut()
        .map(|s| {
            s.sort_by(f64::total_cmp);
            (percentile(s, 0.5), percentile(s, 0.1), percentile(s, 0.9))
        })
        .collect();
    let floor = stats[floor_index].0;
    let rows: Vec<Row> = all
        .iter()
        .zip(&stats)
        .zip(&checks)
        .map(|((v, &(median, p10, p90)), check)| Row {
            section: v.section,
            label: v.label.clone(),
            median,
            p10,
            p90,
            ratio: median / floor,
            ns_px: median * 1e6 / pixels as f64,
            check: check.clone(),
        })
        .collect();

    println!("## data_paths");
    println!();
    println!("- device: {}", ctx.device_name());
    println!(
        "- frame: {w}x{h} ({pixels} px); {} timed runs per variant after {} warm-up \
         dispatches, interleaved round robin; GPU timestamps around the dispatch",
        args.runs, args.warmup
    );
    println!(
        "- validation layer: {}; messages: {}",
        if ctx.validation_enabled() {
            "on"
        } else {
            "off"
        },
        log.len()
    );
    println!("- load average (1/5/15 min): {load_start} at start, {load_end} at end");
    println!();
    println!("| section | variant | median ms | p10–p90 ms | × empty | ns/px | output check |");
    println!("|---|---|---:|---:|---:|---:|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.2} | {:.2}–{:.2} | {:.2} | {:.2} | {} |",
            r.section, r.label, r.median, r.p10, r.p90, r.ratio, r.ns_px, r.check
        );
    }
    println!();
    println!("Variants:");
    for v in &all {
        println!(
            "- {} / {}: {} (group {}x{}, {}x{} px per invocation)",
            v.section, v.label, v.what, v.group.0, v.group.1, v.per.0, v.per.1
        );
    }

    if let Some(path) = &args.csv {
        let mut out =
            csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
        out.write_record([
            "section",
            "variant",
            "median_ms",
            "p10_ms",
            "p90_ms",
            "x_empty",
            "ns_per_px",
            "check",
            "runs",
            "width",
            "height",
            "device",
        ])?;
        for r in &rows {
            out.write_record([
                r.section.to_string(),
                r.label.clone(),
                format!("{:.4}", r.median),
                format!("{:.4}", r.p10),
                format!("{:.4}", r.p90),
                format!("{:.4}", r.ratio),
                format!("{:.4}", r.ns_px),
                r.check.clone(),
                args.runs.to_string(),
                w.to_string(),
                h.to_string(),
                ctx.device_name(),
            ])?;
        }
        out.flush()?;
    }

    ts.destroy(ctx);
    fill.destroy(ctx);
    for p in pipes {
        p.destroy(ctx);
    }
    // SAFETY: the device is idle; the sets are freed with the pool.
    unsafe { ctx.device.destroy_descriptor_pool(pool, None) };
    res.destroy(ctx);
    Ok(())
}
