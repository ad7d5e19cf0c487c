// Shared declarations: per-view and per-mirror data live in shader storage
// buffers so one instanced draw covers every object in every view of a pass
// (instance = (row, view)); what scene.vert needs per object comes as
// instanced vertex attributes (#include <instance>, engine/gl/packing.py).

// ViewData, MirrorData: generated from the one table the Python packing uses
// too (engine/gl/packing.py LAYOUTS), so the two cannot drift.
#include <std430>

layout(std430, binding = 1) readonly buffer Views { ViewData views[]; };
layout(std430, binding = 2) readonly buffer Mirrors { MirrorData mirrors[]; };
