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

/// A G-buffer on the host: `attachments[a][y * width + x]`.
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
        }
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
        let p = self.get(Channel::Position, index)?;
        let code = p[3] as u32;
        let facing = match code & 3 {
            FACING_BACKGROUND => return None,
            FACING_BACK => Facing::Back,
            _ => Facing::Front,
        };
        let n = self.get(Channel::Normal, index).unwrap_or([0.0; 4]);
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
                    shininess: n[3],
                }
            }
        };
        Some(SurfacePoint {
            position: [p[0], p[1], p[2]],
            normal: [n[0], n[1], n[2]],
            facing,
            material,
            texel: self.get(Channel::Texel, index).unwrap_or([1.0; 4]),
        })
    }

    /// Number of pixels with geometry.
    pub fn covered(&self) -> usize {
        let Some(a) = self.channels.iter().position(|c| *c == Channel::Position) else {
            return 0;
        };
        self.attachments[a]
            .iter()
            .filter(|p| (p[3] as u32) & 3 != FACING_BACKGROUND)
            .count()
    }
}
