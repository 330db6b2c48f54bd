//! G-buffers on the host: packing surface points into the exact layout (for a
//! host-uploaded G-buffer) and unpacking a read-back G-buffer of any layout
//! into [`SurfacePoint`]s (for the reference and for EXR dumps).
use crate::lighting::{Facing, Material, SurfacePoint};
use crate::renderer::features::{Channel, ALL_CHANNELS};
use crate::shader_defs::{FACING_BACK, FACING_BACKGROUND, FACING_FRONT};

/// Number of attachments of the exact layout.
pub const ATTACHMENTS: usize = ALL_CHANNELS.len();

/// The materials of a G-buffer that stores a material index per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialTable {
    /// Front and back material of each index.
    pub faces: Vec<(Material, Material)>,
    /// Whether back faces take the back material (two-sided lighting).
    pub two_side: bool,
}

/// How a G-buffer with lossy encodings was stored: what [`GBufferData::point`]
/// needs to decode it as the float64 reference would (`None` in
/// [`GBufferData::stored`] for the exact float32 layouts).
#[derive(Clone, Debug, PartialEq)]
pub struct StoredEncoding {
    /// The encodings.
    pub variant: crate::variant::Variant,
    /// The depth buffer as stored, row-major (positions rebuilt from depth;
    /// empty otherwise).
    pub depth: Vec<f32>,
    /// The inverse projection the lighting pass reads (float32, column-major).
    pub inv_projection: [f32; 16],
    /// The same in float64 (what the depth values mean exactly).
    pub inv_projection64: [f64; 16],
}

/// A G-buffer on the host: `attachments[a][y * width + x]`, each texel as
/// float32 RGBA (a UNORM channel as its value in [0, 1], channels the format
/// lacks 0).
#[derive(Clone, Debug, PartialEq)]
pub struct GBufferData {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// What each attachment holds.
    pub channels: Vec<Channel>,
    /// The attachments, row 0 at the top.
    pub attachments: Vec<Vec<[f32; 4]>>,
    /// The material table, when the position's w holds a material index.
    pub table: Option<MaterialTable>,
    /// The lossy encodings the values were stored with, if any.
    pub stored: Option<StoredEncoding>,
}

impl GBufferData {
    /// Packs one optional point per pixel (`None`: background), row-major,
    /// into the exact layout.
    pub fn from_points(width: u32, height: u32, points: &[Option<SurfacePoint>]) -> Self {
        let n = width as usize * height as usize;
        let mut attachments = vec![vec![[0.0f32; 4]; n]; ATTACHMENTS];
        for (i, p) in points.iter().take(n).enumerate() {
            let Some(p) = p else { continue };
            let facing = match p.facing {
                Facing::Front => FACING_FRONT,
                Facing::Back => FACING_BACK,
            } as f32;
            let [x, y, z] = p.position;
            let [nx, ny, nz] = p.normal;
            attachments[0][i] = [x, y, z, facing];
            attachments[1][i] = [nx, ny, nz, p.material.shininess];
            attachments[2][i] = p.material.ambient;
            attachments[3][i] = p.material.diffuse;
            attachments[4][i] = p.material.specular;
            attachments[5][i] = p.material.emission;
            attachments[6][i] = p.texel;
        }
        GBufferData {
            width,
            height,
            channels: ALL_CHANNELS.to_vec(),
            attachments,
            table: None,
            stored: None,
        }
    }

    /// Channel `c`'s texel at pixel `index` as read back, if the layout has it.
    pub fn texel(&self, c: Channel, index: usize) -> Option<[f32; 4]> {
        self.get(c, index)
    }

    fn get(&self, c: Channel, index: usize) -> Option<[f32; 4]> {
        self.channels
            .iter()
            .position(|x| *x == c)
            .map(|a| self.attachments[a][index])
    }

    /// The surface point at pixel `index` (row-major), `None` for background.
    /// Channels a layout leaves out read as what the lighting pass assumes for
    /// them: zero ambient, specular and emission (alpha 1, as GL's defaults),
    /// a white texel.
    pub fn point(&self, index: usize) -> Option<SurfacePoint> {
        let code = self.code(index)?;
        let facing = match code & 3 {
            FACING_BACKGROUND => return None,
            FACING_BACK => Facing::Back,
            _ => Facing::Front,
        };
        let n = self.get(Channel::Normal, index).unwrap_or([0.0; 4]);
        let shininess = self.get(Channel::Shininess, index).map_or(n[3], |s| s[0]);
        let material = match &self.table {
            Some(t) => {
                let (front, back) = t
                    .faces
                    .get((code >> 2) as usize)
                    .copied()
                    .unwrap_or_default();
                if facing == Facing::Back && t.two_side {
                    back
                } else {
                    front
                }
            }
            None => {
                let zero = [0.0, 0.0, 0.0, 1.0];
                Material {
                    ambient: self.get(Channel::Ambient, index).unwrap_or(zero),
                    diffuse: self.get(Channel::Diffuse, index).unwrap_or(zero),
                    specular: self.get(Channel::Specular, index).unwrap_or(zero),
                    emission: self.get(Channel::Emission, index).unwrap_or(zero),
                    shininess,
                }
            }
        };
        Some(SurfacePoint {
            position: self.position(index)?,
            normal: self.normal(index, n),
            facing,
            material,
            texel: self.get(Channel::Texel, index).unwrap_or([1.0; 4]),
        })
    }

    /// Pixel `index`'s eye-space position: as stored, or rebuilt from its
    /// stored depth through the inverse projection in float64 (the lighting
    /// pass's `surface_position`, exactly), rounded to float32.
    fn position(&self, index: usize) -> Option<[f32; 3]> {
        use crate::variant::PositionFormat;
        match &self.stored {
            Some(e) if e.variant.position == PositionFormat::Depth => {
                let (x, y) = (index % self.width as usize, index / self.width as usize);
                let ndc = [
                    2.0 * (x as f64 + 0.5) / f64::from(self.width) - 1.0,
                    1.0 - 2.0 * (y as f64 + 0.5) / f64::from(self.height),
                    f64::from(*e.depth.get(index)?),
                    1.0,
                ];
                let m = &e.inv_projection64;
                let eye: [f64; 4] =
                    [0, 1, 2, 3].map(|r| (0..4).map(|c| m[4 * c + r] * ndc[c]).sum());
                Some([0, 1, 2].map(|k| (eye[k] / eye[3]) as f32))
            }
            _ => {
                let p = self.get(Channel::Position, index)?;
                Some([p[0], p[1], p[2]])
            }
        }
    }

    /// Pixel `index`'s normal from its stored normal texel `n`: as stored, or
    /// the octahedral decode (Meyer et al. 2010, the lighting pass's
    /// `oct_decode`) of its stored integers in float64, rounded to float32.
    fn normal(&self, _index: usize, n: [f32; 4]) -> [f32; 3] {
        use crate::variant::NormalFormat;
        let bits = match &self.stored {
            Some(e) if e.variant.normal == NormalFormat::Oct16 => 65535.0,
            Some(e) if e.variant.normal == NormalFormat::Oct8 => 255.0,
            _ => return [n[0], n[1], n[2]],
        };
        // The stored integers, and the values they mean.
        let e = [n[0], n[1]].map(|v| (f64::from(v) * bits).round() / bits);
        let f = e.map(|v| v * 2.0 - 1.0);
        let mut d = [f[0], f[1], 1.0 - f[0].abs() - f[1].abs()];
        let t = (-d[2]).max(0.0);
        for v in &mut d[..2] {
            *v += if *v >= 0.0 { -t } else { t };
        }
        d.map(|v| v as f32)
    }

    /// Number of pixels with geometry.
    pub fn covered(&self) -> usize {
        let n = self.width as usize * self.height as usize;
        (0..n)
            .filter(|&i| self.code(i).is_some_and(|c| c & 3 != FACING_BACKGROUND))
            .count()
    }

    /// Pixel `index`'s facing and material code: its code channel's, or its
    /// position's w.
    fn code(&self, index: usize) -> Option<u32> {
        match self.get(Channel::Code, index) {
            Some(c) => Some(c[0] as u32),
            None => Some(self.get(Channel::Position, index)?[3] as u32),
        }
    }
}
