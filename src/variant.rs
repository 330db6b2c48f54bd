//! The G-buffer encodings and shader-math modes a pipeline can use: each is a
//! real code path, selectable from the scene file (`gbuffer`, `shader_math`)
//! and the command line, and measured by `deferlight report`. The codes the
//! shaders compare against (`POS_FMT`, `NRM_FMT`, `MATH_MODE`) are the
//! discriminants, from [`crate::shader_defs`].

use crate::shader_defs as defs;

/// How the G-buffer stores positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PositionFormat {
    /// Float32 xyz (exact).
    #[default]
    F32 = defs::POS_FMT_F32 as isize,
    /// Float16 xyz.
    F16 = defs::POS_FMT_F16 as isize,
    /// Not stored: rebuilt from the 32-bit depth buffer and the inverse projection.
    Depth = defs::POS_FMT_DEPTH as isize,
}

/// How the G-buffer stores normals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalFormat {
    /// Float32 xyz (exact).
    #[default]
    F32 = defs::NRM_FMT_F32 as isize,
    /// Float16 xyz.
    F16 = defs::NRM_FMT_F16 as isize,
    /// Octahedral encoding in 2 × 16-bit unorm.
    Oct16 = defs::NRM_FMT_OCT16 as isize,
    /// Octahedral encoding in 2 × 8-bit unorm.
    Oct8 = defs::NRM_FMT_OCT8 as isize,
}

/// How the G-buffer stores per-pixel material coefficients.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MaterialFormat {
    /// The table where materials are uniform per mesh (specialized pipelines),
    /// else float32 per pixel.
    #[default]
    Auto,
    /// Float32 RGBA per color per pixel (exact).
    F32,
    /// 8-bit unorm RGBA per color (clamped to [0, 1]) and float16 shininess.
    Unorm8,
    /// A material index per pixel and a table (only where materials are uniform per mesh).
    Table,
}

/// How the lighting pass evaluates `(a·b)^e`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShaderMath {
    /// Without cancellation near 1 (`1 - a·b = |a - b|²/2`, a log1p series).
    #[default]
    Exact = defs::MATH_EXACT as isize,
    /// `exp2(e · log2(x))` on the clamped dot product, as most shaders do.
    Exp2 = defs::MATH_EXP2 as isize,
    /// Schlick's rational approximation `x / (e - e x + x)`.
    Schlick = defs::MATH_SCHLICK as isize,
}

/// One choice per axis: a G-buffer encoding and a shader-math mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Variant {
    /// Positions.
    pub position: PositionFormat,
    /// Normals.
    pub normal: NormalFormat,
    /// Materials.
    pub material: MaterialFormat,
    /// Powers.
    pub math: ShaderMath,
}

impl Variant {
    /// A short name: `exact`, or the axes that differ from it, e.g.
    /// `position=depth normal=oct16`.
    pub fn name(&self) -> String {
        let mut parts = Vec::new();
        let d = Variant::default();
        if self.position != d.position {
            parts.push(format!(
                "position={}",
                format!("{:?}", self.position).to_lowercase()
            ));
        }
        if self.normal != d.normal {
            parts.push(format!(
                "normal={}",
                format!("{:?}", self.normal).to_lowercase()
            ));
        }
        if self.material != d.material {
            parts.push(format!(
                "material={}",
                format!("{:?}", self.material).to_lowercase()
            ));
        }
        if self.math != d.math {
            parts.push(format!(
                "math={}",
                format!("{:?}", self.math).to_lowercase()
            ));
        }
        if parts.is_empty() {
            "exact".into()
        } else {
            parts.join(" ")
        }
    }
}

/// The names of the position encodings, as the scene file and the CLI spell them.
pub const POSITION_NAMES: [(&str, PositionFormat); 3] = [
    ("f32", PositionFormat::F32),
    ("f16", PositionFormat::F16),
    ("depth", PositionFormat::Depth),
];
/// The names of the normal encodings.
pub const NORMAL_NAMES: [(&str, NormalFormat); 4] = [
    ("f32", NormalFormat::F32),
    ("f16", NormalFormat::F16),
    ("oct16", NormalFormat::Oct16),
    ("oct8", NormalFormat::Oct8),
];
/// The names of the material encodings.
pub const MATERIAL_NAMES: [(&str, MaterialFormat); 4] = [
    ("auto", MaterialFormat::Auto),
    ("f32", MaterialFormat::F32),
    ("unorm8", MaterialFormat::Unorm8),
    ("table", MaterialFormat::Table),
];
/// The names of the shader-math modes.
pub const MATH_NAMES: [(&str, ShaderMath); 3] = [
    ("exact", ShaderMath::Exact),
    ("exp2", ShaderMath::Exp2),
    ("schlick", ShaderMath::Schlick),
];

/// The value named `name` in `table`.
pub fn by_name<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}
