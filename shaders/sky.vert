#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"

out float gl_ClipDistance[5];  // 0: a planar mirror's plane, 1-4: a capture's window

// One full-screen triangle per view (instance = view), drawn at the far plane.
uniform int u_view_offset;
// The direction to the far plane is affine in NDC (w is the same all over the
// far plane of a perspective view), so it is interpolated, not computed per pixel.
out vec3 v_dir;

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    int view = gl_InstanceID + u_view_offset;
    ViewData v = views[view];
    gl_Position = vec4(p, 1.0, 1.0);
    vec4 world = v.inv_view_proj * gl_Position;
    v_dir = world.xyz / world.w - v.eye.xyz;
    gl_ClipDistance[0] = 1.0;  // the sky lies at infinity, never behind a planar mirror
    vec4 cut = window_distances(gl_Position, v.window);
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = cut[k];
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = v.info.x;
#endif
}
