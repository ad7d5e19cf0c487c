// The level's room box, shaded as the scene program shades its mesh: a depth
// mirror's fill where the capture point did not see the wall a reflected ray
// meets (behind an object, parallax.glsl). The cube holds nothing of that
// wall, but the wall is known: its colour, texture and the lights, so it is
// drawn here instead of guessed from texels beside it. Lit through the
// uniforms of lighting.glsl (no baked lights: a mirror program is not remade
// when a light moves). The faces' texture axes come from the room mesh's own
// table (engine/assets/primitives.py room_faces), indexed 2 * axis + (max side).
#include <room_faces>
#include "lighting.glsl"

layout(binding = UNIT_TEXTURES) uniform sampler2DArray u_textures;  // the scene's (scene.frag)
uniform vec3 u_room_min;
uniform vec3 u_room_max;
uniform vec3 u_room_color[6];  // the walls' colours, room_faces order
uniform vec4 u_room_material;  // specular, shininess, texture layer (-1 none), uv scale
uniform bool u_room_ceiling;

// The colour of the room's wall at p (on the box), seen along d (unit) from
// the mirror; px, py: p's screen derivatives (the texture's footprint, taken
// where p is smooth, outside any branch). Alpha 0: p is on the open top of a
// room without a ceiling (the sky is there).
vec4 room_shade(vec3 p, vec3 px, vec3 py, vec3 d) {
    vec3 c = 0.5 * (u_room_min + u_room_max);
    vec3 r = abs(p - c) / (0.5 * (u_room_max - u_room_min));
    int axis = r.x >= r.y && r.x >= r.z ? 0 : (r.y >= r.z ? 1 : 2);
    int top = p[axis] > c[axis] ? 1 : 0;
    int face = 2 * axis + top;
    if (axis == 1 && top == 1 && !u_room_ceiling) return vec4(0.0);
    vec3 albedo = u_room_color[face];
    if (u_room_material.z >= 0.0) {
        vec3 u = k_room_u[face] * u_room_material.w, v = k_room_v[face] * u_room_material.w;
        vec3 uvl = vec3(dot(p, u), dot(p, v), u_room_material.z);
        albedo *= textureGrad(u_textures, uvl, vec2(dot(px, u), dot(px, v)),
                              vec2(dot(py, u), dot(py, v))).rgb;
    }
    vec3 n = vec3(0.0);
    n[axis] = top == 1 ? -1.0 : 1.0;  // inward, as the room mesh's normals
    return vec4(shade(albedo, n, p, p - d, u_room_material.x, u_room_material.y), 1.0);
}
