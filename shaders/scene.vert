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
    ViewData v = views[0];  // batch of vertices (the view's attributes go unread)
    mat4 view_proj = v.view_proj;
    vec4 window = v.window, clip = v.clip;
    vec3 eye = v.eye.xyz;
    int layer = v.info.x;
#else  // the instance's view, as instanced attributes (packing.VIEW_ATTRIBUTES)
    mat4 view_proj = mat4(in_view_proj0, in_view_proj1, in_view_proj2, in_view_proj3);
    vec4 window = in_window, clip = in_clip;
    vec3 eye = in_eye.xyz;
    int layer = int(in_eye.w);
#endif
    vec4 world = vec4(dot(in_model0, vec4(in_pos, 1.0)), dot(in_model1, vec4(in_pos, 1.0)),
                      dot(in_model2, vec4(in_pos, 1.0)), 1.0);
    // The normal matrix, the inverse transpose of the model's 3x3, up to its
    // determinant: its cofactors, signed so that a mirroring scale keeps the
    // normal's side (the normal is normalised where it is used).
    vec3 c0 = vec3(in_model0.x, in_model1.x, in_model2.x);
    vec3 c1 = vec3(in_model0.y, in_model1.y, in_model2.y);
    vec3 c2 = vec3(in_model0.z, in_model1.z, in_model2.z);
    vec3 x12 = cross(c1, c2);
    vec3 normal = mat3(x12, cross(c2, c0), cross(c0, c1)) * in_normal
                * (dot(c0, x12) < 0.0 ? -1.0 : 1.0);
    v_uv = in_uv * in_obj_material.w;
    v_material = in_obj_material;
#ifdef VERTEX_LIT  // specular 0 (SPECULAR is 0): shade is linear in the albedo,
    // so a texture can still multiply the interpolated result
    v_color = shade(in_color * in_obj_color.rgb, normalize(normal), world.xyz, eye, 0.0, 1.0);
#else
    v_world = world.xyz;
    v_normal = normal;
    v_color = in_color * in_obj_color.rgb;
    v_eye = eye;
#endif
    gl_Position = view_proj * world;
    gl_ClipDistance[0] = dot(world.xyz, clip.xyz) + clip.w;
    vec4 cut = window_distances(gl_Position, window);
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k + 1] = cut[k];
#ifdef GL_ARB_shader_viewport_layer_array
    gl_Layer = layer;
#endif
}
