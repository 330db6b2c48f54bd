// The visible face's material, from the material table (pipelines whose
// G-buffer stores a material index per pixel). Texel layout per material pair:
// front ambient, diffuse, specular, emission, (shininess, 0, 0, 0), then the
// same for the back face.
layout(set = 0, binding = BINDING_SHADE_MATERIALS) uniform samplerBuffer material_table;

void table_material(uint index, bool use_back, inout Surface s) {
    int base = int(index * MATERIAL_TABLE_TEXELS) + (use_back ? int(MATERIAL_TABLE_TEXELS / 2u) : 0);
    s.ambient = texelFetch(material_table, base);
    s.diffuse = texelFetch(material_table, base + 1);
    s.specular = texelFetch(material_table, base + 2);
    s.emission = texelFetch(material_table, base + 3);
    s.shininess = texelFetch(material_table, base + 4).x;
}
