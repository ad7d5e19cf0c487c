#version 450
#extension GL_ARB_shader_viewport_layer_array : enable
#include "common.glsl"
#ifdef VERTEX_LIT
// Lit per vertex (the backend picks this variant for flat-shaded meshes when the
// scene has only directional lights and nothing shines): the light then depends
// on the normal alone, which is the same at a flat triangle's three corners, so
// lighting the corners is lighting every pixel, and the fragment shader only
// writes the colour (on llvmpipe, 0.95-0.98 of the bench room's frame).
#include "lighting.glsl"
#endif

out float gl_ClipDistance[5];  // 0: a planar mirror's plane, 1-4: a capture's window

in vec3 in_pos;
in vec3 in_normal;
in vec2 in_uv;
in vec3 in_color;
#include <instance>

#ifndef VERTEX_LIT
out vec3 v_world;
out vec3 v_normal;
flat out vec3 v_eye;
#endif
out vec2 v_uv;
out vec3 v_color;  // VERTEX_LIT: the lit colour
flat out vec4 v_material;  // per object, handed over flat: an SSBO read per
                           // fragment costs a CPU rasteriser a gather per pixel

void main() {
#ifdef ONE_VIEW  // a pass of one view: at a constant index llvmpipe loads it once per
    ViewData v = views[0];  // batch of vertices; at the instance's, vertex by vertex
#else
    ViewData v = views[in_inst.y];
#endif
    mat4 model = mat4(vec4(in_model0, 0.0), vec4(in_model1, 0.0), vec4(in_model2, 0.0),
                      vec4(in_model3, 1.0));
    vec4 world = model * vec4(in_pos, 1.0);
    vec3 normal = mat3(in_nmat0, in_nmat1, in_nmat2) * in_normal;
    v_uv = in_uv * in_obj_material.w;
    v_material = in_obj_material;
#ifdef VERTEX_LIT  // specular 0 (SPECULAR is 0): shade is linear in the albedo,
    // so a texture can still multiply the interpolated result
    v_color = shade(in_color * in_obj_color.rgb, normalize(normal), world.xyz, v.eye.xyz, 0.0, 1.0);
#else
    v_world = world.xyz;
    v_normal = normal;
    v_color = in_color * in_obj_color.rgb;
    v_eye = v.eye.xyz;
#endif
    gl_Position = v.view_proj * world;
    gl_ClipDistance[0] = dot(world.xyz, v.clip.xyz) + v.clip.w;
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = dot(world, v.cone[k]);
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = v.info.x;
#endif
}
