// Shared declarations: per-object, per-view and per-mirror data live in
// shader storage buffers so one instanced draw covers every object in every
// view of a pass (instance = (row, view)).

struct ObjectData {
    mat4 model;
    mat4 normal;     // inverse-transpose of the model's 3x3, in a mat4 for alignment
    vec4 color;      // rgb, 1
    vec4 material;   // specular, shininess, texture layer (-1: none), uv scale
};

struct ViewData {
    mat4 view_proj;
    mat4 inv_view_proj;
    mat4 view;
    vec4 eye;        // xyz
    vec4 clip;       // plane; dot(p, xyz) + w < 0 is clipped (planar reflections)
    vec4 cone[4];    // planes: the window of a cube face a layered capture renders
    ivec4 info;      // layer, excluded mirror, -, -
};

struct MirrorData {
    vec4 center;     // xyz, kind (0 static, 1 dynamic, 2 recursive, 3 planar)
    vec4 normal;     // xyz, slot (cube / planar layer)
    vec4 right;      // unit xyz, half width
    vec4 up;         // unit xyz, half height
    vec4 box_center; // xyz, parallax enabled
    vec4 box_half;   // xyz
    vec4 box_x;      // box axes in world space
    vec4 box_y;
    vec4 box_z;
    vec4 bump;       // amplitude, frequency u, frequency v, phase
    vec4 tint;       // rgb, reflectance
};

layout(std430, binding = 0) readonly buffer Objects { ObjectData objects[]; };
layout(std430, binding = 1) readonly buffer Views { ViewData views[]; };
layout(std430, binding = 2) readonly buffer Mirrors { MirrorData mirrors[]; };
