#version 450
#include "common.glsl"
#include "lighting.glsl"

layout(binding = 6) uniform sampler2DArray u_textures;

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_color;
flat in int v_object;
flat in int v_view;

out vec4 f_color;

void main() {
    ObjectData o = objects[v_object];
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec3 albedo = v_color;
    if (o.material.z >= 0.0) {
        albedo *= texture(u_textures, vec3(v_uv, o.material.z)).rgb;
    }
    vec3 c = shade(albedo, n, v_world, views[v_view].eye.xyz, o.material.x, o.material.y);
    f_color = vec4(c, 1.0);
}
