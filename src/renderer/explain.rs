//! [`Features::explain`]: the human-readable account of a pipeline (what is
//! in, what was left out and why, and the G-buffer layout), one step per
//! part of it. Reads a [`Features`]; no Vulkan.
use std::fmt::Write as _;

use super::features::{kinds_any_all, Features};
use crate::lighting::{Culling, SpecularModel};
use crate::shader_defs::{KIND_ATTENUATED, KIND_POSITIONAL, KIND_SPOT, MAX_GL_LIGHTS, TILE_SIZE};

fn onoff(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

/// `on`, or `left out: {why}`.
fn on_or_left_out(b: bool, why: &str) -> String {
    if b {
        "on".into()
    } else {
        format!("left out: {why}")
    }
}

impl Features {
    /// A human-readable account: what is in, what was left out and why, and
    /// the G-buffer layout.
    pub fn explain(&self) -> String {
        let mut s = String::new();
        if !self.permutation.specialized {
            let _ = writeln!(
                s,
                "pipeline: general (every feature, decided at run time from uniforms)"
            );
        } else {
            let _ = writeln!(s, "pipeline: specialized for this scene");
            self.explain_lights(&mut s);
            self.explain_model(&mut s);
            self.explain_terms(&mut s);
        }
        self.explain_modes(&mut s);
        self.explain_layout(&mut s);
        s
    }

    /// The lights a specialized pipeline compiled in.
    fn explain_lights(&self, s: &mut String) {
        let n = self.permutation.light_kinds.len();
        let count = |bit: u32| {
            self.permutation
                .light_kinds
                .iter()
                .filter(|k| *k & bit != 0)
                .count()
        };
        if self.permutation.many.is_some() {
            let (any, all) = kinds_any_all(&self.permutation.light_kinds);
            let kind = |bit: u32, name: &str| {
                if all & bit != 0 {
                    format!("every light {name} (compiled in)")
                } else if any & bit != 0 {
                    format!("{} {name}, tested per light", count(bit))
                } else {
                    format!("no light {name} (left out)")
                }
            };
            let _ = writeln!(
                s,
                "  lights: {n} in a texel buffer (room for {}); {}; {}; {}",
                self.permutation.many_capacity,
                kind(KIND_POSITIONAL, "positional"),
                kind(KIND_SPOT, "spot"),
                kind(KIND_ATTENUATED, "attenuated")
            );
        } else {
            let _ = writeln!(
                s,
                "  lights: {n} ({} directional, {} positional, {} spot, {} with attenuation other than 1); \
                 {} unused light slots left out",
                n - count(KIND_POSITIONAL),
                count(KIND_POSITIONAL),
                count(KIND_SPOT),
                count(KIND_ATTENUATED),
                MAX_GL_LIGHTS as usize - n
            );
        }
    }

    /// The light model, the specular model, the lecture-note extensions and fog.
    fn explain_model(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "  local viewer: {}",
            onoff(self.permutation.local_viewer)
        );
        let _ = writeln!(
            s,
            "  two-sided lighting: {} (needs two_side and a face that can show its back)",
            onoff(self.permutation.two_side)
        );
        let _ = writeln!(
            s,
            "  separate specular: {}",
            onoff(self.permutation.separate_specular)
        );
        let _ = writeln!(
            s,
            "  specular model: {} (compiled in)",
            match self.permutation.specular_model {
                SpecularModel::Blinn => "blinn (GL's half vector)",
                SpecularModel::Phong => "phong (the notes' reflection vector)",
            }
        );
        let _ = writeln!(
            s,
            "  lecture-note extensions: clamped attenuation {}, Warn flaps {}, Warn lights without a cone {}",
            onoff(self.permutation.att_clamp),
            onoff(self.permutation.flaps),
            onoff(self.permutation.coneless)
        );
        let fog = self
            .permutation
            .fog
            .map(|f| format!("{:?}, {:?}", f.0, f.1));
        let _ = writeln!(s, "  fog: {}", fog.unwrap_or("off".into()));
    }

    /// The material terms a specialized pipeline kept or left out.
    fn explain_terms(&self, s: &mut String) {
        let ambient = on_or_left_out(
            self.permutation.ambient,
            "no material ambient meets a nonzero scene or light ambient",
        );
        let _ = writeln!(s, "  ambient terms: {ambient}");
        let specular = on_or_left_out(
            self.permutation.specular,
            "no material specular meets a nonzero light specular",
        );
        let _ = writeln!(s, "  specular terms: {specular}");
        let emission = on_or_left_out(self.permutation.emission, "every emission is 0");
        let _ = writeln!(s, "  emission: {emission}");
    }

    /// Light mode, texture and materials (every pipeline).
    fn explain_modes(&self, s: &mut String) {
        let mode = match self.permutation.many {
            None => "GL (8 uniform light slots)".to_string(),
            Some(Culling::Brute) => {
                "many lights, brute force (every light per pixel, cut off per pixel)".into()
            }
            Some(Culling::Tiled) => format!(
                "many lights, tiled: a culling pass per {TILE_SIZE}x{TILE_SIZE} tile, then each pixel loops over its tile's lights"
            ),
        };
        let _ = writeln!(s, "  light mode: {mode}");
        let pixels = match (
            self.permutation.many,
            self.device_class.pixels_per_invocation(),
        ) {
            (Some(_), _) | (None, 1) => "1 pixel per invocation",
            (None, _) => "2 pixels per invocation side by side",
        };
        let cone = match self.device_class {
            super::features::DeviceClass::Cpu => "both spot-cone tests made and one selected",
            super::features::DeviceClass::Gpu => "a branch on each spot light's cutoff",
        };
        let masks = match (self.permutation.many, self.device_class) {
            (Some(Culling::Tiled), super::features::DeviceClass::Cpu) => {
                ", tile masks copied to shared memory"
            }
            (Some(Culling::Tiled), super::features::DeviceClass::Gpu) => {
                ", tile masks read from the tile buffer"
            }
            _ => "",
        };
        let _ = writeln!(
            s,
            "  shaped for a {}: {pixels}, {cone}{masks} (docs/gpu-compilers.md)",
            self.device_class.name()
        );
        let _ = writeln!(
            s,
            "  float controls declared: {} (docs/precision.md)",
            self.float_controls.name()
        );
        let texture = on_or_left_out(self.permutation.texture, "no textured mesh");
        let _ = writeln!(s, "  texture: {texture}");
        let materials = if self.layout.material_table {
            "a table indexed per pixel (materials are uniform per mesh)"
        } else {
            "per-pixel coefficients in the G-buffer"
        };
        let _ = writeln!(s, "  materials: {materials}");
    }

    /// The encodings and the G-buffer's attachments.
    fn explain_layout(&self, s: &mut String) {
        let names: Vec<String> = self
            .channels()
            .iter()
            .map(|c| format!("{} {:?}", c.name(), self.format(*c)))
            .collect();
        let _ = writeln!(s, "  encodings and math: {}", self.layout.variant.name());
        let _ = writeln!(
            s,
            "G-buffer: {} attachments ({}) = {} bytes per pixel (the general layout: 112)",
            names.len(),
            names.join(", "),
            self.gbuffer_bytes_per_pixel()
        );
        let read = match self.layout.read {
            super::features::GBufferRead::Sampled => {
                "sampled images (texelFetch, SHADER_READ_ONLY_OPTIMAL)"
            }
            super::features::GBufferRead::Storage => "storage images (imageLoad, GENERAL)",
        };
        let _ = writeln!(s, "G-buffer read by the lighting pass: {read}");
    }
}
