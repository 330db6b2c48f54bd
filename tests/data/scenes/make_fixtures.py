#!/usr/bin/env python3
"""Writes the small hand-made glTF fixtures of tests/scene/scene_file.rs and
tests/scene/gltf_samples.rs. Run from this folder; the outputs are committed."""
import base64, json, struct

def quad_bytes():
    # A 2x2 quad in the XZ plane at y = 0, facing +Y: positions, normals,
    # texcoords (VEC2 float), u16 indices.
    pos = [(-1, 0, 1), (1, 0, 1), (-1, 0, -1), (1, 0, -1)]
    nrm = [(0, 1, 0)] * 4
    uv = [(0, 1), (1, 1), (0, 0), (1, 0)]
    idx = [0, 1, 3, 0, 3, 2]
    b = b"".join(struct.pack("<3f", *p) for p in pos)
    b += b"".join(struct.pack("<3f", *n) for n in nrm)
    b += b"".join(struct.pack("<2f", *t) for t in uv)
    b += struct.pack("<6H", *idx)
    return b

QUAD = quad_bytes()  # 48 + 48 + 32 + 12 = 140 bytes

def views_and_accessors():
    views = [
        {"buffer": 0, "byteOffset": 0, "byteLength": 48},
        {"buffer": 0, "byteOffset": 48, "byteLength": 48},
        {"buffer": 0, "byteOffset": 96, "byteLength": 32},
        {"buffer": 0, "byteOffset": 128, "byteLength": 12},
    ]
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1]},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
    ]
    return views, accessors

def write(name, doc):
    with open(name, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")

def quad_gltf():
    """quad.gltf + quad.bin: two instances of a quad with two named materials
    (KHR_materials_specular, emissive strength, extras), two KHR lights."""
    with open("quad.bin", "wb") as f:
        f.write(QUAD)
    views, accessors = views_and_accessors()
    prim = {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}
    write("quad.gltf", {
        "asset": {"version": "2.0", "generator": "make_fixtures.py"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_specular", "KHR_materials_emissive_strength"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1, 0.5, 0.25], "intensity": 2, "name": "Bulb"},
            {"type": "directional", "color": [1, 1, 1], "intensity": 0.5, "name": "Sun"},
        ]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2, 3]}],
        "nodes": [
            {"name": "FloorNode", "mesh": 0},
            {"name": "WallNode", "mesh": 1, "translation": [0, 1, -1], "rotation": [0.7071067811865476, 0, 0, 0.7071067811865476]},
            {"name": "BulbNode", "translation": [0, 2, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            # Rotated -90 degrees about X: the light's -Z points down (-Y).
            {"name": "SunNode", "rotation": [-0.7071067811865476, 0, 0, 0.7071067811865476],
             "extensions": {"KHR_lights_punctual": {"light": 1}}},
        ],
        "meshes": [
            {"name": "Floor", "primitives": [dict(prim, material=0)]},
            {"name": "Wall", "primitives": [dict(prim, material=1)]},
        ],
        "materials": [
            {"name": "Floor",
             "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 0.125, 0.75], "roughnessFactor": 0.5},
             "emissiveFactor": [0.1, 0.2, 0.0],
             "extensions": {
                 "KHR_materials_emissive_strength": {"emissiveStrength": 3.0},
                 "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.5, 0.25]},
             }},
            {"name": "Wall", "doubleSided": True,
             "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0]},
             "extras": {"specular": [0.25, 0.5, 0.75], "shininess": 200, "other_app": "ignored"}},
        ],
        "buffers": [{"uri": "quad.bin", "byteLength": len(QUAD)}],
        "bufferViews": views,
        "accessors": accessors,
    })

def embedded(name, prim_extra=None, attributes=None, materials=None, textures=None, extra=None, indices=True, data=QUAD, uri=None):
    views, accessors = views_and_accessors()
    prim = {"attributes": attributes or {"POSITION": 0, "NORMAL": 1}}
    if indices:
        prim["indices"] = 3
    prim.update(prim_extra or {})
    doc = {
        "asset": {"version": "2.0", "generator": "make_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0, 0, -5]}],
        "meshes": [{"primitives": [prim]}],
        "buffers": [{"uri": uri or "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
                     "byteLength": len(data)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    if materials is not None:
        doc["materials"] = materials
    if textures is not None:
        doc["textures"] = textures
    doc.update(extra or {})
    write(name, doc)

quad_gltf()
# plain.gltf: one quad 5 units down -Z, no material, no lights, no camera.
embedded("plain.gltf")
# strip.gltf: the four quad vertices as a TRIANGLE_STRIP without indices.
embedded("strip.gltf", prim_extra={"mode": 5}, indices=False)
# points.gltf: POINTS mode, which is not supported.
embedded("points.gltf", prim_extra={"mode": 0})
# notex.gltf: a baseColorTexture whose texture has no image source.
embedded("notex.gltf", prim_extra={"material": 0},
         attributes={"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
         materials=[{"name": "NoImage", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
         textures=[{}])
# badextras.gltf: a negative extras.shininess.
embedded("badextras.gltf", prim_extra={"material": 0},
         materials=[{"name": "Bad", "extras": {"shininess": -1}}])
# ninelights.gltf: nine point lights (GL mode has eight).
embedded("ninelights.gltf", extra={
    "extensionsUsed": ["KHR_lights_punctual"],
    "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point"} for _ in range(9)]}},
    "scenes": [{"nodes": [0] + list(range(1, 10))}],
    "nodes": [{"mesh": 0}] + [{"translation": [i, 1, 0], "extensions": {"KHR_lights_punctual": {"light": i}}} for i in range(9)],
})
# missingbin.gltf: the buffer's .bin file does not exist.
embedded("missingbin.gltf", uri="missing.bin")
# badindex.gltf: index 7 with 4 vertices.
embedded("badindex.gltf", data=QUAD[:128] + struct.pack("<6H", 0, 1, 7, 0, 3, 2))
# nan.gltf: the second position's y is NaN.
embedded("nan.gltf", data=QUAD[:16] + struct.pack("<f", float("nan")) + QUAD[20:])
# notexcoord.gltf: a textured material on a primitive without TEXCOORD_0.
PNG_1x1 = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==")
embedded("notexcoord.gltf", prim_extra={"material": 0},
         materials=[{"name": "Textured", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
         textures=[{"source": 0}],
         extra={"images": [{"uri": "data:image/png;base64," + base64.b64encode(PNG_1x1).decode()}]})
