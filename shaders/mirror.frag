#version 450
#include "parallax.glsl"
#ifdef ROOM_FILL  // depth mirrors in a level's room box (engine/gl/backend.py)
#include "room.glsl"
#endif

layout(binding = UNIT_DYNAMIC) uniform samplerCubeArray u_dynamic;
layout(binding = UNIT_REC0) uniform samplerCubeArray u_rec0;
layout(binding = UNIT_REC1) uniform samplerCubeArray u_rec1;
layout(binding = UNIT_PLANAR) uniform sampler2DArray u_planar;
layout(binding = UNIT_SKY) uniform samplerCube u_sky;
// The captures' depth buffers: what each texel shows, how far (depth parallax).
layout(binding = UNIT_DYNAMIC_DEPTH) uniform samplerCubeArray u_dynamic_depth;
layout(binding = UNIT_REC0_DEPTH) uniform samplerCubeArray u_rec0_depth;
layout(binding = UNIT_REC1_DEPTH) uniform samplerCubeArray u_rec1_depth;
uniform vec2 u_viewport;
uniform bool u_has_sky;
uniform vec3 u_back_color;
uniform vec3 u_clear_color;

// Per-mirror data arrives flat from mirror.vert (no storage-buffer reads here).
in vec3 v_world;
in vec3 v_reflect;
in vec2 v_local;
flat in int v_source;
flat in vec4 v_normal;
flat in vec3 v_eye;
flat in vec3 v_tint;
flat in vec4 v_bump;
flat in vec3 v_right;
flat in vec3 v_up;
flat in vec4 v_capture;
flat in vec3 v_box_center;
flat in vec3 v_box_half;
flat in mat3 v_box_axes;
flat in vec3 v_view_x;
flat in vec3 v_view_y;
#ifndef MIRROR_CURVED
#define MIRROR_CURVED 0
#endif
#if MIRROR_CURVED
in vec3 v_surface;  // a curved mirror's normal, interpolated over its mesh
#endif
out vec4 f_color;


// Programs per kind of mirror (engine/gl/backend.py): MIRROR_BUMP 0 and
// MIRROR_PARALLAX 0 leave out the bump and the box code, and the inputs only
// they read; a CPU rasteriser pays for both on every pixel, taken or not.
// MIRROR_PARALLAX 2 marches the capture's depths (only where the source is a
// live cube: MIRROR_SOURCE SOURCE_DYNAMIC, _REC0, _REC1), falling back to the box.
// (KIND_* and SOURCE_* come from engine/render/frame.py: engine/gl/shaders.py.)
#ifndef MIRROR_BUMP
#define MIRROR_BUMP 1
#endif
#ifndef MIRROR_PARALLAX
#define MIRROR_PARALLAX 1
#endif
// The cubes carry mip chains; the level comes from the pixel's footprint.
// MIRROR_LOD0 1: a mirror captured only in windows reads level 0 (its coarser
// levels average in texels outside the windows, which nobody drew).
#ifndef MIRROR_LOD0
#define MIRROR_LOD0 0
#endif
#if MIRROR_LOD0
#define CUBE_LOOKUP(s, d) textureLod(s, vec4(d, layer), 0.0)
#else
#define CUBE_LOOKUP(s, d) texture(s, vec4(d, layer))
#endif
#if MIRROR_PARALLAX == 2 && defined(MIRROR_SOURCE)
#if MIRROR_SOURCE == SOURCE_DYNAMIC
#define DEPTH_CUBE u_dynamic_depth
#define COLOR_CUBE u_dynamic
#elif MIRROR_SOURCE == SOURCE_REC0
#define DEPTH_CUBE u_rec0_depth
#define COLOR_CUBE u_rec0
#elif MIRROR_SOURCE == SOURCE_REC1
#define DEPTH_CUBE u_rec1_depth
#define COLOR_CUBE u_rec1
#endif
#endif

// The funhouse normal: tilted by sines of the position on the mirror
// (frequency in radians per metre along its width and height).
vec3 bumped_normal() {
#if MIRROR_CURVED
    vec3 n = normalize(v_surface);  // MIRROR_CURVED: the curve's normal at this pixel
#else
    vec3 n = v_normal.xyz;
#endif
#if MIRROR_BUMP
    if (v_bump.x <= 0.0) return n;
    float du = v_bump.x * sin(v_bump.y * v_local.x + v_bump.w);
    float dv = v_bump.x * sin(v_bump.z * v_local.y + v_bump.w * 0.7);
    return normalize(n + du * v_right + dv * v_up);
#else
    return n;
#endif
}

void main() {
    if (!gl_FrontFacing) {  // the back of a mirror is not reflective
        f_color = vec4(u_back_color, 1.0);
        return;
    }
    vec3 n = bumped_normal();
#if MIRROR_BUMP || MIRROR_PARALLAX || MIRROR_CURVED
    vec3 r = reflect(normalize(v_world - v_eye), n);
#else
    // A flat mirror: the vertex shader's reflected ray, interpolated. It is
    // affine in the position, so interpolation gives it exactly, and a cube
    // lookup needs no unit vector: no per-pixel normalize or reflect.
    vec3 r = v_reflect;
#endif
    vec3 dir = r;
    float layer = v_normal.w;
#ifdef DEPTH_CUBE
    float t_box = box_exit_t(v_world, r, v_box_center, v_box_half, v_box_axes[0],
                             v_box_axes[1], v_box_axes[2]);
    vec3 box = v_world + r * t_box - v_capture.xyz;
    bool unseen;
    dir = depth_direction(DEPTH_CUBE, layer, v_world, r, v_capture.xyz, t_box, v_box_center,
                          v_box_half, v_box_axes[0], v_box_axes[1], v_box_axes[2], unseen);
#ifdef ROOM_FILL
    // Where the capture saw neither the ray's hit nor its wall, the wall is
    // shaded here (room.glsl); its texture's footprint from the box point's
    // derivatives, smooth across the silhouettes where the march jumps.
    vec3 wall = box + v_capture.xyz;
    vec3 wall_x = dFdx(wall), wall_y = dFdy(wall);
    if (unseen) {
        vec4 w = room_shade(wall, wall_x, wall_y, normalize(r));
        vec3 sky = u_has_sky ? texture(u_sky, r).rgb : u_clear_color;
        f_color = vec4((w.a > 0.0 ? w.rgb : sky) * v_tint, 1.0);
        return;
    }
#endif
#if MIRROR_LOD0
    f_color = vec4(textureLod(COLOR_CUBE, vec4(dir, layer), 0.0).rgb * v_tint, 1.0);
    return;
#else
    // The level of detail from the pixel's footprint: the derivatives of the
    // marched direction, except across a silhouette (where it jumps), whose
    // pixels take the box direction's (smooth) footprint instead.
    vec3 u = normalize(dir), ub = normalize(box);
    vec3 gx = dFdx(u), gy = dFdy(u), bx = dFdx(ub), by = dFdy(ub);
    if (dot(gx, gx) > 4.0 * dot(bx, bx) + 1e-12) gx = bx;
    if (dot(gy, gy) > 4.0 * dot(by, by) + 1e-12) gy = by;
    f_color = vec4(textureGrad(COLOR_CUBE, vec4(u, layer), gx, gy).rgb * v_tint, 1.0);
    return;
#endif
#elif MIRROR_PARALLAX
    if (v_capture.w > 0.5) {
        dir = parallax_direction(v_world, r, v_capture.xyz, v_box_center, v_box_half,
                                 v_box_axes[0], v_box_axes[1], v_box_axes[2]);
    }
#endif
#ifdef MIRROR_SOURCE
    const int source = MIRROR_SOURCE;  // this program's (the dead branches fold away)
#else
    int source = v_source;
#endif
    vec3 c;
    if (source == SOURCE_DYNAMIC) c = CUBE_LOOKUP(u_dynamic, dir).rgb;
    else if (source == SOURCE_REC0) c = CUBE_LOOKUP(u_rec0, dir).rgb;
    else if (source == SOURCE_REC1) c = CUBE_LOOKUP(u_rec1, dir).rgb;
    else if (source == SOURCE_PLANAR) {
        vec2 uv = gl_FragCoord.xy / u_viewport;
        vec3 dn = n - v_normal.xyz;  // the bump shifts the image
        c = texture(u_planar, vec3(uv + vec2(dot(v_view_x, dn), dot(v_view_y, dn)) * 0.5, layer)).rgb;
    }
    else c = u_has_sky ? texture(u_sky, r).rgb : u_clear_color;
    f_color = vec4(c * v_tint, 1.0);
}
