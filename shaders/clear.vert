#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"

out float gl_ClipDistance[5];  // 1-4: the window of the face (0 unused)

// Clears the window of each cube face a layered capture renders: one
// full-screen triangle per view at the far plane, cut to the window by the
// same clip planes as the scene, depth test off. A glClear would wipe every
// layer of the pool whole.
uniform int u_view_offset;

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    ViewData v = views[gl_InstanceID + u_view_offset];
    gl_Position = vec4(p, 1.0, 1.0);  // depth 1.0, as a clear would write
    gl_ClipDistance[0] = 1.0;
    vec4 cut = window_distances(gl_Position, v.window);
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = cut[k];
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = v.info.x;
#endif
}
