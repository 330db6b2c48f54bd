//! Scene analysis: the set of lighting features a scene actually uses, the
//! G-buffer layout that follows from it, and the shader defines that let the
//! driver's compiler remove everything else.
//!
//! The general pipeline is the same shaders with every feature on and the
//! light count, light kinds and modes read from uniforms at run time.

use ash::vk;

use crate::error::{Error, Result};
use crate::lighting::{
    ColorControl, Culling, FogCoord, FogMode, Light, LightingParams, SpecularModel,
};
use crate::scene::{ColorMaterialMode, Scene};
use crate::shader_defs::{KIND_ATTENUATED, KIND_POSITIONAL, KIND_SPOT, MAX_GL_LIGHTS};

/// One G-buffer channel (an RGBA32F attachment).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Eye-space position; w: facing code (plus 4 × material index with a material table).
    Position,
    /// Eye-space normal; w: shininess (per-pixel materials only).
    Normal,
    /// Ambient color of the visible face.
    Ambient,
    /// Diffuse color of the visible face (its alpha is the output alpha).
    Diffuse,
    /// Specular color of the visible face.
    Specular,
    /// Emission of the visible face.
    Emission,
    /// Base color texel.
    Texel,
    /// Facing code (plus 4 × material index) when positions are rebuilt from
    /// depth (otherwise the position's w carries it).
    Code,
    /// Shininess, when neither the normal nor the material channels carry it.
    Shininess,
}

impl Channel {
    /// Name used in messages, debug names and G-buffer dumps.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Position => "position",
            Channel::Normal => "normal",
            Channel::Ambient => "ambient",
            Channel::Diffuse => "diffuse",
            Channel::Specular => "specular",
            Channel::Emission => "emission",
            Channel::Texel => "texel",
            Channel::Code => "code",
            Channel::Shininess => "shininess",
        }
    }

    fn define(self) -> &'static str {
        match self {
            Channel::Position => "GB_POSITION",
            Channel::Normal => "GB_NORMAL",
            Channel::Ambient => "GB_AMBIENT",
            Channel::Diffuse => "GB_DIFFUSE",
            Channel::Specular => "GB_SPECULAR",
            Channel::Emission => "GB_EMISSION",
            Channel::Texel => "GB_TEXEL",
            Channel::Code => "GB_CODE",
            Channel::Shininess => "GB_SHININESS",
        }
    }
}

pub use crate::variant::{MaterialFormat, NormalFormat, PositionFormat, ShaderMath, Variant};

/// What the lighting pass writes: the float32 color (for EXR, the float64
/// comparison and engines that read the image), or the 8 bits per channel a
/// PNG holds, rounded by the device when it stores the color (Vulkan's
/// float-to-unorm conversion: clamp to [0, 1], scale by 255, round to one of
/// the two nearest integers; lavapipe rounds to nearest, as [`super::output::to_u8`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum OutputPrecision {
    /// `R32G32B32A32_SFLOAT`: exactly what the lighting computed.
    #[default]
    Float32,
    /// `R8G8B8A8_UNORM`: what an 8-bit framebuffer holds (4 bytes per pixel
    /// stored and read back instead of 16).
    Unorm8,
}

impl OutputPrecision {
    /// The output image's format.
    pub fn format(self) -> vk::Format {
        match self {
            OutputPrecision::Float32 => vk::Format::R32G32B32A32_SFLOAT,
            OutputPrecision::Unorm8 => vk::Format::R8G8B8A8_UNORM,
        }
    }

    /// Bytes per pixel of the output image.
    pub fn bytes_per_pixel(self) -> u32 {
        match self {
            OutputPrecision::Float32 => 16,
            OutputPrecision::Unorm8 => 4,
        }
    }
}

/// How the lighting pass reads the G-buffer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GBufferRead {
    /// Sampled images (`texelFetch`), in `SHADER_READ_ONLY_OPTIMAL`: reads
    /// every format the encodings use.
    #[default]
    Sampled,
    /// Storage images (`imageLoad`), in `GENERAL`, created with `STORAGE`
    /// usage; only where every channel is RGBA32F (the exact layouts). On
    /// lavapipe a `texelFetch` fetches its mip level's strides lane by lane,
    /// so `imageLoad` is the cheaper read there
    /// (docs/experiments/throughput.md); a GPU may lose compression of
    /// attachments that are storage images, so it keeps `Sampled`.
    Storage,
}

/// The kind of device a lighting pass is compiled for: what differs is how
/// its code is shaped, never what it computes (the output is bit-identical
/// on one device, and each class stays inside the portable bounds).
///
/// On a CPU device (lavapipe) each GL-mode invocation shades two adjacent
/// pixels: llvmpipe runs an 8-lane row through the whole shader, and two
/// pixels give its scheduler independent work to overlap
/// (docs/experiments/throughput.md). On a GPU compiler the same choice keeps
/// every light's uniforms live across both pixels: ACO spills 31 to 115
/// SGPRs in the specialized passes of five to eight lights and loses waves;
/// one pixel per invocation spills none. Likewise the spot cone's two
/// tests: a CPU device makes both and selects one (llvmpipe runs both sides
/// of a branch, and loads uniforms lane by lane inside one); a GPU branches
/// on the light's cutoff, which the lanes evaluating that light share. And
/// the tiled pass's
/// light masks: a CPU device copies them into shared memory, a GPU reads
/// them from the tile buffer, which keeps 16 KiB of the 65,537-light
/// scene's shared memory free for more waves (docs/gpu-compilers.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DeviceClass {
    /// A CPU implementation of Vulkan (`VK_PHYSICAL_DEVICE_TYPE_CPU`).
    Cpu,
    /// Any other device: a GPU, or a GPU compiler's compile-only device.
    #[default]
    Gpu,
}

impl DeviceClass {
    /// The class of `ctx`'s device.
    pub fn of(ctx: &crate::vk::Context) -> Self {
        match ctx.properties.device_type == vk::PhysicalDeviceType::CPU {
            true => DeviceClass::Cpu,
            false => DeviceClass::Gpu,
        }
    }

    /// Pixels each invocation of the GL-mode lighting pass shades, side by
    /// side in x (its workgroup covers `SHADE_GROUP_X` times this by
    /// `SHADE_GROUP_Y` pixels); the many-light passes shade one.
    pub fn pixels_per_invocation(self) -> u32 {
        match self {
            DeviceClass::Cpu => 2,
            DeviceClass::Gpu => 1,
        }
    }

    /// Its name in `--explain` and the statistics.
    pub fn name(self) -> &'static str {
        match self {
            DeviceClass::Cpu => "CPU device",
            DeviceClass::Gpu => "GPU",
        }
    }
}

/// The shader float controls the lighting pass declares (Vulkan 1.2 core,
/// SPIR-V 1.4 execution modes, for float32): what lets the precision model
/// (`deferlight_verify::precision`) assume tighter rules. A declaration the
/// device does not support is refused when the pass is built
/// ([`FloatControls::supported_by`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FloatControls {
    /// `RoundingModeRTE`: `+`, `-`, `*` and conversions round to nearest,
    /// ties to even, instead of to either neighbour.
    pub rounding_rte: bool,
    /// `SignedZeroInfNanPreserve`: infinities, NaNs and signed zeros are
    /// kept, so a product beyond float32's range is an infinity that the
    /// shader's clamps saturate, not a value the device may assume never
    /// arises.
    pub inf_nan_preserve: bool,
}

impl FloatControls {
    /// Neither mode: what any Vulkan device accepts.
    pub const NONE: FloatControls = FloatControls {
        rounding_rte: false,
        inf_nan_preserve: false,
    };

    /// Both modes.
    pub const ALL: FloatControls = FloatControls {
        rounding_rte: true,
        inf_nan_preserve: true,
    };

    /// Every mode `ctx`'s device supports for float32
    /// (`shaderRoundingModeRTEFloat32`, `shaderSignedZeroInfNanPreserveFloat32`).
    pub fn of(ctx: &crate::vk::Context) -> Self {
        let mut controls = vk::PhysicalDeviceFloatControlsProperties::default();
        let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut controls);
        // SAFETY: the physical device belongs to the context's instance.
        unsafe {
            ctx.instance
                .get_physical_device_properties2(ctx.physical_device, &mut props)
        };
        FloatControls {
            rounding_rte: controls.shader_rounding_mode_rte_float32 == vk::TRUE,
            inf_nan_preserve: controls.shader_signed_zero_inf_nan_preserve_float32 == vk::TRUE,
        }
    }

    /// Whether a device with `device`'s modes accepts these.
    pub fn supported_by(self, device: FloatControls) -> bool {
        (!self.rounding_rte || device.rounding_rte)
            && (!self.inf_nan_preserve || device.inf_nan_preserve)
    }

    /// Its name in `--explain`.
    pub fn name(self) -> &'static str {
        match (self.rounding_rte, self.inf_nan_preserve) {
            (true, true) => "RoundingModeRTE and SignedZeroInfNanPreserve",
            (true, false) => "RoundingModeRTE",
            (false, true) => "SignedZeroInfNanPreserve",
            (false, false) => "none",
        }
    }
}

/// A measurement floor (feature `bench-floors`): the same passes over the same grid and geometry with
/// the work taken out, for benchmarks that put each pass beside what it
/// cannot go below. A renderer built with a floor renders no image.
#[cfg(feature = "bench-floors")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Floor {
    /// The lighting dispatch with an empty body (bounds test and return),
    /// after the real G-buffer pass.
    Empty,
    /// The lighting dispatch storing only the background color at every
    /// pixel, after the real G-buffer pass.
    Store,
    /// The lighting dispatch reading what every covered pixel needs before
    /// any material or light (its facing code, position and normal) and
    /// storing a color made from them, or the background, after the real
    /// G-buffer pass: the lighting pass's floor on a device whose G-buffer
    /// fetches are its main cost.
    Fetch,
    /// The G-buffer pass drawing depth only (no fragment shader, no color
    /// attachment; the G-buffer images stay undefined), and no lighting
    /// dispatch. (After a depth-only pass lavapipe runs the next dispatch
    /// before its start timestamp, so the dispatch floors keep the real
    /// G-buffer pass and this floor has no dispatch: docs/results/bench.md.)
    Depth,
}

#[cfg(feature = "bench-floors")]
impl Floor {
    /// The `SHADE_FLOOR` codes of `glsl/floor.comp`, which get them by these
    /// names.
    const CODES: [(&'static str, u32); 3] = [
        ("SHADE_FLOOR_EMPTY", 1),
        ("SHADE_FLOOR_STORE", 2),
        ("SHADE_FLOOR_FETCH", 3),
    ];

    /// The `SHADE_FLOOR` code of `floor` (0: no dispatch floor).
    fn code(floor: Option<Floor>) -> u32 {
        let [empty, store, fetch] = Floor::CODES.map(|(_, code)| code);
        match floor {
            None => 0,
            Some(Floor::Empty | Floor::Depth) => empty,
            Some(Floor::Store) => store,
            Some(Floor::Fetch) => fetch,
        }
    }
}

/// Every channel, in attachment order: the exact, general layout.
pub const ALL_CHANNELS: [Channel; 7] = [
    Channel::Position,
    Channel::Normal,
    Channel::Ambient,
    Channel::Diffuse,
    Channel::Specular,
    Channel::Emission,
    Channel::Texel,
];

/// What the lighting code compiles in: the shader permutation.
/// [`Permutation::general`] has every feature, decided at run time from
/// uniforms; [`Permutation::of`] only what a scene uses, compiled in.
/// Read through its accessors; built only by those two (and
/// [`Permutation::with_many`]), so it always describes a scene or the
/// general pipeline.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Permutation {
    pub(crate) specialized: bool,
    pub(crate) light_kinds: Vec<u32>,
    pub(crate) local_viewer: bool,
    pub(crate) two_side: bool,
    pub(crate) separate_specular: bool,
    pub(crate) fog: Option<(FogMode, FogCoord)>,
    pub(crate) ambient: bool,
    pub(crate) specular: bool,
    pub(crate) emission: bool,
    pub(crate) texture: bool,
    /// Materials are uniform per mesh, so a material table can hold them.
    pub(crate) uniform_materials: bool,
    pub(crate) two_side_requested: bool,
    pub(crate) material_ambient: bool,
    pub(crate) material_specular: bool,
    pub(crate) att_clamp: bool,
    pub(crate) flaps: bool,
    pub(crate) coneless: bool,
    pub(crate) specular_model: SpecularModel,
    pub(crate) many: Option<Culling>,
    pub(crate) many_capacity: u32,
}

impl Permutation {
    /// Everything on, decided at run time: the all-features pipeline.
    pub fn general() -> Self {
        Permutation {
            specialized: false,
            light_kinds: Vec::new(),
            local_viewer: true,
            two_side: true,
            separate_specular: true,
            fog: None,
            ambient: true,
            specular: true,
            emission: true,
            texture: true,
            uniform_materials: false,
            two_side_requested: true,
            material_ambient: true,
            material_specular: true,
            att_clamp: true,
            flaps: true,
            coneless: true,
            specular_model: SpecularModel::Blinn,
            many: None,
            many_capacity: 0,
        }
    }

    /// What `scene` uses.
    pub fn of(scene: &Scene) -> Self {
        let l = &scene.lighting;
        let faces = || scene.materials.iter().flat_map(|m| [&m.front, &m.back]);
        let used_mesh = |mesh: &crate::scene::Mesh| !mesh.indices.is_empty();
        let cm = scene.color_material.filter(|_| {
            scene
                .meshes
                .iter()
                .any(|m| used_mesh(m) && m.colors.is_some())
        });
        let cm_sets = |modes: &[ColorMaterialMode]| cm.is_some_and(|c| modes.contains(&c.mode));
        // Single-sided materials cull back faces, whatever the transforms.
        let back_faces = scene.materials.iter().any(|m| m.double_sided);
        let ambient_in = ambient_in(l);
        let ambient_cm = cm_sets(&[
            ColorMaterialMode::Ambient,
            ColorMaterialMode::AmbientAndDiffuse,
        ]);
        let specular_cm = cm_sets(&[ColorMaterialMode::Specular]);
        let material_ambient = ambient_cm || faces().any(|m| rgb_nonzero(&m.ambient));
        let material_specular = specular_cm || faces().any(|m| rgb_nonzero(&m.specular));
        Permutation {
            specialized: true,
            light_kinds: l.lights.iter().map(light_kind).collect(),
            local_viewer: l.light_model.local_viewer,
            two_side: l.light_model.two_side && back_faces,
            separate_specular: l.light_model.color_control == ColorControl::SeparateSpecular,
            fog: l.fog.map(|f| (f.mode, f.coord)),
            ambient: ambient_in && material_ambient,
            specular: light_specular(l) && material_specular,
            emission: cm_sets(&[ColorMaterialMode::Emission])
                || faces().any(|m| rgb_nonzero(&m.emission)),
            texture: scene.meshes.iter().any(|m| {
                used_mesh(m)
                    && m.texcoords.is_some()
                    && scene
                        .materials
                        .get(m.material)
                        .is_some_and(|x| x.base_color_texture.is_some())
            }),
            uniform_materials: cm.is_none(),
            two_side_requested: l.light_model.two_side,
            material_ambient,
            material_specular,
            att_clamp: l.lights.iter().any(|x| x.attenuation_clamp),
            flaps: l
                .lights
                .iter()
                .any(|x| x.warn.is_some_and(|w| w.has_flaps())),
            coneless: l
                .lights
                .iter()
                .any(|x| x.warn.is_some_and(|w| w.cone_deg.is_none())),
            specular_model: l.light_model.specular_model,
            many: None,
            many_capacity: 0,
        }
    }

    /// This permutation in many-light mode with `culling`, for `lights`
    /// lights (room is made for up to the next power of two, at least 256,
    /// so that [`crate::renderer::Renderer::set_lighting`] can add some).
    pub fn with_many(mut self, culling: Culling, lights: usize) -> Self {
        self.many = Some(culling);
        self.many_capacity = (lights.max(256) as u32)
            .next_power_of_two()
            .min(crate::shader_defs::MAX_MANY_LIGHTS);
        self
    }

    /// False for the general pipeline: light count, kinds and modes come
    /// from uniforms at run time instead of being compiled in.
    pub fn specialized(&self) -> bool {
        self.specialized
    }

    /// Per light: positional, spot and attenuated bits
    /// ([`crate::shader_defs::KIND_POSITIONAL`] and the others; specialized
    /// only).
    pub fn light_kinds(&self) -> &[u32] {
        &self.light_kinds
    }

    /// GL_LIGHT_MODEL_LOCAL_VIEWER.
    pub fn local_viewer(&self) -> bool {
        self.local_viewer
    }

    /// Two-sided lighting with back faces that can show.
    pub fn two_side(&self) -> bool {
        self.two_side
    }

    /// GL_SEPARATE_SPECULAR_COLOR.
    pub fn separate_specular(&self) -> bool {
        self.separate_specular
    }

    /// Fog mode and coordinate, if any.
    pub fn fog(&self) -> Option<(FogMode, FogCoord)> {
        self.fog
    }

    /// Some ambient term can be nonzero.
    pub fn ambient(&self) -> bool {
        self.ambient
    }

    /// Some specular term can be nonzero.
    pub fn specular(&self) -> bool {
        self.specular
    }

    /// Some emission is nonzero.
    pub fn emission(&self) -> bool {
        self.emission
    }

    /// Some mesh is textured.
    pub fn texture(&self) -> bool {
        self.texture
    }

    /// Some light has the lecture notes' clamped attenuation.
    pub fn att_clamp(&self) -> bool {
        self.att_clamp
    }

    /// Some Warn light has flaps.
    pub fn flaps(&self) -> bool {
        self.flaps
    }

    /// Some Warn light has no cone.
    pub fn coneless(&self) -> bool {
        self.coneless
    }

    /// The specular model (specialized: compiled in; general: a uniform).
    pub fn specular_model(&self) -> SpecularModel {
        self.specular_model
    }

    /// Many-light mode and its culling (`None`: GL mode, at most 8 lights).
    pub fn many(&self) -> Option<Culling> {
        self.many
    }

    /// Many-light mode: the most lights the compiled pass holds (the tiled
    /// pass sizes its shared-memory mask by it).
    pub fn many_capacity(&self) -> u32 {
        self.many_capacity
    }

    /// Whether this (specialized) permutation can render `lighting`, e.g.
    /// after [`crate::renderer::Renderer::set_lighting`] changed the lights.
    pub fn supports(&self, lighting: &LightingParams) -> bool {
        let kinds: Vec<u32> = lighting.lights.iter().map(light_kind).collect();
        let kinds_ok = match self.many {
            None => kinds == self.light_kinds,
            Some(_) if lighting.lights.len() > self.many_capacity as usize => return false,
            Some(_) => {
                // Kinds compiled as "every light" or "no light" must stay so.
                let (any, all) = kinds_any_all(&kinds);
                let (c_any, c_all) = kinds_any_all(&self.light_kinds);
                any & !c_any == 0 && c_all & !all == 0
            }
        };
        if !self.specialized {
            return self.many.is_some() || lighting.lights.len() <= MAX_GL_LIGHTS as usize;
        }
        let lm = &lighting.light_model;
        // A term compiled out must stay zero: no new ambient or specular light
        // where materials have those colors.
        let ambient_ok = self.ambient || !self.material_ambient || !ambient_in(lighting);
        let specular_ok = self.specular || !self.material_specular || !light_specular(lighting);
        // The notes' extensions: what a light uses must be compiled in.
        let extensions_ok = lighting.lights.iter().all(|x| {
            (!x.attenuation_clamp || self.att_clamp)
                && x.warn.is_none_or(|w| {
                    (!w.has_flaps() || self.flaps) && (w.cone_deg.is_some() || self.coneless)
                })
        }) && lm.specular_model == self.specular_model;
        kinds_ok
            && extensions_ok
            && lm.local_viewer == self.local_viewer
            && lm.two_side == self.two_side_requested
            && (lm.color_control == ColorControl::SeparateSpecular) == self.separate_specular
            && lighting.fog.map(|f| (f.mode, f.coord)) == self.fog
            && ambient_ok
            && specular_ok
    }

    /// The channels' presence this permutation decides (the terms that
    /// need a channel of their own).
    fn terms(&self) -> LayoutTerms {
        LayoutTerms {
            ambient: self.ambient,
            specular: self.specular,
            emission: self.emission,
            texture: self.texture,
        }
    }

    /// The defines of the lighting code (everything but the layout and the
    /// output), in the order [`Features::defines`] hands them to shaderc.
    fn defines(&self, set: &mut impl FnMut(&str, String)) {
        if self.many.is_some() {
            let (words, summary) = super::pack::tile_words(self.many_capacity);
            set("MANY_MASK_WORDS", format!("{words}u"));
            set("MANY_SUMMARY_WORDS", format!("{summary}u"));
            // A second lighting pipeline for tiles with longer lists.
            let quad = self.many_capacity > crate::shader_defs::TILE_QUAD_THRESHOLD;
            set("MANY_QUAD", (quad as u32).to_string());
            let slices = super::pack::tile_slices(self.many_capacity);
            set("MANY_SLICES", format!("{slices}u"));
        }
        if self.specialized && self.many.is_some() {
            let (any, all) = kinds_any_all(&self.light_kinds);
            set("SPEC_KINDS_ANY", format!("{any}u"));
            set("SPEC_KINDS_ALL", format!("{all}u"));
        }
        if self.specialized {
            self.specialized_defines(set);
        }
    }

    /// The compiled-in light setup of a specialized permutation.
    fn specialized_defines(&self, set: &mut impl FnMut(&str, String)) {
        set("SPECIALIZED", "1".into());
        set("SPEC_LIGHT_COUNT", self.light_kinds.len().to_string());
        let kinds = |bit: u32| {
            self.light_kinds
                .iter()
                .take(MAX_GL_LIGHTS as usize)
                .enumerate()
                .fold(0u32, |m, (i, k)| m | (((k & bit) != 0) as u32) << i)
        };
        set(
            "SPEC_POSITIONAL_MASK",
            format!("{}u", kinds(KIND_POSITIONAL)),
        );
        set("SPEC_SPOT_MASK", format!("{}u", kinds(KIND_SPOT)));
        set(
            "SPEC_ATTENUATED_MASK",
            format!("{}u", kinds(KIND_ATTENUATED)),
        );
        set("SPEC_LOCAL_VIEWER", (self.local_viewer as u32).to_string());
        set("SPEC_TWO_SIDE", (self.two_side as u32).to_string());
        set(
            "SPEC_SEPARATE_SPECULAR",
            (self.separate_specular as u32).to_string(),
        );
        let fog = super::pack::fog_mode_code(self.fog.map(|f| f.0));
        set("SPEC_FOG_MODE", format!("{fog}u"));
        let coord = super::pack::fog_coord_code(self.fog.map(|f| f.1));
        set("SPEC_FOG_COORD", coord.to_string());
        set("SPEC_ATT_CLAMP", (self.att_clamp as u32).to_string());
        set("SPEC_FLAPS", (self.flaps as u32).to_string());
        set("SPEC_CONELESS", (self.coneless as u32).to_string());
        set(
            "SPEC_PHONG",
            ((self.specular_model == SpecularModel::Phong) as u32).to_string(),
        );
        set("SPEC_AMBIENT", (self.ambient as u32).to_string());
        set("SPEC_SPECULAR", (self.specular as u32).to_string());
        set("SPEC_EMISSION", (self.emission as u32).to_string());
    }
}

/// The terms of a permutation that decide which G-buffer channels exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct LayoutTerms {
    pub(crate) ambient: bool,
    pub(crate) specular: bool,
    pub(crate) emission: bool,
    pub(crate) texture: bool,
}

/// The G-buffer a permutation writes: its encodings and shader math
/// ([`Variant`]), whether materials come from a table, its channels and
/// their formats, and how the lighting pass reads them. Built only by
/// [`GBufferLayout::new`], which refuses what cannot work.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GBufferLayout {
    pub(crate) variant: Variant,
    pub(crate) material_table: bool,
    pub(crate) terms: LayoutTerms,
    pub(crate) read: GBufferRead,
}

impl GBufferLayout {
    /// The layout of `permutation` with the encodings and math of
    /// `variant`, for a scene of `materials` materials, read as `read`.
    ///
    /// A material table is only possible where materials are uniform per
    /// mesh (then `Auto` chooses it); an explicit per-pixel format turns it
    /// off. A float16 position carries the table's material index in its
    /// w, exact for up to 512 materials. A storage read needs every channel
    /// in RGBA32F. Each refusal is an [`Error::Unsupported`] that says why.
    pub fn new(
        permutation: &Permutation,
        variant: Variant,
        materials: usize,
        read: GBufferRead,
    ) -> Result<Self> {
        let material_table =
            match variant.material {
                MaterialFormat::Auto => permutation.uniform_materials,
                MaterialFormat::F32 | MaterialFormat::Unorm8 => false,
                MaterialFormat::Table if permutation.uniform_materials => true,
                MaterialFormat::Table => return Err(Error::Unsupported(
                    "material=table needs materials that are uniform per mesh (no vertex colors \
                     under color material) and a specialized pipeline"
                        .into(),
                )),
            };
        if material_table && variant.position == PositionFormat::F16 && materials > 512 {
            return Err(Error::Unsupported(format!(
                "position=f16 with a material table holds at most 512 materials; the scene has {materials}"
            )));
        }
        let layout = GBufferLayout {
            variant,
            material_table,
            terms: permutation.terms(),
            read,
        };
        if read == GBufferRead::Storage && !layout.storage_read_possible() {
            return Err(Error::Unsupported(
                "G-buffer read as storage images: only layouts whose channels are all RGBA32F \
                 (the exact encodings) allow it"
                    .into(),
            ));
        }
        Ok(layout)
    }

    /// The encodings and shader math.
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// Materials are uniform per mesh: the G-buffer stores a material index
    /// and the lighting pass reads the coefficients from a table.
    pub fn material_table(&self) -> bool {
        self.material_table
    }

    /// How the lighting pass reads the G-buffer.
    pub fn read(&self) -> GBufferRead {
        self.read
    }

    /// Whether the G-buffer can be read as storage images: every channel is
    /// RGBA32F (one format for the binding's image array).
    pub fn storage_read_possible(&self) -> bool {
        self.exact_storage()
    }

    /// True when every channel is stored exactly (RGBA32F), so that a
    /// read-back G-buffer is its surface points as they are (else it comes
    /// back with its `GBufferData::stored` encodings to decode).
    pub fn exact_storage(&self) -> bool {
        self.channels()
            .iter()
            .all(|c| self.format(*c) == vk::Format::R32G32B32A32_SFLOAT)
    }

    /// Whether shininess needs its own channel: per-pixel materials whose
    /// normal channel has no room (octahedral) or whose colors are 8-bit.
    fn separate_shininess(&self) -> bool {
        !self.material_table
            && self.terms.specular
            && (matches!(
                self.variant.normal,
                NormalFormat::Oct16 | NormalFormat::Oct8
            ) || self.variant.material == MaterialFormat::Unorm8)
    }

    /// The Vulkan format of a channel.
    pub fn format(&self, c: Channel) -> vk::Format {
        let v = self.variant;
        let color = if v.material == MaterialFormat::Unorm8 {
            vk::Format::R8G8B8A8_UNORM
        } else {
            vk::Format::R32G32B32A32_SFLOAT
        };
        match c {
            Channel::Position if v.position == PositionFormat::F16 => {
                vk::Format::R16G16B16A16_SFLOAT
            }
            Channel::Position => vk::Format::R32G32B32A32_SFLOAT,
            Channel::Code => vk::Format::R32_SFLOAT,
            Channel::Normal => match v.normal {
                NormalFormat::F32 => vk::Format::R32G32B32A32_SFLOAT,
                NormalFormat::F16 => vk::Format::R16G16B16A16_SFLOAT,
                NormalFormat::Oct16 => vk::Format::R16G16_UNORM,
                NormalFormat::Oct8 => vk::Format::R8G8_UNORM,
            },
            Channel::Shininess => vk::Format::R16_SFLOAT,
            Channel::Ambient
            | Channel::Diffuse
            | Channel::Specular
            | Channel::Emission
            | Channel::Texel => color,
        }
    }

    /// The channels written and read, in attachment order.
    pub fn channels(&self) -> Vec<Channel> {
        let mut c = match self.variant.position {
            PositionFormat::F32 => vec![Channel::Position],
            // The code (facing + 4 × material index) fits float16's w exactly
            // up to 2048 (`new` checks the table size).
            PositionFormat::F16 => vec![Channel::Position],
            PositionFormat::Depth => vec![Channel::Code],
        };
        c.push(Channel::Normal);
        if !self.material_table {
            if self.terms.ambient {
                c.push(Channel::Ambient);
            }
            c.push(Channel::Diffuse);
            if self.terms.specular {
                c.push(Channel::Specular);
            }
            if self.terms.emission {
                c.push(Channel::Emission);
            }
        }
        if self.separate_shininess() {
            c.push(Channel::Shininess);
        }
        if self.terms.texture {
            c.push(Channel::Texel);
        }
        c
    }

    /// Bytes per pixel of the color attachments.
    pub fn bytes_per_pixel(&self) -> u32 {
        self.channels()
            .iter()
            .map(|c| format_bytes(self.format(*c)))
            .sum()
    }
}

/// What the lighting pass writes: the output image's precision and whether
/// it encodes colours to sRGB (the linear workflow's 8-bit output,
/// [`crate::scene::ColorSpace`]). Built by [`OutputDesc::new`] from what the
/// caller chooses, so the encoding always follows from the two.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct OutputDesc {
    pub(crate) precision: OutputPrecision,
    pub(crate) srgb: bool,
}

impl OutputDesc {
    /// An output of `precision` for a scene in `color_space`: an 8-bit
    /// output of the linear workflow is encoded to sRGB.
    pub fn new(precision: OutputPrecision, color_space: crate::scene::ColorSpace) -> Self {
        OutputDesc {
            precision,
            srgb: color_space == crate::scene::ColorSpace::Linear
                && precision == OutputPrecision::Unorm8,
        }
    }

    /// The output image's precision.
    pub fn precision(&self) -> OutputPrecision {
        self.precision
    }

    /// The lighting pass encodes each colour to sRGB before it stores it.
    pub fn srgb(&self) -> bool {
        self.srgb
    }
}

/// Everything a renderer's pipelines are built from: the shader
/// permutation, the G-buffer layout made for it and the output, plus (with
/// feature `bench-floors`) a measurement floor. Built by [`Features::new`],
/// which checks that the layout belongs to the permutation; nothing changes
/// after. [`Features::general`] and [`Features::of`] are the common cases.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    pub(crate) permutation: Permutation,
    pub(crate) layout: GBufferLayout,
    pub(crate) output: OutputDesc,
    /// The device class the lighting pass is shaped for.
    pub(crate) device_class: DeviceClass,
    /// The float controls the lighting pass declares.
    pub(crate) float_controls: FloatControls,
    /// A measurement floor instead of the real passes (benchmarks only).
    #[cfg(feature = "bench-floors")]
    pub(crate) floor: Option<Floor>,
}

impl Features {
    /// The pipelines of `permutation` with `layout` (which must be made for
    /// it: [`GBufferLayout::new`] of the same permutation, else an
    /// [`Error::InvalidArgument`]) writing `output`, shaped for a GPU
    /// ([`Features::with_device_class`] changes that).
    pub fn new(
        permutation: Permutation,
        layout: GBufferLayout,
        output: OutputDesc,
    ) -> Result<Self> {
        if layout.terms != permutation.terms()
            || (layout.material_table && !permutation.uniform_materials)
        {
            return Err(Error::invalid(
                "layout",
                "made for another permutation (GBufferLayout::new of this one)",
            ));
        }
        Ok(Features {
            permutation,
            layout,
            output,
            device_class: DeviceClass::Gpu,
            float_controls: FloatControls::NONE,
            #[cfg(feature = "bench-floors")]
            floor: None,
        })
    }

    /// These features with the lighting pass shaped for `class`
    /// ([`DeviceClass::of`] the context's device is the renderer's choice).
    pub fn with_device_class(mut self, class: DeviceClass) -> Self {
        self.device_class = class;
        self
    }

    /// The device class the lighting pass is shaped for.
    pub fn device_class(&self) -> DeviceClass {
        self.device_class
    }

    /// These features with the lighting pass declaring `controls`
    /// ([`FloatControls::of`] the context's device is the renderer's choice;
    /// [`Features::new`] declares none).
    pub fn with_float_controls(mut self, controls: FloatControls) -> Self {
        self.float_controls = controls;
        self
    }

    /// The float controls the lighting pass declares.
    pub fn float_controls(&self) -> FloatControls {
        self.float_controls
    }

    /// These features measuring `floor` instead of the real passes.
    #[cfg(feature = "bench-floors")]
    pub fn with_floor(mut self, floor: Option<Floor>) -> Self {
        self.floor = floor;
        self
    }

    /// Everything on, decided at run time, in the exact layout read as
    /// sampled images, with a float32 output, shaped for a GPU.
    pub fn general() -> Self {
        Features::of_permutation(Permutation::general(), 0)
    }

    /// What `scene` uses, in the default layout read as sampled images, with
    /// a float32 output, shaped for a GPU.
    pub fn of(scene: &Scene) -> Self {
        Features::of_permutation(Permutation::of(scene), scene.materials.len())
    }

    fn of_permutation(permutation: Permutation, materials: usize) -> Self {
        let layout = GBufferLayout::new(
            &permutation,
            Variant::default(),
            materials,
            GBufferRead::Sampled,
        )
        .expect("the default variant fits every permutation, read as sampled images");
        Features {
            permutation,
            layout,
            output: OutputDesc::default(),
            device_class: DeviceClass::Gpu,
            float_controls: FloatControls::NONE,
            #[cfg(feature = "bench-floors")]
            floor: None,
        }
    }

    /// The features of a renderer of `scene` built as `config` says, in one
    /// step and checked once: the pipeline kind's permutation (everything,
    /// or what the scene uses, in many-light mode where the scene is), the
    /// G-buffer encodings and shader math (`config.variant`, else the
    /// scene's; a refusal names the scene's `gbuffer`), the read path of the
    /// G-buffer (storage images where `device`, the class of the device the
    /// renderer runs on, is a CPU device and the layout allows them, unless
    /// `config` says), the output, the shape of the lighting pass
    /// (`config.device_class`, else `device`) and its float controls
    /// (`config.float_controls`, else every mode of `controls`, the device's:
    /// asking for one the device lacks is an [`Error::Unsupported`]).
    pub(crate) fn for_renderer(
        scene: &Scene,
        config: &super::RendererConfig,
        device: DeviceClass,
        controls: FloatControls,
    ) -> Result<Features> {
        let permutation = match config.pipeline {
            super::PipelineKind::General => Permutation::general(),
            super::PipelineKind::Specialized => Permutation::of(scene),
        };
        let permutation = match scene.many_lights {
            Some(m) => permutation.with_many(m.culling, scene.lighting.lights.len()),
            None => permutation,
        };
        let variant = config.variant.unwrap_or(scene.variant);
        let materials = scene.materials.len();
        let layout = |read| GBufferLayout::new(&permutation, variant, materials, read);
        let sampled = layout(GBufferRead::Sampled)
            .map_err(|e| Error::scene(&scene.source, "gbuffer", e.to_string()))?;
        let layout = match config.gbuffer_read {
            Some(GBufferRead::Sampled) => sampled,
            Some(GBufferRead::Storage) => layout(GBufferRead::Storage)?,
            None if device == DeviceClass::Cpu && sampled.storage_read_possible() => {
                layout(GBufferRead::Storage)?
            }
            None => sampled,
        };
        let output = OutputDesc::new(config.output, scene.color_space);
        let class = config.device_class.unwrap_or(device);
        let wanted = config.float_controls.unwrap_or(controls);
        if !wanted.supported_by(controls) {
            return Err(Error::Unsupported(format!(
                "the device does not support the float controls {} (it has: {})",
                wanted.name(),
                controls.name()
            )));
        }
        let features = Features::new(permutation, layout, output)?
            .with_device_class(class)
            .with_float_controls(wanted);
        #[cfg(feature = "bench-floors")]
        let features = features.with_floor(config.floor);
        Ok(features)
    }

    /// The shader permutation.
    pub fn permutation(&self) -> &Permutation {
        &self.permutation
    }

    /// The G-buffer layout.
    pub fn layout(&self) -> &GBufferLayout {
        &self.layout
    }

    /// The output.
    pub fn output(&self) -> OutputDesc {
        self.output
    }

    /// The measurement floor, if any.
    #[cfg(feature = "bench-floors")]
    pub fn floor(&self) -> Option<Floor> {
        self.floor
    }

    /// Whether the G-buffer pass draws depth only (the depth floor).
    pub(crate) fn depth_only(&self) -> bool {
        #[cfg(feature = "bench-floors")]
        return self.floor == Some(Floor::Depth);
        #[cfg(not(feature = "bench-floors"))]
        false
    }

    /// The lighting pass's shader: `shade.comp`, or the floors'
    /// `floor.comp`.
    pub(crate) fn lighting_shader(&self) -> &'static str {
        #[cfg(feature = "bench-floors")]
        if self.floor.is_some() {
            return "floor.comp";
        }
        "shade.comp"
    }

    /// The G-buffer channels, in attachment order ([`GBufferLayout::channels`]).
    pub fn channels(&self) -> Vec<Channel> {
        self.layout.channels()
    }

    /// The Vulkan format of a channel ([`GBufferLayout::format`]).
    pub fn format(&self, c: Channel) -> vk::Format {
        self.layout.format(c)
    }

    /// Bytes per pixel of the G-buffer's color attachments.
    pub fn gbuffer_bytes_per_pixel(&self) -> u32 {
        self.layout.bytes_per_pixel()
    }

    /// Every channel is float32 ([`GBufferLayout::exact_storage`]).
    pub fn exact_storage(&self) -> bool {
        self.layout.exact_storage()
    }

    /// Whether this lighting can be rendered without rebuilding
    /// ([`Permutation::supports`]).
    pub fn supports(&self, lighting: &LightingParams) -> bool {
        self.permutation.supports(lighting)
    }

    /// The macros handed to shaderc for both passes.
    pub fn defines(&self) -> Vec<(String, String)> {
        let mut d: Vec<(String, String)> = Vec::new();
        let mut set = |k: &str, v: String| d.push((k.to_string(), v));
        let layout = &self.layout;
        let channels = layout.channels();
        set("GBUFFER_CHANNELS", channels.len().to_string());
        for (i, c) in channels.iter().enumerate() {
            set(c.define(), i.to_string());
        }
        set("MATERIAL_TABLE", (layout.material_table as u32).to_string());
        let v = layout.variant;
        set("POS_FMT", (v.position as u32).to_string());
        set("NRM_FMT", (v.normal as u32).to_string());
        set(
            "MAT_UNORM8",
            ((v.material == MaterialFormat::Unorm8) as u32).to_string(),
        );
        set(
            "SEPARATE_SHININESS",
            (layout.separate_shininess() as u32).to_string(),
        );
        set("MATH_MODE", (v.math as u32).to_string());
        set("F_TEXTURE", (layout.terms.texture as u32).to_string());
        let mode = super::pack::light_mode_code(self.permutation.many);
        set("MANY_LIGHTS", mode.to_string());
        set(
            "OUTPUT_UNORM8",
            ((self.output.precision == OutputPrecision::Unorm8) as u32).to_string(),
        );
        set("OUTPUT_SRGB", (self.output.srgb as u32).to_string());
        set(
            "SHADE_PIXELS_X",
            self.device_class.pixels_per_invocation().to_string(),
        );
        set(
            "DEVICE_CLASS_GPU",
            ((self.device_class == DeviceClass::Gpu) as u32).to_string(),
        );
        set(
            "FLOAT_CONTROLS_RTE",
            (self.float_controls.rounding_rte as u32).to_string(),
        );
        set(
            "FLOAT_CONTROLS_PRESERVE",
            (self.float_controls.inf_nan_preserve as u32).to_string(),
        );
        #[cfg(feature = "bench-floors")]
        if self.floor.is_some() {
            set("SHADE_FLOOR", Floor::code(self.floor).to_string());
            for (name, code) in Floor::CODES {
                set(name, code.to_string());
            }
        }
        set(
            "GBUFFER_STORAGE",
            ((layout.read == GBufferRead::Storage) as u32).to_string(),
        );
        self.permutation.defines(&mut set);
        d
    }
}

fn format_bytes(f: vk::Format) -> u32 {
    match f {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R8G8B8A8_UNORM | vk::Format::R16G16_UNORM | vk::Format::R32_SFLOAT => 4,
        vk::Format::R8G8_UNORM | vk::Format::R16_SFLOAT => 2,
        _ => 16,
    }
}

fn rgb_nonzero(c: &[f32; 4]) -> bool {
    c[..3].iter().any(|v| *v != 0.0)
}

/// Some light or the scene has a nonzero ambient color.
fn ambient_in(l: &LightingParams) -> bool {
    l.lights.iter().any(|x| rgb_nonzero(&x.ambient)) || rgb_nonzero(&l.light_model.ambient)
}

/// Some light has a nonzero specular color.
fn light_specular(l: &LightingParams) -> bool {
    l.lights.iter().any(|x| rgb_nonzero(&x.specular))
}

/// The kind bits some light has (OR) and every light has (AND; 0 without lights).
pub(super) fn kinds_any_all(kinds: &[u32]) -> (u32, u32) {
    let any = kinds.iter().fold(0, |m, k| m | k);
    let all = if kinds.is_empty() {
        0
    } else {
        kinds.iter().fold(!0, |m, k| m & k)
    };
    (any, all)
}

fn light_kind(l: &Light) -> u32 {
    let mut k = 0;
    if !l.is_directional() {
        k |= KIND_POSITIONAL;
        if l.attenuation != [1.0, 0.0, 0.0] {
            k |= KIND_ATTENUATED;
        }
    }
    // A Warn light takes the spot path (its factor and optional cone).
    if l.spot_cutoff != 180.0 || l.warn.is_some() {
        k |= KIND_SPOT;
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ColorSpace;

    fn layout(
        p: &Permutation,
        v: Variant,
        materials: usize,
        read: GBufferRead,
    ) -> Result<GBufferLayout> {
        GBufferLayout::new(p, v, materials, read)
    }

    #[test]
    fn features_refuse_a_layout_made_for_another_permutation() {
        let general = Permutation::general();
        let mut untextured = Permutation::general();
        untextured.texture = false;
        let l = layout(&general, Variant::default(), 0, GBufferRead::Sampled).unwrap();
        assert!(Features::new(general, l.clone(), OutputDesc::default()).is_ok());
        let e = Features::new(untextured, l, OutputDesc::default()).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidArgument { argument, .. } if argument == "layout"),
            "{e}"
        );
    }

    #[test]
    fn layouts_refuse_what_cannot_work() {
        let general = Permutation::general();
        let table = Variant {
            material: MaterialFormat::Table,
            ..Variant::default()
        };
        let e = layout(&general, table, 1, GBufferRead::Sampled).unwrap_err();
        assert!(e.to_string().contains("uniform per mesh"), "{e}");
        let mut uniform = Permutation::general();
        uniform.uniform_materials = true;
        let f16 = Variant {
            position: PositionFormat::F16,
            ..Variant::default()
        };
        assert!(layout(&uniform, f16, 512, GBufferRead::Sampled).is_ok());
        let e = layout(&uniform, f16, 513, GBufferRead::Sampled).unwrap_err();
        assert!(e.to_string().contains("at most 512 materials"), "{e}");
        let e = layout(&general, f16, 0, GBufferRead::Storage).unwrap_err();
        assert!(
            matches!(&e, Error::Unsupported(m) if m.contains("RGBA32F")),
            "{e}"
        );
        let exact = layout(&general, Variant::default(), 0, GBufferRead::Storage).unwrap();
        assert_eq!(exact.read(), GBufferRead::Storage);
    }

    #[test]
    fn an_8_bit_output_of_the_linear_workflow_is_encoded_to_srgb() {
        use OutputPrecision::{Float32, Unorm8};
        assert!(OutputDesc::new(Unorm8, ColorSpace::Linear).srgb());
        for (p, c) in [
            (Float32, ColorSpace::Linear),
            (Unorm8, ColorSpace::Gl),
            (Float32, ColorSpace::Gl),
        ] {
            assert!(!OutputDesc::new(p, c).srgb(), "{p:?} {c:?}");
        }
    }

    /// The execution modes (and their capabilities) a SPIR-V module
    /// declares: `(mode, literal)` of every OpExecutionMode, and every
    /// OpCapability.
    fn modes_and_capabilities(words: &[u32]) -> (Vec<(u32, u32)>, Vec<u32>) {
        let (mut modes, mut caps) = (Vec::new(), Vec::new());
        for (_, op, inst) in crate::renderer::shaders::contraction::instructions(words) {
            match op {
                16 if inst.len() >= 4 => modes.push((inst[2], inst[3])),
                17 if inst.len() >= 2 => caps.push(inst[1]),
                _ => {}
            }
        }
        (modes, caps)
    }

    #[test]
    fn float_controls_are_declared_as_the_device_allows() {
        const RTE: (u32, u32) = (4462, 32);
        const PRESERVE: (u32, u32) = (4461, 32);
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests/fog_linear.json");
        let scene = crate::scene::load(&path).expect("test scene loads");
        let cache = crate::renderer::shaders::ShaderCache::new();
        let config = crate::renderer::RendererConfig::default();
        for (device, rte, preserve) in [
            (FloatControls::ALL, true, true),
            (FloatControls::NONE, false, false),
            (
                FloatControls {
                    rounding_rte: true,
                    inf_nan_preserve: false,
                },
                true,
                false,
            ),
        ] {
            // A renderer declares what its device supports.
            let f = Features::for_renderer(&scene, &config, DeviceClass::Cpu, device)
                .expect("features");
            assert_eq!(f.float_controls(), device);
            let words = cache
                .compile(f.lighting_shader(), &f.defines())
                .expect("compiles");
            let (modes, caps) = modes_and_capabilities(&words);
            assert_eq!(modes.contains(&RTE), rte, "{device:?}: {modes:?}");
            assert_eq!(caps.contains(&4467), rte, "{device:?}: {caps:?}");
            assert_eq!(modes.contains(&PRESERVE), preserve, "{device:?}: {modes:?}");
            assert_eq!(caps.contains(&4466), preserve, "{device:?}: {caps:?}");
        }
        // Asking for a mode the device lacks is refused; none is always fine.
        let ask = |c| crate::renderer::RendererConfig {
            float_controls: Some(c),
            ..Default::default()
        };
        let e = Features::for_renderer(
            &scene,
            &ask(FloatControls::ALL),
            DeviceClass::Gpu,
            FloatControls::NONE,
        )
        .expect_err("a device without float controls");
        assert!(matches!(e, Error::Unsupported(_)), "{e}");
        let f = Features::for_renderer(
            &scene,
            &ask(FloatControls::NONE),
            DeviceClass::Gpu,
            FloatControls::ALL,
        )
        .expect("none on a device with both");
        assert_eq!(f.float_controls(), FloatControls::NONE);
    }
}
