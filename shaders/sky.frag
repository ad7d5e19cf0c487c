#version 450
#include "common.glsl"

layout(binding = 5) uniform samplerCube u_sky;
in vec2 v_ndc;
flat in int v_view;
out vec4 f_color;

void main() {
    ViewData v = views[v_view];
    vec4 far_point = v.inv_view_proj * vec4(v_ndc, 1.0, 1.0);
    vec3 dir = far_point.xyz / far_point.w - v.eye.xyz;
    f_color = vec4(texture(u_sky, dir).rgb, 1.0);
}
