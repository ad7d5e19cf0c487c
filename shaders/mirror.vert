#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"

out float gl_ClipDistance[5];  // 0: the mirror plane, 1-4: the sampled cone

in vec2 in_corner;   // (-1..1, -1..1) on the unit quad
in ivec3 in_inst;    // (mirror row, view, what it samples)

out vec3 v_world;
out vec2 v_local;    // metres from the centre along right / up
flat out int v_mirror;
flat out int v_view;
flat out int v_source;

void main() {
    MirrorData m = mirrors[in_inst.x];
    ViewData v = views[in_inst.y];
    v_local = in_corner * vec2(m.right.w, m.up.w);
    vec3 world = m.center.xyz + m.right.xyz * v_local.x + m.up.xyz * v_local.y;
    v_world = world;
    v_mirror = in_inst.x;
    v_view = in_inst.y;
    v_source = in_inst.z;
    gl_Position = v.view_proj * vec4(world, 1.0);
    gl_ClipDistance[0] = dot(world, v.clip.xyz) + v.clip.w;
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = dot(vec4(world, 1.0), v.cone[k]);
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = v.info.x;
#endif
}
