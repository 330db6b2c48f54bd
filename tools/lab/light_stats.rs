//! Many-light efficiency counters: how many lights each covered pixel tests,
//! how many are within their cut-off radius of it (the physical floor), and,
//! on a SIMD device, how many each pixel's group of lanes evaluates (a light
//! costs every lane of the group when any lane evaluates it). Evaluated on
//! the host from the frame's read-back G-buffer, the lights, their cut-off
//! radii and (tiled mode) the culling pass's tile lists, by the rules of
//! `glsl/shade.comp`: brute force tests every light at every pixel; tiled
//! tests the list of its tile's depth slice; a light is evaluated where it is directional or the
//! pixel lies within its radius. Distances are taken in float64 on the
//! float32 values, so a pixel within rounding of a radius may count on the
//! other side of it than on the device: the means are statistics, not the
//! bit-exact cut-off.
use deferlight::lighting::Light;
use deferlight::renderer::cull::TileLists;
use deferlight::renderer::gbuffer::data::GBufferData;
use deferlight::shader_defs::{SHADE_GROUP_X, SHADE_GROUP_Y, TILE_SIZE};
use rayon::prelude::*;

/// Per-pixel means over the covered pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightStats {
    /// Pixels with geometry.
    pub covered: usize,
    /// Lights a pixel tests or evaluates (`light_tests_per_pixel_mean`).
    pub tests: f64,
    /// Lights within their cut-off radius of the pixel, directional lights
    /// included, whatever the culling kept (`lights_in_range_per_pixel_mean`;
    /// the tiled culling's spot-cone test may drop lights in range whose
    /// cone misses the tile, so R can fall below 1 with spot lights).
    pub in_range: f64,
    /// Lights the pixel's group of `lanes` lanes evaluates
    /// (`lane_evaluations_per_pixel_mean`).
    pub lane_evaluations: f64,
    /// Lanes per group (the device's subgroup size).
    pub lanes: u32,
}

impl LightStats {
    /// Efficiency R = tests ÷ in-range (1 is the floor); infinite when no
    /// light is in range of any pixel.
    pub fn efficiency(&self) -> f64 {
        self.tests / self.in_range
    }
}

/// The counters of one frame. `tiles`: tiled mode's per-tile lists (row-major
/// tiles of `TILE_SIZE` pixels; a pixel tests the list of the depth slice
/// that holds it), `None` for brute force. `radii`: each
/// light's cut-off radius (infinite: never cut off). `lanes`: the device's
/// subgroup size; lanes are the consecutive invocations of a workgroup
/// (`TILE_SIZE`² in tiled mode, `SHADE_GROUP_X` × `SHADE_GROUP_Y` otherwise,
/// one pixel each).
pub fn light_stats(
    g: &GBufferData,
    lights: &[Light],
    radii: &[f64],
    tiles: Option<&[TileLists]>,
    lanes: u32,
) -> LightStats {
    light_stats_per_pixel(g, lights, radii, tiles, lanes).0
}

/// Each pixel's counters (row-major; `None`: background), for the heatmap.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PixelCounts {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Per pixel: [lights tested, lights in range].
    pub counts: Vec<Option<[u32; 2]>>,
}

/// [`light_stats`] and each pixel's counters.
pub fn light_stats_per_pixel(
    g: &GBufferData,
    lights: &[Light],
    radii: &[f64],
    tiles: Option<&[TileLists]>,
    lanes: u32,
) -> (LightStats, PixelCounts) {
    let (w, h) = (g.width as usize, g.height as usize);
    let (gx, gy) = match tiles {
        Some(_) => (TILE_SIZE as usize, TILE_SIZE as usize),
        None => (SHADE_GROUP_X as usize, SHADE_GROUP_Y as usize),
    };
    let grid = Grid {
        size: (w, h),
        group: (gx, gy),
        groups_x: w.div_ceil(gx),
        lanes: lanes.max(1) as usize,
        positions: (0..w * h).map(|i| g.point(i).map(|p| p.position)).collect(),
        all: (0..lights.len() as u32).collect(),
        lights,
        radii,
        tiles,
    };
    // One workgroup at a time: its pixels in invocation order, in groups of
    // `lanes`.
    let workgroups = grid.groups_x * h.div_ceil(gy);
    let sums_by_group: Vec<GroupSums> = (0..workgroups)
        .into_par_iter()
        .map(|wg| grid.workgroup(wg))
        .collect();
    let mut pixels = PixelCounts {
        width: g.width,
        height: g.height,
        counts: vec![None; w * h],
    };
    let mut sums = (0usize, 0u64, 0u64, 0u64);
    for s in sums_by_group {
        sums = (
            sums.0 + s.covered,
            sums.1 + s.tests,
            sums.2 + s.in_range,
            sums.3 + s.lane_evals,
        );
        for (i, c) in s.counts {
            pixels.counts[i] = Some(c);
        }
    }
    let per = |v: u64| {
        if sums.0 == 0 {
            0.0
        } else {
            v as f64 / sums.0 as f64
        }
    };
    let stats = LightStats {
        covered: sums.0,
        tests: per(sums.1),
        in_range: per(sums.2),
        lane_evaluations: per(sums.3),
        lanes: grid.lanes as u32,
    };
    (stats, pixels)
}

/// The lighting pass's dispatch over a G-buffer, as the counters see it.
struct Grid<'a> {
    /// Image width and height.
    size: (usize, usize),
    /// Workgroup width and height.
    group: (usize, usize),
    groups_x: usize,
    /// Subgroup lanes.
    lanes: usize,
    /// Each pixel's eye-space position (`None`: background).
    positions: Vec<Option<[f32; 3]>>,
    /// Every light's index (the list of a pass without tiles).
    all: Vec<u32>,
    lights: &'a [Light],
    radii: &'a [f64],
    tiles: Option<&'a [TileLists]>,
}

/// One workgroup's counters.
struct GroupSums {
    covered: usize,
    tests: u64,
    in_range: u64,
    lane_evals: u64,
    /// Per covered pixel (its index): [lights tested, lights in range].
    counts: Vec<(usize, [u32; 2])>,
}

impl Grid<'_> {
    fn reaches(&self, l: u32, p: [f32; 3]) -> bool {
        let p = p.map(f64::from);
        reaches_box(&self.lights[l as usize], self.radii[l as usize], p, p)
    }

    /// The lights pixel `p` of workgroup `wg` tests.
    fn list(&self, wg: usize, p: &[f32; 3]) -> &[u32] {
        match self.tiles {
            Some(t) => t.get(wg).map_or(&[], |l| l.at_depth(p[2])),
            None => &self.all,
        }
    }

    /// Workgroup `wg`'s pixels in invocation order (`None`: background or
    /// past the image's edge).
    fn pixels(&self, wg: usize) -> Vec<Option<[f32; 3]>> {
        let ((w, h), (gx, gy)) = (self.size, self.group);
        let (ox, oy) = ((wg % self.groups_x) * gx, (wg / self.groups_x) * gy);
        (0..gx * gy)
            .map(|k| {
                let (x, y) = (ox + k % gx, oy + k / gx);
                (x < w && y < h)
                    .then(|| self.positions[y * w + x])
                    .flatten()
            })
            .collect()
    }

    /// The lights within reach of the box of `pixels`: the candidates for
    /// "in range" (all lights, whatever the culling kept: its spot-cone test
    /// may drop lights in range).
    fn near(&self, pixels: &[Option<[f32; 3]>]) -> Vec<u32> {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in pixels.iter().flatten() {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k] as f64);
                hi[k] = hi[k].max(p[k] as f64);
            }
        }
        let reach =
            |&l: &u32| reaches_box(&self.lights[l as usize], self.radii[l as usize], lo, hi);
        self.all.iter().copied().filter(reach).collect()
    }

    fn workgroup(&self, wg: usize) -> GroupSums {
        let (w, gx) = (self.size.0, self.group.0);
        let (ox, oy) = (
            (wg % self.groups_x) * gx,
            (wg / self.groups_x) * self.group.1,
        );
        let pixels = self.pixels(wg);
        let near = self.near(&pixels);
        // A light out of reach of the box passes no lane's cut-off test.
        let mut is_near = vec![false; self.lights.len()];
        for &l in &near {
            is_near[l as usize] = true;
        }
        let mut counts: Vec<(usize, [u32; 2])> = Vec::new();
        for (k, p) in pixels.iter().enumerate() {
            let (x, y) = (ox + k % gx, oy + k / gx);
            if let Some(p) = p {
                let tested = self.list(wg, p).len() as u32;
                let near_p = near.iter().filter(|&&l| self.reaches(l, *p)).count() as u32;
                counts.push((y * w + x, [tested, near_p]));
            }
        }
        let (mut covered, mut lane_evals) = (0usize, 0u64);
        for group in pixels.chunks(self.lanes) {
            let lit = group.iter().filter(|p| p.is_some()).count();
            if lit == 0 {
                continue;
            }
            covered += lit;
            // What the pass evaluates: a light of a lane's list past that
            // lane's cut-off test costs every lane.
            let mut union: Vec<u32> = group
                .iter()
                .flatten()
                .flat_map(|p| {
                    self.list(wg, p)
                        .iter()
                        .copied()
                        .filter(|&l| is_near[l as usize] && self.reaches(l, *p))
                })
                .collect();
            union.sort_unstable();
            union.dedup();
            lane_evals += (union.len() * lit) as u64;
        }
        let tests = counts.iter().map(|c| c.1[0] as u64).sum::<u64>();
        let in_range = counts.iter().map(|c| c.1[1] as u64).sum::<u64>();
        GroupSums {
            covered,
            tests,
            in_range,
            lane_evals,
            counts,
        }
    }
}

/// Whether `light` reaches a point of the box [`lo`, `hi`] within `radius`:
/// always for a directional light, else when the distance from the light to
/// the box's nearest point is at most the radius (a point is the box
/// [p, p]).
fn reaches_box(light: &Light, radius: f64, lo: [f64; 3], hi: [f64; 3]) -> bool {
    if light.position[3] == 0.0 {
        return true;
    }
    let d2: f64 = (0..3)
        .map(|k| {
            let c = f64::from(light.position[k]);
            let d = (lo[k] - c).max(c - hi[k]).max(0.0);
            d * d
        })
        .sum();
    d2.sqrt() <= radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use deferlight::lighting::{Facing, Material, SurfacePoint};

    /// A 16×2 image, every pixel covered, at x = column, y = 0, z = -1 (eye
    /// space); light 0 at x = 0 with radius 2.5 reaches columns 0..=2 of both
    /// rows, light 1 is directional, light 2 at x = 100 reaches nothing.
    fn strip() -> (GBufferData, Vec<Light>, Vec<f64>) {
        let points: Vec<Option<SurfacePoint>> = (0..32)
            .map(|i| {
                Some(SurfacePoint {
                    position: [(i % 16) as f32, 0.0, -1.0],
                    normal: [0.0, 0.0, 1.0],
                    facing: Facing::Front,
                    material: Material::default(),
                    texel: [1.0; 4],
                })
            })
            .collect();
        let g = GBufferData::from_points(16, 2, &points);
        let mut lights = vec![Light::gl_default(0); 3];
        lights[0].position = [0.0, 0.0, -1.0, 1.0];
        lights[1].position = [0.0, 0.0, 1.0, 0.0];
        lights[2].position = [100.0, 0.0, -1.0, 1.0];
        (g, lights, vec![2.5, f64::INFINITY, 2.5])
    }

    #[test]
    fn brute_force_counts_by_hand() {
        let (g, lights, radii) = strip();
        let s = light_stats(&g, &lights, &radii, None, 8);
        assert_eq!(s.covered, 32);
        assert_eq!(s.tests, 3.0);
        // Light 1 everywhere, light 0 at 3 of 16 columns.
        assert_eq!(s.in_range, 1.0 + 3.0 / 16.0);
        // Lanes 0..8 of each row see lights 0 and 1, lanes 8..16 light 1.
        assert_eq!(s.lane_evaluations, (8.0 * 2.0 + 8.0 * 1.0) / 16.0);
        assert_eq!(s.efficiency(), 3.0 / (1.0 + 3.0 / 16.0));
    }

    /// One tile of one depth slice with lights `lights`.
    fn one_slice(lights: Vec<u32>) -> Vec<TileLists> {
        vec![TileLists {
            depth: [-1.0, -1.0],
            slices: vec![lights],
        }]
    }

    #[test]
    fn tiled_counts_its_tile_list() {
        let (g, lights, radii) = strip();
        // One 16×16 tile, whose list holds lights 0 and 1.
        let tiles = one_slice(vec![0, 1]);
        let s = light_stats(&g, &lights, &radii, Some(&tiles), 8);
        assert_eq!(s.tests, 2.0);
        assert_eq!(s.in_range, 1.0 + 3.0 / 16.0);
        // A 16×16 tile's invocations in groups of 8: each row is two groups.
        assert_eq!(s.lane_evaluations, (8.0 * 2.0 + 8.0 * 1.0) / 16.0);
        // 32 lanes: both rows are one group, which evaluates both lights.
        assert_eq!(
            light_stats(&g, &lights, &radii, Some(&tiles), 32).lane_evaluations,
            2.0
        );
        // A list without light 0 (as a spot cone that misses the tile would
        // leave it): in range is unchanged, tests and evaluations drop, R < 1.
        let s = light_stats(&g, &lights, &radii, Some(&one_slice(vec![1])), 8);
        assert_eq!(
            (s.tests, s.in_range, s.lane_evaluations),
            (1.0, 1.0 + 3.0 / 16.0, 1.0)
        );
        assert!(s.efficiency() < 1.0);
    }

    #[test]
    fn tiled_counts_each_pixels_depth_slice() {
        // Row 0 at z = -1, row 1 at z = -3: two slices of the tile's range;
        // light 0 is only in the near slice's list, light 1 in both.
        let (g, lights, mut radii) = strip();
        radii[0] = 1.5;
        let points: Vec<Option<SurfacePoint>> = (0..32)
            .map(|i| {
                let mut p = g.point(i).expect("covered");
                p.position[2] = if i < 16 { -1.0 } else { -3.0 };
                Some(p)
            })
            .collect();
        let g = GBufferData::from_points(16, 2, &points);
        let tiles = vec![TileLists {
            depth: [-3.0, -1.0],
            slices: vec![vec![1], vec![0, 1]],
        }];
        let s = light_stats(&g, &lights, &radii, Some(&tiles), 8);
        assert_eq!(s.tests, (16.0 * 2.0 + 16.0 * 1.0) / 32.0);
        // Light 0 (radius 1.5) reaches columns 0 and 1 of row 0 only (row 1
        // is 2 farther).
        assert_eq!(s.in_range, 1.0 + 2.0 / 32.0);
        assert_eq!(s.lane_evaluations, (8.0 * 2.0 + 24.0 * 1.0) / 32.0);
        // Per pixel: row 0 tests 2, row 1 tests 1; light 0 in range at
        // (0, 0) and (1, 0).
        let (_, px) = light_stats_per_pixel(&g, &lights, &radii, Some(&tiles), 8);
        assert_eq!(px.counts[0], Some([2, 2]));
        assert_eq!(px.counts[1], Some([2, 2]));
        assert_eq!(px.counts[2], Some([2, 1]));
        assert_eq!(px.counts[16], Some([1, 1]));
        let tested: u32 = px.counts.iter().flatten().map(|c| c[0]).sum();
        assert_eq!(tested as f64 / 32.0, s.tests);
    }
}
