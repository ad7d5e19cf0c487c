// Parallax correction against an oriented box (an AABB has identity axes).
// The ray p + t*d is taken into the box's frame, intersected with the slabs
// from inside, and the hit point brought back out; the cube is then sampled
// along hit - capture point. Mirrors engine/parallax.py (tested against it).

// Where the ray p + t*d leaves the box: the t of the nearest far slab (>= 0).
float box_exit_t(vec3 p, vec3 d, vec3 center, vec3 half_size, vec3 ax, vec3 ay, vec3 az) {
    mat3 to_box = transpose(mat3(ax, ay, az));
    vec3 lp = to_box * (p - center);
    vec3 ld = to_box * d;
    // Points slightly outside still find the far wall; zero components give
    // +inf (never the minimum), not NaN.
    vec3 safe = vec3(abs(ld.x) > 1e-8 ? ld.x : 1e-8, abs(ld.y) > 1e-8 ? ld.y : 1e-8,
                     abs(ld.z) > 1e-8 ? ld.z : 1e-8);
    vec3 t_far = max((half_size - lp) / safe, (-half_size - lp) / safe);
    return max(min(min(t_far.x, t_far.y), t_far.z), 0.0);
}

vec3 parallax_direction(vec3 p, vec3 d, vec3 capture, vec3 center, vec3 half_size,
                        vec3 ax, vec3 ay, vec3 az) {
    float t = box_exit_t(p, d, center, half_size, ax, ay, az);
    vec3 dir = p + d * t - capture;
    return dot(dir, dir) > 1e-12 ? dir : d;
}

// Depth parallax (distance impostors, Szirmay-Kalos et al. 2005): the capture
// kept, per texel, the depth of what it saw; the reflected ray is marched
// through those distances. Constants come from Python (engine/parallax.py,
// which holds the numpy twin of this march; the backend #defines them).
#ifndef DEPTH_STEPS
#define DEPTH_STEPS 12
#define DEPTH_REFINE 5
#define DEPTH_TOL_ABS 0.05
#define DEPTH_TOL_REL 0.05
#define DEPTH_REACH 0.995
#endif
// CAPTURE_NEAR, CAPTURE_FAR: every shader's (engine/gl/shaders.py, from engine/render/frame.py)

// The depth along the face's axis (the largest component of q) of what the
// capture saw in direction q, minus q's own: >= 0 where q lies behind it.
float behind_captured(samplerCubeArray depth, float layer, vec3 q) {
    float z = textureLod(depth, vec4(q, layer), 0.0).r;
    float seen = (CAPTURE_NEAR * CAPTURE_FAR) / (CAPTURE_FAR - z * (CAPTURE_FAR - CAPTURE_NEAR));
    vec3 a = abs(q);
    return max(max(a.x, a.y), a.z) - seen;
}

// The cube lookup direction for the ray p + t*d, t in (0, t_box], marched
// through the capture's depths: a linear search for the first step that lands
// behind what the capture saw, bisection, then a secant step. A crossing where
// the depth jumps (the ray went behind a silhouette, into what the capture
// point cannot see) or no crossing at all gives the box's direction.
vec3 depth_direction(samplerCubeArray depth, float layer, vec3 p, vec3 d, vec3 capture,
                     float t_box) {
    vec3 o = p - capture;
    float dt = t_box * DEPTH_REACH / float(DEPTH_STEPS);
    float a = 0.0, fa = -dt, b = 0.0, fb = 0.0;
    bool found = false;
    for (int i = 1; i <= DEPTH_STEPS; ++i) {
        float t = dt * float(i);
        float f = behind_captured(depth, layer, o + d * t);
        if (f >= 0.0) {
            b = t;
            fb = f;
            found = true;
            break;
        }
        a = t;
        fa = f;
    }
    vec3 box = o + d * t_box;
    if (!found) return box;
    float a0 = a;  // the last step in front, well clear of any silhouette
    for (int k = 0; k < DEPTH_REFINE; ++k) {
        float m = 0.5 * (a + b);
        float f = behind_captured(depth, layer, o + d * m);
        if (f >= 0.0) {
            b = m;
            fb = f;
        } else {
            a = m;
            fa = f;
        }
    }
    float t = a + (b - a) * (-fa) / max(fb - fa, 1e-6);
    vec3 q = o + d * t;
    vec3 aq = abs(q);
    bool surface = fb - fa < DEPTH_TOL_ABS + DEPTH_TOL_REL * max(max(aq.x, aq.y), aq.z);
    if (surface && dot(q, q) > 1e-12) return q;
    // A silhouette: the ray went behind something, where the capture point saw
    // nothing. Where it meets the box, if the capture saw that point, is the
    // answer (the wall behind the occluder); if the occluder hides it too, the
    // box would show the occluder again (a ghost of it), and the background
    // seen from the last step in front of it is the better guess (from that
    // step, not the bracket's end: filtering would bleed the occluder's edge
    // texels into it).
    aq = abs(box);
    float zb = max(max(aq.x, aq.y), aq.z);
    if (abs(behind_captured(depth, layer, box)) < DEPTH_TOL_ABS + DEPTH_TOL_REL * zb) return box;
    vec3 edge = o + d * a0;
    return dot(edge, edge) > 1e-12 ? edge : box;
}
