#version 450
#include "common.glsl"
#include "parallax.glsl"

layout(binding = 1) uniform samplerCubeArray u_dynamic;
layout(binding = 2) uniform samplerCubeArray u_rec0;
layout(binding = 3) uniform samplerCubeArray u_rec1;
layout(binding = 4) uniform sampler2DArray u_planar;
layout(binding = 5) uniform samplerCube u_sky;
uniform vec2 u_viewport;
uniform bool u_has_sky;
uniform vec3 u_back_color;
uniform vec3 u_clear_color;

in vec3 v_world;
in vec2 v_local;
flat in int v_mirror;
flat in int v_view;
flat in int v_source;
out vec4 f_color;


// The funhouse normal: tilted by sines of the position on the mirror
// (frequency in radians per metre along its width and height).
vec3 bumped_normal(MirrorData m) {
    vec3 n = m.normal.xyz;
    if (m.bump.x <= 0.0) return n;
    float du = m.bump.x * sin(m.bump.y * v_local.x + m.bump.w);
    float dv = m.bump.x * sin(m.bump.z * v_local.y + m.bump.w * 0.7);
    return normalize(n + du * m.right.xyz + dv * m.up.xyz);
}

void main() {
    MirrorData m = mirrors[v_mirror];
    ViewData v = views[v_view];
    if (!gl_FrontFacing) {  // the back of a mirror is not reflective
        f_color = vec4(u_back_color, 1.0);
        return;
    }
    vec3 n = bumped_normal(m);
    vec3 i = normalize(v_world - v.eye.xyz);
    vec3 r = reflect(i, n);
    vec3 dir = r;
    if (m.box_center.w > 0.5) {
        dir = parallax_direction(v_world, r, m.center.xyz, m.box_center.xyz, m.box_half.xyz,
                                 m.box_x.xyz, m.box_y.xyz, m.box_z.xyz);
    }
    float layer = m.normal.w;
    vec3 c;
    if (v_source == 1) c = texture(u_dynamic, vec4(dir, layer)).rgb;
    else if (v_source == 2) c = texture(u_rec0, vec4(dir, layer)).rgb;
    else if (v_source == 3) c = texture(u_rec1, vec4(dir, layer)).rgb;
    else if (v_source == 4) {
        vec2 uv = gl_FragCoord.xy / u_viewport;
        vec3 dn = mat3(v.view) * (n - m.normal.xyz);  // bump shifts the image
        c = texture(u_planar, vec3(uv + dn.xy * 0.5, layer)).rgb;
    }
    else c = u_has_sky ? texture(u_sky, r).rgb : u_clear_color;
    f_color = vec4(c * m.tint.rgb * m.tint.w, 1.0);
}
