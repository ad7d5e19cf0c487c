// Forward lighting: ambient + per-light Lambert diffuse + Blinn-Phong specular.
// With specular 0 and one directional light this is exactly the bench room's
// albedo * (ambient + intensity * max(0, N.L)).
//
// The backend builds one program per scene light setup (gl/programs.py): the
// lights come directional first, then point lights, and DIRECTIONAL_LIGHTS,
// POINT_LIGHTS and SPECULAR say how many of each and whether any material
// shines. Loops of a constant count unroll; a loop over a uniform count, with
// a branch per light kind, cost a CPU rasteriser (llvmpipe runs every pixel
// through the masked loop) a quarter of the frame. Without the defines (the
// program checked on load) the loop runs over u_light_count. MAX_LIGHTS is the
// level format's (engine/level/schema.py), #defined by engine/gl/shaders.py.
//
// BAKED_LIGHTS (engine/gl/lights.py): the light values themselves are compiled
// in as constants (BAKED_AMBIENT, BAKED_LIGHT_VEC, BAKED_LIGHT_COL). llvmpipe
// fetches a uniform afresh for every block of pixels, and each vec3 of them
// measured several per cent of a full-screen pass; constants fold away.
uniform float u_ambient;
uniform int u_light_count;
uniform vec4 u_light_vec[MAX_LIGHTS];  // xyz: toward the light (w=0) or position (w=1)
uniform vec4 u_light_col[MAX_LIGHTS];  // rgb * intensity, range

#ifdef BAKED_LIGHTS
#define AMBIENT BAKED_AMBIENT
#endif
#ifdef BAKED_LIGHT_VEC  // (none without lights: the loops below then run no times)
const vec4 k_light_vec[] = BAKED_LIGHT_VEC;
const vec4 k_light_col[] = BAKED_LIGHT_COL;
#define LIGHT_VEC(i) k_light_vec[i]
#define LIGHT_COL(i) k_light_col[i]
#else
#define LIGHT_VEC(i) u_light_vec[i]
#define LIGHT_COL(i) u_light_col[i]
#endif
#ifndef AMBIENT
#define AMBIENT u_ambient
#endif

#ifndef SPECULAR
#define SPECULAR 1
#endif

// One light's share: l points toward the light, att its falloff.
vec3 light_term(vec3 albedo, vec3 n, vec3 l, vec3 rgb, float att, vec3 to_eye,
                float specular, float shininess) {
    float ndl = max(dot(n, l), 0.0);
    vec3 color = albedo * rgb * (ndl * att);
#if SPECULAR
    if (specular > 0.0 && ndl > 0.0) {
        vec3 h = normalize(l + to_eye);
        color += rgb * (specular * att * pow(max(dot(n, h), 0.0), shininess));
    }
#endif
    return color;
}

vec3 point_term(vec3 albedo, vec3 n, vec3 p, int i, vec3 to_eye, float specular,
                float shininess) {
    vec3 d = LIGHT_VEC(i).xyz - p;
    float dist = length(d);
    float f = clamp(1.0 - dist / LIGHT_COL(i).w, 0.0, 1.0);
    return light_term(albedo, n, d / max(dist, 1e-4), LIGHT_COL(i).rgb, f * f, to_eye,
                      specular, shininess);
}

vec3 shade(vec3 albedo, vec3 n, vec3 p, vec3 eye, float specular, float shininess) {
    vec3 color = albedo * AMBIENT;
#if SPECULAR
    vec3 to_eye = normalize(eye - p);
#else
    vec3 to_eye = vec3(0.0);
#endif
#ifdef DIRECTIONAL_LIGHTS
    for (int i = 0; i < DIRECTIONAL_LIGHTS; ++i) {
        color += light_term(albedo, n, LIGHT_VEC(i).xyz, LIGHT_COL(i).rgb, 1.0, to_eye,
                            specular, shininess);
    }
    for (int i = DIRECTIONAL_LIGHTS; i < DIRECTIONAL_LIGHTS + POINT_LIGHTS; ++i) {
        color += point_term(albedo, n, p, i, to_eye, specular, shininess);
    }
#else
    for (int i = 0; i < u_light_count; ++i) {
        if (LIGHT_VEC(i).w > 0.5) {
            color += point_term(albedo, n, p, i, to_eye, specular, shininess);
        } else {
            color += light_term(albedo, n, LIGHT_VEC(i).xyz, LIGHT_COL(i).rgb, 1.0,
                                to_eye, specular, shininess);
        }
    }
#endif
    return color;
}
