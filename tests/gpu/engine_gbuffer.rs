//! An engine's own G-buffer, lit by deferlight's lighting pass alone: the
//! engine (`examples/engine/main.rs`'s device) ray-casts a sphere with its own
//! compute pass into seven RGBA32F images in deferlight's exact layout, hands
//! their views to `ShadePass::bind_views`, records the pass into its own
//! command buffer, submits, reads back, and checks the frame against the
//! float64 reference; the validation layer (synchronization validation on)
//! stays silent.
use std::sync::Mutex;

use ash::vk;
use deferlight::lighting::{Light, LightModel, LightingParams};
use deferlight::renderer::features::{DeviceClass, Features, FloatControls, ALL_CHANNELS};
use deferlight::renderer::shade::{ShadeInputs, ShadePass};
use deferlight::renderer::GBufferData;
use deferlight::vk::Context;
use deferlight_verify::compare;

use crate::engine::Engine;

/// A memory type of `e`'s device with `flags` among `bits`.
fn memory_type(e: &Engine, bits: u32, flags: vk::MemoryPropertyFlags) -> u32 {
    // SAFETY: valid physical device.
    let props = unsafe {
        e.instance
            .get_physical_device_memory_properties(e.physical_device)
    };
    (0..props.memory_type_count)
        .find(|&i| {
            bits & (1 << i) != 0
                && props.memory_types[i as usize]
                    .property_flags
                    .contains(flags)
        })
        .expect("a memory type")
}

/// An image with its own memory and view.
struct EngineImage {
    image: vk::Image,
    memory: vk::DeviceMemory,
    view: vk::ImageView,
}

fn create_image(e: &Engine, w: u32, h: u32, usage: vk::ImageUsageFlags) -> EngineImage {
    let info = vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(vk::Format::R32G32B32A32_SFLOAT)
        .extent(vk::Extent3D {
            width: w,
            height: h,
            depth: 1,
        })
        .mip_levels(1)
        .array_layers(1)
        .samples(vk::SampleCountFlags::TYPE_1)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage);
    // SAFETY: valid device and create infos (for all calls here).
    unsafe {
        let image = e.device.create_image(&info, None).expect("image");
        let req = e.device.get_image_memory_requirements(image);
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(memory_type(
                e,
                req.memory_type_bits,
                vk::MemoryPropertyFlags::DEVICE_LOCAL,
            ));
        let memory = e.device.allocate_memory(&alloc, None).expect("memory");
        e.device.bind_image_memory(image, memory, 0).expect("bind");
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(vk::Format::R32G32B32A32_SFLOAT)
            .subresource_range(color_range());
        let view = e.device.create_image_view(&view_info, None).expect("view");
        EngineImage {
            image,
            memory,
            view,
        }
    }
}

fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// The engine's G-buffer pass: ray-casts one sphere (centre, radius) into
/// the seven channels of deferlight's exact layout (position + facing code,
/// normal + shininess, ambient, diffuse, specular, emission, texel).
const GBUFFER_COMP: &str = r#"
#version 460
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) writeonly uniform image2D gbuffer[7];
layout(push_constant) uniform Camera { vec4 sphere; vec4 view; };  // view: w, h, tan(fov/2), aspect
void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(view.x) || px.y >= int(view.y)) return;
    vec2 ndc = vec2(2.0 * (float(px.x) + 0.5) / view.x - 1.0, 1.0 - 2.0 * (float(px.y) + 0.5) / view.y);
    vec3 d = normalize(vec3(ndc.x * view.z * view.w, ndc.y * view.z, -1.0));
    float b = dot(d, sphere.xyz);
    float disc = b * b - dot(sphere.xyz, sphere.xyz) + sphere.w * sphere.w;
    vec4 zero = vec4(0.0);
    if (disc < 0.0) {
        for (int i = 0; i < 7; ++i) imageStore(gbuffer[i], px, zero);  // facing code 0: background
        return;
    }
    vec3 P = d * (b - sqrt(disc));
    vec3 n = (P - sphere.xyz) / sphere.w;
    imageStore(gbuffer[0], px, vec4(P, 1.0));  // 1: front face
    imageStore(gbuffer[1], px, vec4(n, 32.0));
    imageStore(gbuffer[2], px, vec4(0.2, 0.2, 0.2, 1.0));
    imageStore(gbuffer[3], px, vec4(0.8, 0.3, 0.2, 1.0));
    imageStore(gbuffer[4], px, vec4(0.6, 0.6, 0.6, 1.0));
    imageStore(gbuffer[5], px, zero);
    imageStore(gbuffer[6], px, vec4(1.0));
}
"#;

/// What the frame gave.
struct Report {
    /// Pixels lit (the sphere).
    pub covered: usize,
    /// Largest error against the float64 reference on the read-back G-buffer.
    pub max_abs_error: f64,
}

/// One frame: the engine's G-buffer pass and deferlight's lighting pass in
/// the engine's own command buffer, submitted and read back by the engine.
fn frame(engine: &Engine, ctx: &Context, width: u32, height: u32) -> Result<Report, String> {
    let d = &engine.device;
    let gbuffer_usage = vk::ImageUsageFlags::STORAGE
        | vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::TRANSFER_SRC;
    let gbuffer: Vec<EngineImage> = (0..7)
        .map(|_| create_image(engine, width, height, gbuffer_usage))
        .collect();
    let output = create_image(
        engine,
        width,
        height,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    );
    // The engine's compute pipeline.
    let spirv = shaderc::Compiler::new()
        .and_then(|c| {
            c.compile_into_spirv(
                GBUFFER_COMP,
                shaderc::ShaderKind::Compute,
                "gbuffer.comp",
                "main",
                None,
            )
        })
        .map_err(|e| format!("engine shader: {e}"))?;
    let params = LightingParams {
        lights: vec![
            Light {
                position: [2.0, 3.0, 2.0, 1.0],
                attenuation: [1.0, 0.0, 0.01],
                ..Light::gl_default(0)
            },
            Light {
                position: [-1.0, 0.5, 1.0, 0.0],
                diffuse: [0.2, 0.3, 0.5, 1.0],
                specular: [0.2, 0.2, 0.2, 1.0],
                ..Light::gl_default(1)
            },
        ],
        light_model: LightModel {
            local_viewer: true,
            ..Default::default()
        },
        background: [0.05, 0.05, 0.08, 1.0],
        ..Default::default()
    };
    // deferlight's lighting pass over the engine's images (exact layout).
    let mut lighting = ShadePass::new(
        ctx,
        &Features::general()
            .with_device_class(DeviceClass::of(ctx))
            .with_float_controls(FloatControls::of(ctx)),
        &[],
    )
    .map_err(|e| e.to_string())?;
    let views: Vec<vk::ImageView> = gbuffer.iter().map(|i| i.view).collect();
    let extent = vk::Extent2D { width, height };
    let inputs = ShadeInputs {
        params: &params,
        epsilon: 0.0,
        extent,
        inv_projection: glam::Mat4::IDENTITY.to_cols_array(),
    };
    let planes = 8u64;
    let plane_bytes = width as u64 * height as u64 * 16;
    // SAFETY: valid device and create infos; the objects are destroyed below.
    // A closure, so that the lighting pass and the images are destroyed on
    // every path.
    let result = (|| unsafe {
        // The views are the engine's, of sampled (G-buffer) and storage
        // (output) images in the exact layout's formats; they are destroyed
        // below, after the frame completed and the pass was destroyed. No
        // frame was recorded with the pass yet when it is updated.
        lighting
            .bind_views(&views, None, output.view)
            .map_err(|e| e.to_string())?;
        lighting
            .update(ctx, 0, &inputs)
            .map_err(|e| e.to_string())?;
        let module = d
            .create_shader_module(
                &vk::ShaderModuleCreateInfo::default().code(spirv.as_binary()),
                None,
            )
            .map_err(|e| e.to_string())?;
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .descriptor_count(7)
            .stage_flags(vk::ShaderStageFlags::COMPUTE)];
        let set_layout = d
            .create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding),
                None,
            )
            .map_err(|e| e.to_string())?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: 32,
        }];
        let layouts = [set_layout];
        let layout = d
            .create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&layouts)
                    .push_constant_ranges(&push),
                None,
            )
            .map_err(|e| e.to_string())?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let pipeline = d
            .create_compute_pipelines(
                vk::PipelineCache::null(),
                &[vk::ComputePipelineCreateInfo::default()
                    .stage(stage)
                    .layout(layout)],
                None,
            )
            .map_err(|(_, e)| e.to_string())?[0];
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_IMAGE,
            descriptor_count: 7,
        }];
        let pool = d
            .create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(1)
                    .pool_sizes(&sizes),
                None,
            )
            .map_err(|e| e.to_string())?;
        let set = d
            .allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(pool)
                    .set_layouts(&layouts),
            )
            .map_err(|e| e.to_string())?[0];
        let infos: Vec<vk::DescriptorImageInfo> = gbuffer
            .iter()
            .map(|i| vk::DescriptorImageInfo {
                image_view: i.view,
                image_layout: vk::ImageLayout::GENERAL,
                sampler: vk::Sampler::null(),
            })
            .collect();
        d.update_descriptor_sets(
            &[vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                .image_info(&infos)],
            &[],
        );
        // A host-visible read-back buffer: the output, then the seven channels.
        let buffer = d
            .create_buffer(
                &vk::BufferCreateInfo::default()
                    .size(planes * plane_bytes)
                    .usage(vk::BufferUsageFlags::TRANSFER_DST),
                None,
            )
            .map_err(|e| e.to_string())?;
        let req = d.get_buffer_memory_requirements(buffer);
        let host = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
        let memory = d
            .allocate_memory(
                &vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(memory_type(engine, req.memory_type_bits, host)),
                None,
            )
            .map_err(|e| e.to_string())?;
        d.bind_buffer_memory(buffer, memory, 0)
            .map_err(|e| e.to_string())?;
        // The engine's command buffer.
        let cmd_pool = d
            .create_command_pool(
                &vk::CommandPoolCreateInfo::default().queue_family_index(engine.family),
                None,
            )
            .map_err(|e| e.to_string())?;
        let cmd = d
            .allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(cmd_pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            )
            .map_err(|e| e.to_string())?[0];
        d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            .map_err(|e| e.to_string())?;
        let barrier = |image: vk::Image,
                       old: vk::ImageLayout,
                       new: vk::ImageLayout,
                       src: (vk::PipelineStageFlags2, vk::AccessFlags2),
                       dst: (vk::PipelineStageFlags2, vk::AccessFlags2)| {
            vk::ImageMemoryBarrier2::default()
                .image(image)
                .old_layout(old)
                .new_layout(new)
                .src_stage_mask(src.0)
                .src_access_mask(src.1)
                .dst_stage_mask(dst.0)
                .dst_access_mask(dst.1)
                .subresource_range(color_range())
        };
        let compute = vk::PipelineStageFlags2::COMPUTE_SHADER;
        let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
        let mut to_general: Vec<_> = gbuffer
            .iter()
            .map(|i| {
                barrier(
                    i.image,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::GENERAL,
                    none,
                    (compute, vk::AccessFlags2::SHADER_STORAGE_WRITE),
                )
            })
            .collect();
        to_general.push(barrier(
            output.image,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::GENERAL,
            none,
            (compute, vk::AccessFlags2::SHADER_STORAGE_WRITE),
        ));
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_general),
        );
        // The engine's G-buffer pass.
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
        d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, layout, 0, &[set], &[]);
        let tan = (40f32.to_radians() / 2.0).tan();
        let camera: [f32; 8] = [
            0.0,
            0.0,
            -4.0,
            1.3,
            width as f32,
            height as f32,
            tan,
            width as f32 / height as f32,
        ];
        let bytes: Vec<u8> = camera.iter().flat_map(|f| f.to_le_bytes()).collect();
        d.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, &bytes);
        d.cmd_dispatch(cmd, width.div_ceil(8), height.div_ceil(8), 1);
        // The layouts deferlight's lighting pass documents.
        let to_sampled: Vec<_> = gbuffer
            .iter()
            .map(|i| {
                barrier(
                    i.image,
                    vk::ImageLayout::GENERAL,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    (compute, vk::AccessFlags2::SHADER_STORAGE_WRITE),
                    (compute, vk::AccessFlags2::SHADER_SAMPLED_READ),
                )
            })
            .collect();
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_sampled),
        );
        // deferlight records into the engine's command buffer.
        // (Inside the closure's unsafe block.) `cmd` is recording outside a
        // render pass; the barrier above put the G-buffer in
        // SHADER_READ_ONLY_OPTIMAL and the output in GENERAL; the engine
        // waits for the submission before destroying anything.
        lighting.record(ctx, cmd, 0, extent);
        let transfer = vk::PipelineStageFlags2::COPY;
        let mut to_src = vec![barrier(
            output.image,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            (compute, vk::AccessFlags2::SHADER_STORAGE_WRITE),
            (transfer, vk::AccessFlags2::TRANSFER_READ),
        )];
        to_src.extend(gbuffer.iter().map(|i| {
            barrier(
                i.image,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                (compute, vk::AccessFlags2::SHADER_SAMPLED_READ),
                (transfer, vk::AccessFlags2::TRANSFER_READ),
            )
        }));
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_src),
        );
        let images: Vec<vk::Image> = std::iter::once(output.image)
            .chain(gbuffer.iter().map(|i| i.image))
            .collect();
        for (k, image) in images.iter().enumerate() {
            let region = vk::BufferImageCopy {
                buffer_offset: k as u64 * plane_bytes,
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_extent: vk::Extent3D {
                    width,
                    height,
                    depth: 1,
                },
                ..Default::default()
            };
            d.cmd_copy_image_to_buffer(
                cmd,
                *image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &[region],
            );
        }
        let host_barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(transfer)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().memory_barriers(&host_barrier),
        );
        d.end_command_buffer(cmd).map_err(|e| e.to_string())?;
        // The engine submits and waits.
        let fence = d
            .create_fence(&vk::FenceCreateInfo::default(), None)
            .map_err(|e| e.to_string())?;
        let cmds = [cmd];
        d.queue_submit(
            engine.queue,
            &[vk::SubmitInfo::default().command_buffers(&cmds)],
            fence,
        )
        .map_err(|e| e.to_string())?;
        d.wait_for_fences(&[fence], true, u64::MAX)
            .map_err(|e| e.to_string())?;
        let mapped = d
            .map_memory(memory, 0, planes * plane_bytes, vk::MemoryMapFlags::empty())
            .map_err(|e| e.to_string())?;
        let floats = std::slice::from_raw_parts(
            mapped as *const [f32; 4],
            (planes * plane_bytes / 16) as usize,
        );
        let n = (width * height) as usize;
        let pixels = floats[..n].to_vec();
        let g = GBufferData {
            width,
            height,
            channels: ALL_CHANNELS.to_vec(),
            attachments: (1..8)
                .map(|k| floats[k * n..(k + 1) * n].to_vec())
                .collect(),
            table: None,
            stored: None,
        };
        d.unmap_memory(memory);
        let reference = compare::reference_image(&params, &g);
        let stats = compare::error_stats(&pixels, &reference, &g);
        // Teardown of the engine's objects.
        d.destroy_fence(fence, None);
        d.destroy_command_pool(cmd_pool, None);
        d.destroy_buffer(buffer, None);
        d.free_memory(memory, None);
        d.destroy_descriptor_pool(pool, None);
        d.destroy_pipeline(pipeline, None);
        d.destroy_pipeline_layout(layout, None);
        d.destroy_descriptor_set_layout(set_layout, None);
        d.destroy_shader_module(module, None);
        Ok(Report {
            covered: stats.covered,
            max_abs_error: if stats.non_finite > 0 {
                f64::INFINITY
            } else {
                stats.max_abs
            },
        })
    })();
    // SAFETY: the frame completed (or was never submitted).
    unsafe { lighting.destroy(ctx) };
    // SAFETY: the frame completed; nothing uses the images any more.
    unsafe {
        for i in gbuffer.iter().chain(std::iter::once(&output)) {
            d.destroy_image_view(i.view, None);
            d.destroy_image(i.image, None);
            d.free_memory(i.memory, None);
        }
    }
    result
}

#[test]
fn an_engines_own_gbuffer_is_lit_by_the_lighting_pass_validation_clean() {
    let messages = Mutex::new(Vec::new());
    let Some(engine) = crate::external_device::engine_or_skip(&messages) else {
        return;
    };
    let report = {
        // SAFETY: the engine's handles belong together; the engine outlives
        // the context, which is dropped in this block; one thread submits.
        let ctx = unsafe { Context::from_external(engine.external()) }.expect("context");
        frame(&engine, &ctx, 160, 120)
    };
    engine.destroy();
    let report = report.expect("the engine's frame");
    let messages = messages.into_inner().expect("log");
    eprintln!(
        "engine G-buffer: {} lit pixels, max abs {:.2e} vs float64, {} validation messages",
        report.covered,
        report.max_abs_error,
        messages.len()
    );
    assert!(messages.is_empty(), "validation:\n{}", messages.join("\n"));
    assert!(report.covered > 2000, "the sphere must cover the image");
    assert!(report.max_abs_error <= 1e-5, "{}", report.max_abs_error);
}
