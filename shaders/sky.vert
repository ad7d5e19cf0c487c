#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"

// One full-screen triangle per view (instance = view), drawn at the far plane.
uniform int u_view_offset;
out vec2 v_ndc;
flat out int v_view;

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    v_ndc = p;
    v_view = gl_InstanceID + u_view_offset;
    gl_Position = vec4(p, 1.0, 1.0);
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = views[v_view].info.x;
#endif
}
