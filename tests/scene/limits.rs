//! The size caps of `scene::limits`: each input past a cap is an error naming
//! the file and the field, found before the memory is allocated. The inputs
//! are small files that *declare* huge sizes (sparse accessors, sparse files,
//! image headers), so these tests allocate nothing large.

use std::path::{Path, PathBuf};

use deferlight::scene::{self, limits, LoadOverrides};

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("limits");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quad() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes/quad.gltf")
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A scene file naming the quad fixture, with `extra` top-level entries.
fn scene_file(name: &str, extra: &str) -> PathBuf {
    let gltf = serde_json::to_string(&quad().to_string_lossy()).unwrap();
    write(name, &format!("{{\"gltf\": {gltf}{extra}}}"))
}

/// Checks that `e` is a scene error naming `file` and `field` and saying
/// "limit" (or `word`).
fn assert_names(e: deferlight::Error, file: &str, field: &str, word: &str) {
    let msg = e.to_string();
    println!("{msg}");
    assert!(
        matches!(e, deferlight::Error::Scene { .. }),
        "not a scene error: {msg}"
    );
    assert!(msg.contains(file), "file {file} not named: {msg}");
    assert!(msg.contains(field), "field {field} not named: {msg}");
    assert!(msg.contains(word), "{word:?} not said: {msg}");
}

/// A 16-byte buffer of zeros: a u32 sparse index 0, then one f32 VEC3.
const BUFFER: &str = r#""buffers": [{"byteLength": 16, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAA=="}],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 4}, {"buffer": 0, "byteOffset": 4, "byteLength": 12}]"#;

/// A sparse accessor of `count` elements whose data is one substituted value.
fn sparse(count: u64, component: u32, ty: &str, values_view: u32) -> String {
    let minmax = if ty == "VEC3" {
        r#", "min": [0, 0, 0], "max": [0, 0, 0]"#
    } else {
        ""
    };
    format!(
        r#"{{"componentType": {component}, "type": "{ty}", "count": {count}{minmax},
          "sparse": {{"count": 1, "indices": {{"bufferView": 0, "componentType": 5125}},
                      "values": {{"bufferView": {values_view}}}}}}}"#
    )
}

/// A glTF whose mesh 0 has the given primitive and accessors, on `nodes` nodes.
fn gltf_with_mesh(name: &str, primitive: &str, accessors: &[String], nodes: usize) -> PathBuf {
    let node_list: Vec<String> = (0..nodes).map(|_| r#"{"mesh": 0}"#.to_string()).collect();
    let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    write(
        name,
        &format!(
            r#"{{"asset": {{"version": "2.0"}}, {BUFFER},
             "accessors": [{}], "meshes": [{{"primitives": [{primitive}]}}],
             "nodes": [{}], "scenes": [{{"nodes": [{}]}}], "scene": 0}}"#,
            accessors.join(", "),
            node_list.join(", "),
            roots.join(", ")
        ),
    )
}

/// A glTF with only nodes (no buffers), for the hierarchy caps.
fn gltf_with_nodes(name: &str, nodes: &[String], roots: &str) -> PathBuf {
    write(
        name,
        &format!(
            r#"{{"asset": {{"version": "2.0"}}, "nodes": [{}], "scenes": [{{"nodes": {roots}}}]}}"#,
            nodes.join(", ")
        ),
    )
}

// ---------------------------------------------------------------- resolution

#[test]
fn resolution_above_the_cap_in_a_scene_file_is_an_error() {
    let max = limits::MAX_RESOLUTION;
    let ok = scene_file("res_max.json", &format!(", \"resolution\": [{max}, {max}]"));
    let text = std::fs::read_to_string(&ok).unwrap();
    let spec = scene::parse_file(&text, &ok).expect("the cap itself is allowed");
    assert_eq!(spec.resolution, Some([max, max]));
    let p = scene_file(
        "res_big.json",
        &format!(", \"resolution\": [640, {}]", max + 1),
    );
    let e = scene::load(&p).expect_err("16385 pixels must be refused");
    assert_names(e, "res_big.json", "resolution[1]", "limit");
}

#[test]
fn resolution_override_above_the_cap_is_an_error() {
    let p = scene_file("res_override.json", "");
    let o = LoadOverrides {
        width: Some(limits::MAX_RESOLUTION + 1),
        height: None,
        ..Default::default()
    };
    let e = scene::load_with(&p, &o).expect_err("the override must be capped too");
    assert_names(e, "res_override.json", "resolution[0]", "limit");
}

#[test]
fn from_gltf_resolution_above_the_cap_is_an_error() {
    let e = scene::from_gltf(&quad(), [1, limits::MAX_RESOLUTION + 1]).expect_err("capped");
    assert_names(e, "quad.gltf", "resolution[1]", "limit");
}

#[test]
fn more_than_eight_lights_is_an_error() {
    let lights = ["{}"; limits::MAX_LIGHTS + 1].join(", ");
    let p = scene_file("nine_lights.json", &format!(", \"lights\": [{lights}]"));
    let e = scene::load(&p).expect_err("9 lights must be refused");
    assert_names(e, "nine_lights.json", "lights[8]", "at most 8");
}

// ---------------------------------------------------------------- mesh sizes

#[test]
fn vertices_over_all_instances_above_the_cap_are_an_error_before_reading() {
    // 2^21 declared vertices on each of 9 nodes: 9 × 2^21 > 2^24; 8 would fit.
    let n = (limits::MAX_VERTICES / 8) as u64;
    let acc = vec![sparse(n, 5126, "VEC3", 1)];
    let p = gltf_with_mesh(
        "many_instances.gltf",
        r#"{"attributes": {"POSITION": 0}}"#,
        &acc,
        9,
    );
    let e = scene::from_gltf(&p, [64, 64]).expect_err("over the vertex cap");
    assert_names(e, "many_instances.gltf", "nodes[8].mesh", "vertices");
}

#[test]
fn one_accessor_above_the_vertex_cap_is_an_error() {
    let acc = vec![sparse(limits::MAX_VERTICES as u64 + 1, 5126, "VEC3", 1)];
    let p = gltf_with_mesh(
        "big_position.gltf",
        r#"{"attributes": {"POSITION": 0}}"#,
        &acc,
        1,
    );
    let e = scene::from_gltf(&p, [64, 64]).expect_err("over the vertex cap");
    assert_names(e, "big_position.gltf", "nodes[0].mesh", "limit of 16777216");
}

#[test]
fn indices_above_the_cap_are_an_error() {
    let acc = vec![
        sparse(3, 5126, "VEC3", 1),
        sparse(3, 5126, "VEC3", 1),
        sparse(limits::MAX_INDICES as u64 + 1, 5125, "SCALAR", 0),
    ];
    let prim = r#"{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}"#;
    let p = gltf_with_mesh("big_indices.gltf", prim, &acc, 1);
    let e = scene::from_gltf(&p, [64, 64]).expect_err("over the index cap");
    assert_names(e, "big_indices.gltf", "nodes[0].mesh", "limit of 67108864");
}

#[test]
fn a_strip_that_expands_past_the_index_cap_is_an_error() {
    // 2^25 strip indices become 3 (2^25 - 2) > 2^26 list indices.
    let acc = vec![
        sparse(3, 5126, "VEC3", 1),
        sparse(3, 5126, "VEC3", 1),
        sparse(1 << 25, 5125, "SCALAR", 0),
    ];
    let prim = r#"{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "mode": 5}"#;
    let p = gltf_with_mesh("big_strip.gltf", prim, &acc, 1);
    let e = scene::from_gltf(&p, [64, 64]).expect_err("over the index cap");
    assert_names(e, "big_strip.gltf", "nodes[0].mesh", "list indices");
}

// ---------------------------------------------------------------- buffers and files

#[test]
fn buffer_byte_length_above_the_cap_is_an_error() {
    let text = format!(
        r#"{{"asset": {{"version": "2.0"}}, "buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,AAAA"}}]}}"#,
        limits::MAX_BUFFER_BYTES + 1
    );
    let p = write("big_buffer.gltf", &text);
    let e = scene::import_gltf(&p).expect_err("over the buffer cap");
    assert_names(e, "big_buffer.gltf", "buffers[0].byteLength", "1 GiB");
}

/// A sparse file of `len` bytes (no disk space, no memory).
fn sparse_file(name: &str, len: u64) -> PathBuf {
    let p = dir().join(name);
    std::fs::File::create(&p).unwrap().set_len(len).unwrap();
    p
}

#[test]
fn bin_file_above_the_cap_is_refused_before_reading() {
    sparse_file("huge.bin", limits::MAX_BUFFER_BYTES + 1);
    let p = write(
        "huge_bin.gltf",
        r#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 16, "uri": "huge.bin"}]}"#,
    );
    let e = scene::import_gltf(&p).expect_err("over the buffer cap");
    assert_names(e, "huge_bin.gltf", "buffers[0].uri", "above the limit");
}

#[cfg(unix)]
#[test]
fn a_device_as_a_buffer_is_refused() {
    let p = write(
        "dev_zero.gltf",
        r#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 16, "uri": "file:///dev/zero"}]}"#,
    );
    let e = scene::import_gltf(&p).expect_err("/dev/zero never ends");
    assert_names(e, "dev_zero.gltf", "buffers[0].uri", "not a regular file");
}

#[cfg(unix)]
#[test]
fn a_device_as_the_gltf_is_refused() {
    let p = write("dev_zero_scene.json", r#"{"gltf": "/dev/zero"}"#);
    let e = scene::load(&p).expect_err("/dev/zero never ends");
    assert_names(e, "dev_zero_scene.json", "gltf", "not a regular file");
}

#[test]
fn gltf_file_above_the_cap_is_refused_before_reading() {
    let p = sparse_file("huge.gltf", limits::MAX_GLTF_FILE_BYTES + 1);
    let e = scene::from_gltf(&p, [64, 64]).expect_err("over the glTF file cap");
    assert_names(e, "huge.gltf", "(file)", "above the limit");
}

#[test]
fn scene_file_above_the_cap_is_refused_before_reading() {
    let p = sparse_file("huge_scene.json", limits::MAX_SCENE_FILE_BYTES + 1);
    let e = scene::load(&p).expect_err("over the scene file cap");
    assert_names(e, "huge_scene.json", "(file)", "64 MiB");
}

// ---------------------------------------------------------------- images

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// The signature and IHDR chunk of a `w`×`h` RGBA8 PNG, then an empty IDAT
/// and IEND: a header that declares the size, with no pixel data.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (name, data) in [(b"IHDR", &ihdr[..]), (b"IDAT", &[]), (b"IEND", &[])] {
        let mut chunk = name.to_vec();
        chunk.extend_from_slice(data);
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    png
}

#[test]
fn image_dimensions_above_the_cap_are_an_error_before_decoding() {
    // Written as a file so the test needs no base64 encoder.
    std::fs::write(
        dir().join("wide.png"),
        png_header(limits::MAX_IMAGE_DIMENSION + 1, 1),
    )
    .unwrap();
    let p = write(
        "wide_image.gltf",
        r#"{"asset": {"version": "2.0"}, "images": [{"uri": "wide.png"}], "textures": [{"source": 0}],
           "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]}"#,
    );
    let e = scene::import_gltf(&p).expect_err("over the image cap");
    assert_names(e, "wide_image.gltf", "images[0]", "16385×1");
}

// ---------------------------------------------------------------- node hierarchy

fn chain(levels: usize) -> Vec<String> {
    (0..levels)
        .map(|i| {
            if i + 1 < levels {
                format!(r#"{{"children": [{}]}}"#, i + 1)
            } else {
                "{}".to_string()
            }
        })
        .collect()
}

#[test]
fn node_hierarchy_deeper_than_the_cap_is_an_error() {
    let ok = gltf_with_nodes("deep_ok.gltf", &chain(limits::MAX_NODE_DEPTH), "[0]");
    scene::import_gltf(&ok).expect("256 levels are allowed");
    let p = gltf_with_nodes("too_deep.gltf", &chain(limits::MAX_NODE_DEPTH + 1), "[0]");
    let e = scene::import_gltf(&p).expect_err("257 levels");
    assert_names(e, "too_deep.gltf", "nodes[256]", "more than 256 levels");
}

#[test]
fn a_node_that_is_its_own_ancestor_is_an_error() {
    let nodes = [r#"{"children": [1]}"#.into(), r#"{"children": [0]}"#.into()];
    let p = gltf_with_nodes("cycle.gltf", &nodes, "[0]");
    let e = scene::import_gltf(&p).expect_err("a cycle");
    assert_names(e, "cycle.gltf", "nodes[0]", "cycle");
    let p = gltf_with_nodes("self_cycle.gltf", &[r#"{"children": [0]}"#.into()], "[0]");
    let e = scene::import_gltf(&p).expect_err("a node as its own child");
    assert_names(e, "self_cycle.gltf", "nodes[0]", "cycle");
}

#[test]
fn nodes_shared_by_many_parents_stop_at_the_visit_cap() {
    // Each node lists the next twice: 2^40 visits without the cap.
    let nodes: Vec<String> = (0..40)
        .map(|i| format!(r#"{{"children": [{0}, {0}]}}"#, i + 1))
        .chain(["{}".to_string()])
        .collect();
    let p = gltf_with_nodes("node_bomb.gltf", &nodes, "[0]");
    let start = std::time::Instant::now();
    let e = scene::import_gltf(&p).expect_err("too many node visits");
    assert_names(e, "node_bomb.gltf", "nodes[", "1048576 nodes");
    assert!(start.elapsed().as_secs() < 20, "took {:?}", start.elapsed());
}
