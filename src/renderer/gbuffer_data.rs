//! The exact G-buffer layout on the host: packing surface points into the seven
//! RGBA32F attachments (for a host-uploaded G-buffer) and unpacking a read-back
//! G-buffer into [`SurfacePoint`]s (for the reference and for EXR dumps).
use crate::lighting::{Facing, Material, SurfacePoint};
use crate::shader_defs::{FACING_BACK, FACING_BACKGROUND, FACING_FRONT, GBUFFER_COLOR_ATTACHMENTS};

/// Number of attachments of the exact layout.
pub const ATTACHMENTS: usize = GBUFFER_COLOR_ATTACHMENTS as usize;

/// Names of the attachments, in binding order (also the EXR dump file suffixes).
pub const ATTACHMENT_NAMES: [&str; ATTACHMENTS] = [
    "position", "normal", "ambient", "diffuse", "specular", "emission", "texel",
];

/// A G-buffer on the host: `attachments[a][y * width + x]`.
#[derive(Clone, Debug, PartialEq)]
pub struct GBufferData {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The attachments of the exact layout, row 0 at the top.
    pub attachments: Vec<Vec<[f32; 4]>>,
}

impl GBufferData {
    /// Packs one optional point per pixel (`None`: background), row-major.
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
            attachments,
        }
    }

    /// The surface point at pixel `index` (row-major), `None` for background.
    pub fn point(&self, index: usize) -> Option<SurfacePoint> {
        let a = &self.attachments;
        let p = a[0][index];
        let facing = match p[3] as u32 {
            FACING_BACKGROUND => return None,
            FACING_BACK => Facing::Back,
            _ => Facing::Front,
        };
        let n = a[1][index];
        Some(SurfacePoint {
            position: [p[0], p[1], p[2]],
            normal: [n[0], n[1], n[2]],
            facing,
            material: Material {
                ambient: a[2][index],
                diffuse: a[3][index],
                specular: a[4][index],
                emission: a[5][index],
                shininess: n[3],
            },
            texel: a[6][index],
        })
    }

    /// Number of pixels with geometry.
    pub fn covered(&self) -> usize {
        self.attachments[0]
            .iter()
            .filter(|p| p[3] as u32 != FACING_BACKGROUND)
            .count()
    }
}
