// Shared declarations: per-view and per-mirror data live in shader storage
// buffers so one instanced draw covers every object in every view of a pass
// (instance = (row, view)); what scene.vert needs per object and per view
// comes as instanced vertex attributes instead (#include <instance>,
// engine/gl/packing.py), which llvmpipe fetches once per instance.

// ViewData, MirrorData: generated from the one table the Python packing uses
// too (engine/gl/packing.py LAYOUTS), so the two cannot drift.
#include <std430>

layout(std430, binding = SSBO_VIEWS) readonly buffer Views { ViewData views[]; };
layout(std430, binding = SSBO_MIRRORS) readonly buffer Mirrors { MirrorData mirrors[]; };

// Clip distances 1-4 of a view's window (ViewData.window: x0, y0, x1, y1 in
// NDC) at a clip-space position: the half-spaces of the window's four planes
// through the eye, written in clip space, where they need four numbers, not
// sixteen (packing.window_ndc). Every program drawing into a window uses this,
// so a capture's clear and what is drawn after it cut the same pixels.
vec4 window_distances(vec4 pos, vec4 window) {
    return vec4(pos.x - window.x * pos.w, window.z * pos.w - pos.x,
                pos.y - window.y * pos.w, window.w * pos.w - pos.y);
}
