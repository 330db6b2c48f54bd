//! The Rust twins in `src/gpu_types.rs` must have the member offsets that the
//! compiled shaders use: read the `Offset` decorations straight from the
//! SPIR-V that `build.rs` wrote and compare with `offset_of!`.
use std::collections::HashMap;
use std::mem::offset_of;

use deferlight::gpu_types::*;

const SHADE: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/shade.comp.spv"));
const FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.frag.spv"));
const VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/gbuffer.vert.spv"));

const OP_NAME: u32 = 5;
const OP_MEMBER_NAME: u32 = 6;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_OFFSET: u32 = 35;

/// struct name -> member name -> every offset seen (one per struct instance).
fn member_offsets(spv: &[u8]) -> HashMap<String, HashMap<String, Vec<u32>>> {
    let words: Vec<u32> = spv
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    let string = |ws: &[u32]| -> String {
        let bytes: Vec<u8> = ws
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .take_while(|&b| b != 0)
            .collect();
        String::from_utf8(bytes).expect("utf8 name")
    };
    let (mut names, mut members, mut offsets) = (HashMap::new(), HashMap::new(), Vec::new());
    let mut i = 5;
    while i < words.len() {
        let (count, op) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        let ins = &words[i..i + count];
        match op {
            OP_NAME => {
                names.insert(ins[1], string(&ins[2..]));
            }
            OP_MEMBER_NAME => {
                members.insert((ins[1], ins[2]), string(&ins[3..]));
            }
            OP_MEMBER_DECORATE if ins[3] == DECORATION_OFFSET => {
                offsets.push((ins[1], ins[2], ins[4]))
            }
            _ => {}
        }
        i += count;
    }
    let mut out: HashMap<String, HashMap<String, Vec<u32>>> = HashMap::new();
    for (ty, member, offset) in offsets {
        let (Some(s), Some(m)) = (names.get(&ty), members.get(&(ty, member))) else {
            continue;
        };
        out.entry(s.clone())
            .or_default()
            .entry(m.clone())
            .or_default()
            .push(offset);
    }
    out
}

fn check(spv: &[u8], name: &str, expected: &[(&str, usize)]) {
    let all = member_offsets(spv);
    let found = all
        .get(name)
        .unwrap_or_else(|| panic!("struct {name} not in SPIR-V (have {:?})", all.keys()));
    for (member, offset) in expected {
        let seen = found
            .get(*member)
            .unwrap_or_else(|| panic!("{name}.{member} not in SPIR-V"));
        assert!(
            seen.iter().all(|&o| o as usize == *offset),
            "{name}.{member}: SPIR-V {seen:?}, Rust {offset}"
        );
    }
    assert_eq!(
        found.len(),
        expected.len(),
        "{name}: member count differs: {:?}",
        found.keys()
    );
}

#[test]
fn light_and_globals_offsets_match_the_lighting_shader() {
    check(
        SHADE,
        "GpuLight",
        &[
            ("ambient", offset_of!(GpuLight, ambient)),
            ("diffuse", offset_of!(GpuLight, diffuse)),
            ("specular", offset_of!(GpuLight, specular)),
            ("position", offset_of!(GpuLight, position)),
            ("spot_direction", offset_of!(GpuLight, spot_direction)),
            ("attenuation", offset_of!(GpuLight, attenuation)),
            ("spot", offset_of!(GpuLight, spot)),
            ("flap_min", offset_of!(GpuLight, flap_min)),
            ("flap_max", offset_of!(GpuLight, flap_max)),
        ],
    );
    check(
        SHADE,
        "ShadeGlobals",
        &[
            ("scene_ambient", offset_of!(ShadeGlobals, scene_ambient)),
            ("background", offset_of!(ShadeGlobals, background)),
            ("fog_color", offset_of!(ShadeGlobals, fog_color)),
            ("fog_params", offset_of!(ShadeGlobals, fog_params)),
            ("model", offset_of!(ShadeGlobals, model)),
            ("fog_mode", offset_of!(ShadeGlobals, fog_mode)),
            ("many", offset_of!(ShadeGlobals, many)),
            ("ext", offset_of!(ShadeGlobals, ext)),
        ],
    );
    check(
        SHADE,
        "Uniforms",
        &[
            ("g", offset_of!(ShadeUniforms, globals)),
            ("lights", offset_of!(ShadeUniforms, lights)),
            ("inv_projection", offset_of!(ShadeUniforms, inv_projection)),
            ("eye_to_world", offset_of!(ShadeUniforms, eye_to_world)),
        ],
    );
}

#[test]
fn material_and_draw_offsets_match_the_gbuffer_shaders() {
    // The vertex stage reads the materials (and passes them flat).
    check(
        VERT,
        "GpuMaterial",
        &[
            ("ambient", offset_of!(GpuMaterial, ambient)),
            ("diffuse", offset_of!(GpuMaterial, diffuse)),
            ("specular", offset_of!(GpuMaterial, specular)),
            ("emission", offset_of!(GpuMaterial, emission)),
            ("params", offset_of!(GpuMaterial, params)),
        ],
    );
    check(
        VERT,
        "GpuMaterialPair",
        &[
            ("front", offset_of!(GpuMaterialPair, front)),
            ("back", offset_of!(GpuMaterialPair, back)),
        ],
    );
    check(
        VERT,
        "GbufGlobals",
        &[
            ("projection", offset_of!(GbufGlobals, projection)),
            ("flags", offset_of!(GbufGlobals, flags)),
        ],
    );
    for stage in [VERT, FRAG] {
        check(
            stage,
            "Draw",
            &[
                ("model_view", offset_of!(DrawConstants, model_view)),
                ("normal_matrix", offset_of!(DrawConstants, normal_matrix)),
                ("draw", offset_of!(DrawConstants, draw)),
            ],
        );
    }
}
