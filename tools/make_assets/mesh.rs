//! Triangle meshes generated in code: UV spheres, subdivided planes, boxes and
//! open half-cylinders, with smooth normals and optional colors and UVs.
//!
//! Every generator builds a parametric grid; [`Mesh::orient`] then drops
//! degenerate triangles (sphere poles) and makes each triangle counter-clockwise
//! seen from the side its vertex normals point to (glTF front faces).

use glam::{DQuat, DVec3};
use std::f64::consts::PI;

/// One triangle mesh in object space.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// COLOR_0 (linear RGBA), when present.
    pub colors: Option<Vec<[f32; 4]>>,
    /// TEXCOORD_0, when present.
    pub uvs: Option<Vec<[f32; 2]>>,
    pub indices: Vec<u32>,
    /// Write the indices as u32 (else u16).
    pub wide_indices: bool,
}

/// One grid vertex from a parametric surface.
pub struct Vertex {
    pub pos: DVec3,
    pub normal: DVec3,
    pub uv: [f64; 2],
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Mesh {
    /// A (ns × nt)-cell grid of `f(s, t)` for s, t in [0, 1].
    pub fn grid(ns: u32, nt: u32, f: impl Fn(f64, f64) -> Vertex) -> Mesh {
        let mut m = Mesh {
            uvs: Some(Vec::new()),
            ..Mesh::default()
        };
        for j in 0..=nt {
            for i in 0..=ns {
                let v = f(i as f64 / ns as f64, j as f64 / nt as f64);
                m.positions.push(f3(v.pos));
                m.normals.push(f3(v.normal.normalize()));
                m.uvs
                    .as_mut()
                    .unwrap()
                    .push([v.uv[0] as f32, v.uv[1] as f32]);
            }
        }
        let at = |i: u32, j: u32| j * (ns + 1) + i;
        for j in 0..nt {
            for i in 0..ns {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                m.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        m.orient();
        m
    }

    /// Drops zero-area triangles and flips those whose winding disagrees with
    /// their vertex normals, so that front faces are counter-clockwise.
    pub fn orient(&mut self) {
        let p = |k: u32| DVec3::from(self.positions[k as usize].map(f64::from));
        let n = |k: u32| DVec3::from(self.normals[k as usize].map(f64::from));
        let mut kept = Vec::with_capacity(self.indices.len());
        for t in self.indices.chunks(3) {
            let cross = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            if cross.length() < 1e-9 {
                continue;
            }
            let normal = n(t[0]) + n(t[1]) + n(t[2]);
            let facing = cross.normalize().dot(normal.normalize());
            assert!(
                facing.abs() > 0.5,
                "triangle normal disagrees with its vertex normals"
            );
            if facing > 0.0 {
                kept.extend_from_slice(t);
            } else {
                kept.extend_from_slice(&[t[0], t[2], t[1]]);
            }
        }
        self.indices = kept;
    }

    /// Appends `other` (same optional attributes) to this mesh.
    pub fn append(&mut self, other: Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend(other.positions);
        self.normals.extend(other.normals);
        match (&mut self.uvs, other.uvs) {
            (Some(a), Some(b)) => a.extend(b),
            (None, None) => {}
            _ => panic!("appending meshes with different attributes"),
        }
        match (&mut self.colors, other.colors) {
            (Some(a), Some(b)) => a.extend(b),
            (None, None) => {}
            _ => panic!("appending meshes with different attributes"),
        }
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Sets COLOR_0 from each vertex's position.
    pub fn paint(mut self, f: impl Fn(DVec3) -> [f32; 4]) -> Mesh {
        let colors = self
            .positions
            .iter()
            .map(|p| f(DVec3::from(p.map(f64::from))))
            .collect();
        self.colors = Some(colors);
        self
    }

    /// Removes TEXCOORD_0 (for untextured meshes, to keep buffers small).
    pub fn without_uvs(mut self) -> Mesh {
        self.uvs = None;
        self
    }

    /// Uses u32 indices.
    pub fn wide(mut self) -> Mesh {
        self.wide_indices = true;
        self
    }
}

/// Unit UV sphere at the origin: `slices` around +Y, `stacks` pole to pole.
/// u runs once around, v from the north pole (0) to the south pole (1).
pub fn uv_sphere(slices: u32, stacks: u32) -> Mesh {
    Mesh::grid(slices, stacks, |s, t| {
        let (theta, phi) = (t * PI, s * 2.0 * PI);
        let p = DVec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            theta.sin() * phi.cos(),
        );
        Vertex {
            pos: p,
            normal: p,
            uv: [s, t],
        }
    })
}

/// Plane in y = 0 centred at the origin, normal +Y, `size` = [x, z] extent,
/// uv = `[0, uv_scale[0]]` along +X and `[0, uv_scale[1]]` along +Z.
pub fn plane(size: [f64; 2], cells: [u32; 2], uv_scale: [f64; 2]) -> Mesh {
    Mesh::grid(cells[0], cells[1], |s, t| Vertex {
        pos: DVec3::new((s - 0.5) * size[0], 0.0, (t - 0.5) * size[1]),
        normal: DVec3::Y,
        uv: [s * uv_scale[0], t * uv_scale[1]],
    })
}

/// Axis-aligned box with corners `-half` and `half`, flat normals per face and
/// uv [0, 1] on each face. `open_pz` leaves out the +Z face.
pub fn cuboid(half: DVec3, open_pz: bool) -> Mesh {
    let mut out: Option<Mesh> = None;
    for axis in [
        DVec3::X,
        DVec3::NEG_X,
        DVec3::Y,
        DVec3::NEG_Y,
        DVec3::Z,
        DVec3::NEG_Z,
    ] {
        if open_pz && axis == DVec3::Z {
            continue;
        }
        // Two tangents spanning the face; `orient` fixes the winding.
        let u = if axis.y != 0.0 {
            DVec3::X
        } else {
            DVec3::Y.cross(axis)
        };
        let v = axis.cross(u);
        let face = Mesh::grid(2, 2, |s, t| Vertex {
            pos: (axis + u * (2.0 * s - 1.0) + v * (2.0 * t - 1.0)) * half,
            normal: axis,
            uv: [s, t],
        });
        match &mut out {
            Some(m) => m.append(face),
            None => out = Some(face),
        }
    }
    out.unwrap()
}

/// Open half-cylinder shell around +Y: radius 1, y in [0, height], the curved
/// wall spanning the -Z half (angles 0..π from +X through -Z to -X), open
/// towards +Z. Normals point outwards, so the inside shows back faces.
pub fn half_cylinder(height: f64, slices: u32) -> Mesh {
    Mesh::grid(slices, 4, |s, t| {
        let a = s * PI;
        let n = DVec3::new(a.cos(), 0.0, -a.sin());
        Vertex {
            pos: n + DVec3::Y * (t * height),
            normal: n,
            uv: [s, t],
        }
    })
}

/// Rotation about +Y by `deg` degrees.
pub fn rot_y(deg: f64) -> DQuat {
    DQuat::from_rotation_y(deg.to_radians())
}
