#version 450
#include "common.glsl"
#ifndef VERTEX_LIT  // lit per vertex: see scene.vert
#include "lighting.glsl"
#endif

#ifndef TEXTURED
#define TEXTURED 1
#endif

layout(binding = UNIT_TEXTURES) uniform sampler2DArray u_textures;

#ifndef VERTEX_LIT
in vec3 v_world;
in vec3 v_normal;
flat in vec3 v_eye;
#endif
in vec2 v_uv;
in vec3 v_color;
flat in vec4 v_material;

out vec4 f_color;

void main() {
    vec3 albedo = v_color;
#if TEXTURED  // 0 in the programs of scenes without textures (see lighting.glsl)
    if (v_material.z >= 0.0) {
        albedo *= texture(u_textures, vec3(v_uv, v_material.z)).rgb;
    }
#endif
#ifdef VERTEX_LIT
    f_color = vec4(albedo, 1.0);
#else
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec3 c = shade(albedo, n, v_world, v_eye, v_material.x, v_material.y);
    f_color = vec4(c, 1.0);
#endif
}
