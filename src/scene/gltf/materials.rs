//! glTF materials → GL materials, and base color textures → RGBA8 images.
//! The mapping is documented in `docs/scene-format.md` ("glTF materials").

use std::collections::HashMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::Value;

use super::uri::read_uri;
use crate::error::{Error, Result};
use crate::lighting::Material;
use crate::scene::limits::{MAX_IMAGE_DECODE_BYTES, MAX_IMAGE_DIMENSION};
use crate::scene::validate::{key, Check};
use crate::scene::{SceneMaterial, Texture, Wrap};

/// Materials of a document, indexed like the glTF materials.
pub(crate) struct Materials {
    pub materials: Vec<SceneMaterial>,
    /// The texture coordinates of each material's base color texture (None:
    /// untextured).
    pub tex_coords: Vec<Option<TexCoords>>,
    pub textures: Vec<Texture>,
    /// What the materials hold that is not applied, one message each.
    pub warnings: Vec<String>,
}

/// Which TEXCOORD set a base color texture reads, and the affine map
/// KHR_texture_transform applies to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TexCoords {
    /// The TEXCOORD set (KHR_texture_transform's `texCoord` overrides the
    /// texture info's).
    pub set: u32,
    /// Rows of `translation × rotation × scale` (KHR_texture_transform), in
    /// f64: `uv' = [m[0] · (u, v, 1), m[1] · (u, v, 1)]`.
    pub transform: Option<[[f64; 3]; 2]>,
}

impl TexCoords {
    /// `uv` through the transform (as given without one).
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        match self.transform {
            None => uv,
            Some(m) => {
                let (u, v) = (f64::from(uv[0]), f64::from(uv[1]));
                m.map(|r| (r[0] * u + r[1] * v + r[2]) as f32)
            }
        }
    }
}

/// The material textures GL's one texture unit cannot apply.
const UNAPPLIED_TEXTURES: [&str; 4] = [
    "normalTexture",
    "occlusionTexture",
    "emissiveTexture",
    "pbrMetallicRoughness.metallicRoughnessTexture",
];

/// GL shininess cap used when deriving shininess from roughness.
const MAX_DERIVED_SHININESS: f64 = 128.0;

pub(crate) fn convert(
    doc: &gltf::Document,
    file: &Path,
    base: &Path,
    buffers: &[Vec<u8>],
) -> Result<Materials> {
    let mut out = Materials {
        materials: Vec::new(),
        tex_coords: Vec::new(),
        textures: Vec::new(),
        warnings: Vec::new(),
    };
    let mut unapplied = Vec::new();
    let mut loaded: HashMap<usize, usize> = HashMap::new();
    for m in doc.materials() {
        let i = m.index().unwrap_or(0);
        let field = format!("materials[{i}]");
        let front = gl_material(&m, file, &field)?;
        let mut base_color_texture = None;
        let mut tex_coord = None;
        if let Some(info) = m.pbr_metallic_roughness().base_color_texture() {
            let tex = info.texture();
            // A texture without an image source is tolerated: untextured.
            if let Some(image) = tex.source() {
                let slot = match loaded.get(&tex.index()) {
                    Some(&s) => s,
                    None => {
                        let t = texture(&tex, &image, file, base, buffers)?;
                        out.textures.push(t);
                        loaded.insert(tex.index(), out.textures.len() - 1);
                        out.textures.len() - 1
                    }
                };
                base_color_texture = Some(slot);
                let tfield = format!(
                    "{field}.pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform"
                );
                tex_coord = Some(tex_coords(&info, file, &tfield)?);
            }
        }
        let present = [
            m.normal_texture().is_some(),
            m.occlusion_texture().is_some(),
            m.emissive_texture().is_some(),
            m.pbr_metallic_roughness()
                .metallic_roughness_texture()
                .is_some(),
        ];
        for (name, _) in UNAPPLIED_TEXTURES.iter().zip(present).filter(|(_, p)| *p) {
            unapplied.push(format!("{field}.{name}"));
        }
        if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
            out.warnings.push(format!(
                "{}: {field}.alphaMode: {:?} is not applied (surfaces are opaque)",
                file.display(),
                m.alpha_mode()
            ));
        }
        out.materials.push(SceneMaterial {
            name: m.name().map(str::to_string),
            front,
            back: front,
            double_sided: m.double_sided(),
            base_color_texture,
        });
        out.tex_coords.push(tex_coord);
    }
    if !unapplied.is_empty() {
        out.warnings.push(format!(
            "{}: textures not applied (only baseColorTexture is, GL_MODULATE): {}",
            file.display(),
            unapplied.join(", ")
        ));
    }
    Ok(out)
}

/// The texture coordinates of a base color texture: its set, and
/// KHR_texture_transform's offset, rotation (radians, counter-clockwise) and
/// scale as one affine map (`field`: the extension's glTF path).
fn tex_coords(info: &gltf::texture::Info, file: &Path, field: &str) -> Result<TexCoords> {
    let Some(t) = info.texture_transform() else {
        return Ok(TexCoords {
            set: info.tex_coord(),
            transform: None,
        });
    };
    check_finite(&t.offset(), file, &format!("{field}.offset"))?;
    check_finite(&[t.rotation()], file, &format!("{field}.rotation"))?;
    check_finite(&t.scale(), file, &format!("{field}.scale"))?;
    let [ox, oy] = t.offset().map(f64::from);
    let [sx, sy] = t.scale().map(f64::from);
    // Rows of T · R · S with R = [[cos, sin], [−sin, cos]]: a positive
    // rotation turns the UVs counter-clockwise, as the extension's text
    // says and as its sample TextureTransformTest and the exporters read it
    // (KhronosGroup/glTF#1563; the extension's GLSL listing is column-major).
    let (s, c) = f64::from(t.rotation()).sin_cos();
    Ok(TexCoords {
        set: t.tex_coord().unwrap_or(info.tex_coord()),
        transform: Some([[c * sx, s * sy, ox], [-s * sx, c * sy, oy]]),
    })
}

fn check_finite(v: &[f32], file: &Path, field: &str) -> Result<()> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::scene(file, field, format!("{v:?} is not finite")));
    }
    Ok(())
}

/// The GL material of a glTF material (see the module docs for the mapping).
fn gl_material(m: &gltf::Material, file: &Path, field: &str) -> Result<Material> {
    let pbr = m.pbr_metallic_roughness();
    let base = pbr.base_color_factor();
    check_finite(
        &base,
        file,
        &format!("{field}.pbrMetallicRoughness.baseColorFactor"),
    )?;
    let emissive = m.emissive_factor();
    check_finite(&emissive, file, &format!("{field}.emissiveFactor"))?;
    let strength = m.emissive_strength().unwrap_or(1.0);
    let sfield = format!("{field}.extensions.KHR_materials_emissive_strength.emissiveStrength");
    check_finite(&[strength], file, &sfield)?;
    if strength < 0.0 {
        return Err(Error::scene(
            file,
            sfield,
            format!("{strength} is negative"),
        ));
    }
    let roughness = pbr.roughness_factor();
    check_finite(
        &[roughness],
        file,
        &format!("{field}.pbrMetallicRoughness.roughnessFactor"),
    )?;

    let mut mat = Material {
        ambient: [base[0], base[1], base[2], 1.0],
        diffuse: base,
        specular: [0.0, 0.0, 0.0, 1.0],
        emission: [
            emissive[0] * strength,
            emissive[1] * strength,
            emissive[2] * strength,
            1.0,
        ],
        shininess: 0.0,
    };
    if let Some(spec) = m.specular() {
        let kfield = format!("{field}.extensions.KHR_materials_specular");
        let f = spec.specular_factor();
        let c = spec.specular_color_factor();
        check_finite(&[f], file, &format!("{kfield}.specularFactor"))?;
        check_finite(&c, file, &format!("{kfield}.specularColorFactor"))?;
        mat.specular = [c[0] * f, c[1] * f, c[2] * f, 1.0];
        mat.shininess = shininess_from_roughness(roughness);
    }
    if let Some(raw) = m.extras() {
        extras(raw.get(), &mut mat, file, &format!("{field}.extras"))?;
    }
    Ok(mat)
}

/// Blinn-Phong exponent equivalent to a GGX roughness: `2/α² − 2` with
/// `α = roughness²`, clamped to [0, 128].
pub fn shininess_from_roughness(roughness: f32) -> f32 {
    let a = f64::from(roughness).powi(2);
    if a == 0.0 {
        return MAX_DERIVED_SHININESS as f32;
    }
    (2.0 / (a * a) - 2.0).clamp(0.0, MAX_DERIVED_SHININESS) as f32
}

/// `extras.specular` ([r,g,b] or [r,g,b,a]) and `extras.shininess` override the
/// derived values; other extras keys belong to other applications and are ignored.
fn extras(raw: &str, mat: &mut Material, file: &Path, field: &str) -> Result<()> {
    let v: Value = serde_json::from_str(raw)
        .map_err(|e| Error::scene(file, field, format!("invalid JSON: {e}")))?;
    let Some(obj) = v.as_object() else {
        return Ok(());
    };
    let c = Check { file };
    let numbers = |s: &Value, p: &str| -> Result<Vec<f64>> {
        Vec::<f64>::deserialize(s).map_err(|e| c.err(p, format!("expected numbers: {e}")))
    };
    if let Some(s) = obj.get("specular") {
        let p = key(field, "specular");
        mat.specular = c.color(&numbers(s, &p)?, &p)?;
    }
    if let Some(s) = obj.get("shininess") {
        let p = key(field, "shininess");
        let x = s
            .as_f64()
            .ok_or_else(|| c.err(&p, format!("expected a number, found {s}")))?;
        let x = c.f32(x, &p)?;
        if x < 0.0 {
            return Err(c.err(&p, format!("{x} is negative")));
        }
        mat.shininess = x;
    }
    Ok(())
}

fn texture(
    tex: &gltf::Texture,
    image: &gltf::Image,
    file: &Path,
    base: &Path,
    buffers: &[Vec<u8>],
) -> Result<Texture> {
    let field = format!("images[{}]", image.index());
    let bytes: Vec<u8> = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let end = view.offset().saturating_add(view.length());
            buffers
                .get(view.buffer().index())
                .and_then(|b| b.get(view.offset()..end))
                .ok_or_else(|| {
                    Error::scene(
                        file,
                        format!("{field}.bufferView"),
                        "runs past the end of its buffer",
                    )
                })?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => read_uri(uri, file, base, &format!("{field}.uri"))?,
    };
    let img = decode(&bytes, file, &field)?;
    let s = tex.sampler();
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    Ok(Texture {
        width: img.width(),
        height: img.height(),
        sampler: crate::scene::Sampler {
            // Unset filters are implementation-defined in glTF: linear here.
            mag_linear: !matches!(s.mag_filter(), Some(MagFilter::Nearest)),
            // No mipmaps: the filter within the base level decides.
            min_linear: !matches!(
                s.min_filter(),
                Some(
                    MinFilter::Nearest
                        | MinFilter::NearestMipmapNearest
                        | MinFilter::NearestMipmapLinear
                )
            ),
            wrap_u: wrap(s.wrap_s()),
            wrap_v: wrap(s.wrap_t()),
        },
        rgba8: img.into_raw(),
    })
}

/// Decodes an image to RGBA8 after checking the dimensions in its header
/// against [`MAX_IMAGE_DIMENSION`]; the decoder itself runs under
/// [`image::Limits`] too (dimensions and [`MAX_IMAGE_DECODE_BYTES`]).
fn decode(bytes: &[u8], file: &Path, field: &str) -> Result<image::RgbaImage> {
    let image_err = |e: image::ImageError| Error::Image {
        path: file.to_path_buf(),
        reason: format!("{field}: {e}"),
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| image_err(e.into()))
    };
    let (w, h) = reader()?.into_dimensions().map_err(image_err)?;
    if w > MAX_IMAGE_DIMENSION || h > MAX_IMAGE_DIMENSION {
        return Err(Error::scene(
            file,
            field,
            format!("the image is {w}×{h}, above the limit of {MAX_IMAGE_DIMENSION}×{MAX_IMAGE_DIMENSION}"),
        ));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_DIMENSION);
    limits.max_image_height = Some(MAX_IMAGE_DIMENSION);
    limits.max_alloc = Some(MAX_IMAGE_DECODE_BYTES);
    let mut r = reader()?;
    r.limits(limits);
    Ok(r.decode().map_err(image_err)?.to_rgba8())
}
