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
uniform float u_ambient;
uniform int u_light_count;
uniform vec4 u_light_vec[MAX_LIGHTS];  // xyz: toward the light (w=0) or position (w=1)
uniform vec4 u_light_col[MAX_LIGHTS];  // rgb * intensity, range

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
    vec3 d = u_light_vec[i].xyz - p;
    float dist = length(d);
    float f = clamp(1.0 - dist / u_light_col[i].w, 0.0, 1.0);
    return light_term(albedo, n, d / max(dist, 1e-4), u_light_col[i].rgb, f * f, to_eye,
                      specular, shininess);
}

vec3 shade(vec3 albedo, vec3 n, vec3 p, vec3 eye, float specular, float shininess) {
    vec3 color = albedo * u_ambient;
#if SPECULAR
    vec3 to_eye = normalize(eye - p);
#else
    vec3 to_eye = vec3(0.0);
#endif
#ifdef DIRECTIONAL_LIGHTS
    for (int i = 0; i < DIRECTIONAL_LIGHTS; ++i) {
        color += light_term(albedo, n, u_light_vec[i].xyz, u_light_col[i].rgb, 1.0, to_eye,
                            specular, shininess);
    }
    for (int i = DIRECTIONAL_LIGHTS; i < DIRECTIONAL_LIGHTS + POINT_LIGHTS; ++i) {
        color += point_term(albedo, n, p, i, to_eye, specular, shininess);
    }
#else
    for (int i = 0; i < u_light_count; ++i) {
        if (u_light_vec[i].w > 0.5) {
            color += point_term(albedo, n, p, i, to_eye, specular, shininess);
        } else {
            color += light_term(albedo, n, u_light_vec[i].xyz, u_light_col[i].rgb, 1.0,
                                to_eye, specular, shininess);
        }
    }
#endif
    return color;
}
