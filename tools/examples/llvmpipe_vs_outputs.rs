//! Minimal reproduction of a lavapipe (Mesa 22.3, LLVM 15) heap overflow at
//! `LP_NATIVE_VECTOR_WIDTH=128`, with no deferlight code: only ash and
//! shaderc.
//!
//! A vertex shader copies a per-draw struct of nine vec4s (read from a
//! storage buffer indexed by a push constant, the shape of deferlight's
//! G-buffer vertex stage, or from a uniform buffer, or made of constants)
//! into flat outputs. The program makes `--draws` draws of `--triangles`
//! triangles each into an RGBA32F target, `--frames` times.
//!
//! The overflow needs a 256-bit run first. llvmpipe's on-disk shader cache
//! leaves the vector width out of its key, so a later 128-bit run with the
//! same cache loads the eight-wide vertex code. That code stores eight
//! vertices per loop iteration (`vextractf128` of a 256-bit register;
//! vertex stride 20 + 16 × outputs bytes) into a vertex buffer the draw
//! module sized for four: the count rounded up to four, plus 32 bytes. A
//! draw whose count is 1 to 4 past a multiple of eight writes past the
//! block. `docs/experiments/llvmpipe-128/cache-width.sh` runs the sequence
//! on a fresh cache. Under Electric Fence the program faults on that store.
//!
//! ```text
//! cargo build --release -p deferlight-cli --example llvmpipe_vs_outputs
//! docs/experiments/llvmpipe-128/cache-width.sh      # 128 after 256 on one cache: aborts
//! ```
//!
//! `--source` picks where the struct comes from: `storage`, `uniform` (a
//! uniform buffer bound with a dynamic offset per draw) or `constant` (no
//! buffer). After a 256-bit run all three overflow, so the storage buffer is
//! not the trigger.
//! `--outputs` flat vec4s (1..=9; up to 28 with `constant`), `--smooth` makes
//! them interpolated, `--extra-smooth N` adds N smooth vec4s (first with
//! `--smooth-first`). These only change which code the cache holds. The
//! cause and the workaround: docs/lavapipe.md; the configurations measured:
//! docs/experiments/llvmpipe-128.md.
use std::ffi::CStr;

use anyhow::{bail, Context as _, Result};
use ash::vk;
use clap::{Parser, ValueEnum};

// Links glslang and SPIRV-Tools beside Debian's libshaderc (see build-support/).
extern crate shaderc_link;

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum Source {
    Storage,
    Uniform,
    Constant,
}

#[derive(Parser)]
#[command(
    about = "Reproduces lavapipe's heap corruption at 128 bits after a 256-bit run on the same shader cache"
)]
struct Args {
    #[arg(long, value_enum, default_value = "storage")]
    source: Source,
    /// Frames (one submission each, waited for).
    #[arg(long, default_value_t = 200)]
    frames: u32,
    /// Draws per frame, each with its own struct index.
    #[arg(long, default_value_t = 37)]
    draws: u32,
    /// Triangles per draw.
    #[arg(long, default_value_t = 100)]
    triangles: u32,
    /// vec4s of the struct copied into flat outputs (1..=9).
    #[arg(long, default_value_t = 9)]
    outputs: u32,
    /// Interpolate the outputs instead of passing them flat.
    #[arg(long)]
    smooth: bool,
    /// Smooth vec4 outputs besides (interpolated, not read from the buffer).
    #[arg(long, default_value_t = 0)]
    extra_smooth: u32,
    /// Put the smooth outputs first (locations 0..), the struct's after them.
    #[arg(long)]
    smooth_first: bool,
    /// Target size in pixels (square).
    #[arg(long, default_value_t = 128)]
    size: u32,
}

/// The struct: eight colors and one vec4 of scalars, 144 bytes.
const STRUCT_BYTES: u64 = 9 * 16;

/// The varyings between the two stages: the struct's `outputs` vec4s
/// (`qualifier` "flat" or "smooth") and `extra` smooth vec4s, the extra ones
/// first where `smooth_first`.
struct Varyings {
    outputs: u32,
    qualifier: &'static str,
    extra: u32,
    smooth_first: bool,
}

impl Varyings {
    /// Their declarations, `dir` "out" or "in".
    fn declare(&self, dir: &str) -> String {
        let (struct_at, extra_at) = if self.smooth_first {
            (self.extra, 0)
        } else {
            (0, self.outputs)
        };
        let mut decl = format!(
            "layout(location = {struct_at}) {} {dir} vec4 v_out[{}];\n",
            self.qualifier, self.outputs
        );
        if self.extra > 0 {
            decl += &format!(
                "layout(location = {extra_at}) smooth {dir} vec4 v_extra[{}];\n",
                self.extra
            );
        }
        decl
    }
}

fn vertex_source(source: Source, v: &Varyings) -> String {
    let decl = match source {
        Source::Storage => {
            "struct S { vec4 c[8]; vec4 s; };\n\
             layout(set = 0, binding = 0, std430) readonly buffer B { S items[]; };\n"
        }
        // Bound with a dynamic offset: the draw's struct is at offset 0.
        Source::Uniform => {
            "struct S { vec4 c[8]; vec4 s; };\n\
             layout(set = 0, binding = 0, std140) uniform B { S item; };\n"
        }
        Source::Constant => "",
    };
    let read = |k: u32| match source {
        Source::Storage if k < 8 => format!("items[pc.index].c[{k}]"),
        Source::Storage => "items[pc.index].s".to_string(),
        Source::Uniform if k < 8 => format!("item.c[{k}]"),
        Source::Uniform => "item.s".to_string(),
        Source::Constant => format!("vec4(float(pc.index) + {k}.0)"),
    };
    let mut body = String::new();
    for k in 0..v.outputs {
        body += &format!("    v_out[{k}] = {};\n", read(k));
    }
    for k in 0..v.extra {
        body += &format!("    v_extra[{k}] = vec4(float(gl_VertexIndex) * {k}.0);\n");
    }
    format!(
        "#version 460\n{decl}{}\
         layout(push_constant) uniform P {{ uint index; uint triangles; }} pc;\n\
         void main() {{\n\
         {body}\
             uint t = uint(gl_VertexIndex) / 3u, c = uint(gl_VertexIndex) % 3u;\n\
             float x = -1.0 + 2.0 * float(t) / float(pc.triangles);\n\
             vec2 p = vec2(x + (c == 1u ? 0.05 : 0.0), c == 2u ? 1.0 : -1.0);\n\
             gl_Position = vec4(p, 0.5, 1.0);\n\
         }}\n",
        v.declare("out")
    )
}

fn fragment_source(v: &Varyings) -> String {
    let extra_sum = if v.extra == 0 {
        String::new()
    } else {
        format!("for (int k = 0; k < {}; ++k) s += v_extra[k];\n", v.extra)
    };
    format!(
        "#version 460\n{}\
         layout(location = 0) out vec4 color;\n\
         void main() {{\n\
             vec4 s = vec4(0.0);\n\
             for (int k = 0; k < {}; ++k) s += v_out[k];\n\
             {extra_sum}\
             color = s;\n\
         }}\n",
        v.declare("in"),
        v.outputs
    )
}

fn compile(src: &str, kind: shaderc::ShaderKind, name: &str) -> Result<Vec<u32>> {
    let compiler = shaderc::Compiler::new().context("shaderc")?;
    let out = compiler
        .compile_into_spirv(src, kind, name, "main", None)
        .with_context(|| format!("compiling {name}:\n{src}"))?;
    Ok(out.as_binary().to_vec())
}

struct Gpu {
    _entry: ash::Entry,
    instance: ash::Instance,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    family: u32,
}

fn gpu() -> Result<Gpu> {
    // SAFETY: loading the system Vulkan loader.
    let entry = unsafe { ash::Entry::load() }.context("Vulkan loader")?;
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_2);
    let info = vk::InstanceCreateInfo::default().application_info(&app);
    // SAFETY: valid create info; every object is destroyed before exit.
    unsafe {
        let instance = entry.create_instance(&info, None)?;
        let physical = *instance
            .enumerate_physical_devices()?
            .first()
            .context("no Vulkan device")?;
        let props = instance.get_physical_device_properties(physical);
        let name = CStr::from_ptr(props.device_name.as_ptr());
        eprintln!("device: {}", name.to_string_lossy());
        let family = instance
            .get_physical_device_queue_family_properties(physical)
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            .context("no graphics queue")? as u32;
        let prio = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&prio)];
        let device = instance.create_device(
            physical,
            &vk::DeviceCreateInfo::default().queue_create_infos(&queues),
            None,
        )?;
        let queue = device.get_device_queue(family, 0);
        Ok(Gpu {
            _entry: entry,
            instance,
            physical,
            device,
            queue,
            family,
        })
    }
}

/// A buffer or image's memory, host-visible where `host`.
unsafe fn memory(g: &Gpu, req: vk::MemoryRequirements, host: bool) -> Result<vk::DeviceMemory> {
    let want = if host {
        vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT
    } else {
        vk::MemoryPropertyFlags::empty()
    };
    let props = unsafe { g.instance.get_physical_device_memory_properties(g.physical) };
    let index = (0..props.memory_type_count)
        .find(|&i| {
            req.memory_type_bits & (1 << i) != 0
                && props.memory_types[i as usize].property_flags.contains(want)
        })
        .context("no memory type")?;
    let info = vk::MemoryAllocateInfo::default()
        .allocation_size(req.size)
        .memory_type_index(index);
    Ok(unsafe { g.device.allocate_memory(&info, None)? })
}

/// The host-visible buffer of `draws` structs, `stride` bytes apart (a
/// multiple of the uniform-buffer offset alignment), filled with a pattern.
struct Structs {
    buffer: vk::Buffer,
    memory: vk::DeviceMemory,
    stride: u64,
}

unsafe fn structs(g: &Gpu, draws: u32) -> Result<Structs> {
    let d = &g.device;
    let limits = unsafe { g.instance.get_physical_device_properties(g.physical) }.limits;
    let align = limits.min_uniform_buffer_offset_alignment.max(1);
    let stride = STRUCT_BYTES.div_ceil(align) * align;
    let bytes = stride * draws as u64;
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER;
    let info = vk::BufferCreateInfo::default().size(bytes).usage(usage);
    // SAFETY: valid create infos; the memory is mapped whole and written
    // within `bytes`.
    unsafe {
        let buffer = d.create_buffer(&info, None)?;
        let memory = memory(g, d.get_buffer_memory_requirements(buffer), true)?;
        d.bind_buffer_memory(buffer, memory, 0)?;
        let ptr = d.map_memory(memory, 0, bytes, vk::MemoryMapFlags::empty())? as *mut f32;
        for i in 0..(bytes / 4) as usize {
            *ptr.add(i) = (i % 97) as f32 / 97.0;
        }
        Ok(Structs {
            buffer,
            memory,
            stride,
        })
    }
}

/// The RGBA32F color target, its render pass and framebuffer.
struct Target {
    image: vk::Image,
    memory: vk::DeviceMemory,
    view: vk::ImageView,
    render_pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    area: vk::Rect2D,
}

unsafe fn target(g: &Gpu, size: u32) -> Result<Target> {
    let d = &g.device;
    let format = vk::Format::R32G32B32A32_SFLOAT;
    let extent = vk::Extent2D {
        width: size,
        height: size,
    };
    let range = vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .level_count(1)
        .layer_count(1);
    let attachment = [vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .final_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)];
    let color_ref = [vk::AttachmentReference::default()
        .attachment(0)
        .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)];
    let subpass = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_ref)];
    // SAFETY: valid create infos on one device.
    unsafe {
        let image = d.create_image(
            &vk::ImageCreateInfo::default()
                .image_type(vk::ImageType::TYPE_2D)
                .format(format)
                .extent(extent.into())
                .mip_levels(1)
                .array_layers(1)
                .samples(vk::SampleCountFlags::TYPE_1)
                .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT),
            None,
        )?;
        let memory = memory(g, d.get_image_memory_requirements(image), false)?;
        d.bind_image_memory(image, memory, 0)?;
        let view = d.create_image_view(
            &vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(range),
            None,
        )?;
        let render_pass = d.create_render_pass(
            &vk::RenderPassCreateInfo::default()
                .attachments(&attachment)
                .subpasses(&subpass),
            None,
        )?;
        let views = [view];
        let framebuffer = d.create_framebuffer(
            &vk::FramebufferCreateInfo::default()
                .render_pass(render_pass)
                .attachments(&views)
                .width(size)
                .height(size)
                .layers(1),
            None,
        )?;
        Ok(Target {
            image,
            memory,
            view,
            render_pass,
            framebuffer,
            area: vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            },
        })
    }
}

/// The vertex stage's one descriptor (the structs, as `source` reads them)
/// and push constants (struct index, triangles per draw).
struct Binding {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    /// A uniform buffer is bound per draw with a dynamic offset.
    dynamic: bool,
}

unsafe fn binding(g: &Gpu, source: Source, structs: &Structs) -> Result<Binding> {
    let d = &g.device;
    let dynamic = source == Source::Uniform;
    let ty = if dynamic {
        vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC
    } else {
        vk::DescriptorType::STORAGE_BUFFER
    };
    let bindings = [vk::DescriptorSetLayoutBinding::default()
        .binding(0)
        .descriptor_type(ty)
        .descriptor_count(1)
        .stage_flags(vk::ShaderStageFlags::VERTEX)];
    let push = [vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX)
        .size(8)];
    let sizes = [vk::DescriptorPoolSize {
        ty,
        descriptor_count: 1,
    }];
    let info = [vk::DescriptorBufferInfo {
        buffer: structs.buffer,
        offset: 0,
        range: if dynamic {
            STRUCT_BYTES
        } else {
            vk::WHOLE_SIZE
        },
    }];
    // SAFETY: valid create infos; the set is written before any use.
    unsafe {
        let set_layout = d.create_descriptor_set_layout(
            &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
            None,
        )?;
        let set_layouts = [set_layout];
        let layout = d.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&push),
            None,
        )?;
        let pool = d.create_descriptor_pool(
            &vk::DescriptorPoolCreateInfo::default()
                .max_sets(1)
                .pool_sizes(&sizes),
            None,
        )?;
        let set = d.allocate_descriptor_sets(
            &vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&set_layouts),
        )?[0];
        let write = [vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(ty)
            .buffer_info(&info)];
        d.update_descriptor_sets(&write, &[]);
        Ok(Binding {
            set_layout,
            layout,
            pool,
            set,
            dynamic,
        })
    }
}

/// The graphics pipeline of the two stages, with no vertex input (positions
/// come from `gl_VertexIndex`).
unsafe fn pipeline(
    g: &Gpu,
    modules: [vk::ShaderModule; 2],
    layout: vk::PipelineLayout,
    target: &Target,
) -> Result<vk::Pipeline> {
    let stages = [
        (vk::ShaderStageFlags::VERTEX, modules[0]),
        (vk::ShaderStageFlags::FRAGMENT, modules[1]),
    ]
    .map(|(stage, module)| {
        vk::PipelineShaderStageCreateInfo::default()
            .stage(stage)
            .module(module)
            .name(c"main")
    });
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewports = [vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: target.area.extent.width as f32,
        height: target.area.extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    }];
    let scissors = [target.area];
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewports(&viewports)
        .scissors(&scissors);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .color_blend_state(&blend)
        .layout(layout)
        .render_pass(target.render_pass);
    // SAFETY: valid create info; the modules and layout are alive.
    let pipelines = unsafe {
        g.device
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    };
    Ok(pipelines.map_err(|(_, e)| e)?[0])
}

/// Records `a.draws` draws of `a.triangles` triangles into `cmd`, draw k
/// reading struct k.
unsafe fn record(
    g: &Gpu,
    cmd: vk::CommandBuffer,
    a: &Args,
    target: &Target,
    b: &Binding,
    pipeline: vk::Pipeline,
    stride: u64,
) -> Result<()> {
    let d = &g.device;
    let clear = [vk::ClearValue::default()];
    let begin = vk::RenderPassBeginInfo::default()
        .render_pass(target.render_pass)
        .framebuffer(target.framebuffer)
        .render_area(target.area)
        .clear_values(&clear);
    let bind = vk::PipelineBindPoint::GRAPHICS;
    // SAFETY: `cmd` is a fresh primary command buffer; every bound object
    // outlives its submissions.
    unsafe {
        d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())?;
        d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
        d.cmd_bind_pipeline(cmd, bind, pipeline);
        for k in 0..a.draws {
            let offset = [(k as u64 * stride) as u32];
            let dynamic: &[u32] = if b.dynamic { &offset } else { &[] };
            d.cmd_bind_descriptor_sets(cmd, bind, b.layout, 0, &[b.set], dynamic);
            let pc = [k, a.triangles];
            let stage = vk::ShaderStageFlags::VERTEX;
            d.cmd_push_constants(cmd, b.layout, stage, 0, as_bytes(&pc));
            d.cmd_draw(cmd, 3 * a.triangles, 1, 0, 0);
        }
        d.cmd_end_render_pass(cmd);
        d.end_command_buffer(cmd)?;
    }
    Ok(())
}

fn main() -> Result<()> {
    let a = Args::parse();
    let most = if a.source == Source::Constant { 28 } else { 9 };
    if !(1..=most).contains(&a.outputs) || a.outputs + a.extra_smooth > 28 {
        bail!("--outputs must be 1..=9 (1..=28 with --source constant), with --extra-smooth at most 28 locations in all");
    }
    let varyings = Varyings {
        outputs: a.outputs,
        qualifier: if a.smooth { "smooth" } else { "flat" },
        extra: a.extra_smooth,
        smooth_first: a.smooth_first,
    };
    let vs = compile(
        &vertex_source(a.source, &varyings),
        shaderc::ShaderKind::Vertex,
        "repro.vert",
    )?;
    let fs = compile(
        &fragment_source(&varyings),
        shaderc::ShaderKind::Fragment,
        "repro.frag",
    )?;
    let g = gpu()?;
    let d = &g.device;
    // SAFETY: plain object creation and recording on one device; the queue
    // is idle before anything is destroyed.
    unsafe {
        let structs = structs(&g, a.draws)?;
        let target = target(&g, a.size)?;
        let b = binding(&g, a.source, &structs)?;
        let module = |code: &[u32]| {
            d.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(code), None)
        };
        let modules = [module(&vs)?, module(&fs)?];
        let pipeline = pipeline(&g, modules, b.layout, &target)?;
        let cmd_pool = d.create_command_pool(
            &vk::CommandPoolCreateInfo::default().queue_family_index(g.family),
            None,
        )?;
        let cmd = d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(cmd_pool)
                .command_buffer_count(1),
        )?[0];
        record(&g, cmd, &a, &target, &b, pipeline, structs.stride)?;
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        for _ in 0..a.frames {
            d.queue_submit(g.queue, &submit, vk::Fence::null())?;
            d.queue_wait_idle(g.queue)?;
        }
        eprintln!("{} frames of {} draws: completed", a.frames, a.draws);
        d.destroy_pipeline(pipeline, None);
        d.destroy_command_pool(cmd_pool, None);
        for m in modules {
            d.destroy_shader_module(m, None);
        }
        d.destroy_descriptor_pool(b.pool, None);
        d.destroy_pipeline_layout(b.layout, None);
        d.destroy_descriptor_set_layout(b.set_layout, None);
        d.destroy_framebuffer(target.framebuffer, None);
        d.destroy_render_pass(target.render_pass, None);
        d.destroy_image_view(target.view, None);
        d.destroy_image(target.image, None);
        d.free_memory(target.memory, None);
        d.destroy_buffer(structs.buffer, None);
        d.free_memory(structs.memory, None);
        d.destroy_device(None);
        g.instance.destroy_instance(None);
    }
    Ok(())
}

/// `v`'s bytes (for push constants).
fn as_bytes(v: &[u32]) -> &[u8] {
    // SAFETY: u32 has no padding; the slice covers the same memory.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}
