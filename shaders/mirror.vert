#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"

out float gl_ClipDistance[5];  // 0: a planar mirror's plane, 1-4: a capture's window

#ifndef MIRROR_CURVED
#define MIRROR_CURVED 0
#endif
#if MIRROR_CURVED
// A curved mirror's mesh (engine/shapes.py), in the mirror's frame (right, up, normal).
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_surface;          // the surface's normal, interpolated (not unit)
#else
in vec2 in_corner;   // (-1..1, -1..1) on the unit quad
#endif
in ivec3 in_inst;    // (mirror row, view, what it samples)

// Everything the fragment shader needs is handed over here, flat: a storage
// buffer read per fragment costs a CPU rasteriser (llvmpipe) a gather per
// pixel, several times the price of the cube lookup itself.
out vec3 v_world;
out vec3 v_reflect;          // the eye's ray reflected in the (flat) mirror, not unit
out vec2 v_local;            // metres from the centre along right / up
flat out int v_source;
flat out vec4 v_normal;      // xyz, layer
flat out vec3 v_eye;
flat out vec3 v_tint;        // tint * reflectance
flat out vec4 v_bump;        // amplitude, frequency u, frequency v, phase
flat out vec3 v_right;
flat out vec3 v_up;
flat out vec4 v_capture;     // xyz: capture point, w: parallax box enabled
flat out vec3 v_box_center;
flat out vec3 v_box_half;
flat out mat3 v_box_axes;
flat out vec3 v_view_x;      // the first two rows of the view's rotation (planar bump)
flat out vec3 v_view_y;

void main() {
    MirrorData m = mirrors[in_inst.x];
    ViewData v = views[in_inst.y];
#if MIRROR_CURVED
    v_local = in_pos.xy;
    vec3 world = m.center.xyz + m.right.xyz * in_pos.x + m.up.xyz * in_pos.y
               + m.normal.xyz * in_pos.z;
    v_surface = m.right.xyz * in_normal.x + m.up.xyz * in_normal.y + m.normal.xyz * in_normal.z;
#else
    v_local = in_corner * vec2(m.right.w, m.up.w);
    vec3 world = m.center.xyz + m.right.xyz * v_local.x + m.up.xyz * v_local.y;
#endif
    v_world = world;
    v_reflect = reflect(world - v.eye.xyz, m.normal.xyz);
    v_source = in_inst.z;
    v_normal = m.normal;
    v_eye = v.eye.xyz;
    v_tint = m.tint.rgb * m.tint.w;
    v_bump = m.bump;
    v_right = m.right.xyz;
    v_up = m.up.xyz;
    v_capture = vec4(m.center.xyz, m.box_center.w);
    v_box_center = m.box_center.xyz;
    v_box_half = m.box_half.xyz;
    v_box_axes = mat3(m.box_x.xyz, m.box_y.xyz, m.box_z.xyz);
    mat3 rot = transpose(mat3(v.view));
    v_view_x = rot[0];
    v_view_y = rot[1];
    gl_Position = v.view_proj * vec4(world, 1.0);
    gl_ClipDistance[0] = dot(world, v.clip.xyz) + v.clip.w;
    vec4 cut = window_distances(gl_Position, v.window);
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = cut[k];
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = v.info.x;
#endif
}
