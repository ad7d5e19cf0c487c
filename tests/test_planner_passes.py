"""The planner's pass data on the null backend, checked against what each pass
must hold for a scene (docs/testing.md: the planner's mutants that only the GL
tests caught): clip planes, sources and reads, the sky, the carry of a mirror
in slot 0, a moved mirror, and the capture windows from this frame's viewers."""

from __future__ import annotations

import numpy as np
import pytest

from engine.render.frame import FULL_RECT, NO_PLANE, POOL_SOURCE, Source
from tests.helpers import engine_for
from tests.test_render_system import EAST, PLAYER, ROOM, WEST, _Keeping, mirror


@pytest.fixture
def make(tmp_path):
    engines = []

    def build(mirrors, method="default", sky=False, **level):
        backend = _Keeping()
        data = {"room": ROOM, "player": PLAYER, "mirrors": list(mirrors), "entities": [], **level}
        if sky:
            data["sky"] = {"cubemap": "builtin:default"}
        folder = tmp_path / str(len(engines))
        folder.mkdir()
        e = engine_for(folder, data, backend)
        e.render.planner.method = method
        engines.append(e)
        return e, backend

    yield build
    for e in engines:
        e.close()


def by_name(backend):
    return {p.name: p for p in backend.passes}


def sources(p, m):
    """{mirror name: source} of the mirrors a pass draws."""
    return {m.names[i]: int(s) for i, _, s in p.data.draws.mirrors.tolist()}


@pytest.mark.parametrize("method", ["default", "naive"])
def test_a_capture_has_no_clip_plane(make, method):
    # a cube face sees all round its capture point: nothing is clipped by a plane
    e, backend = make([{**WEST, "reflection": "dynamic"}], method)
    e.step()
    caps = [p for p in backend.passes if p.name.startswith("capture:")]
    assert caps and (len(caps) > 1) == (method == "naive")
    for p in caps:
        assert np.array_equal(p.data.views.clip, np.tile(NO_PLANE, (len(p.data.views), 1)))


@pytest.mark.parametrize("method", ["default", "naive"])
def test_the_sky_is_drawn_by_the_passes_that_may_see_it(make, method):
    glass = mirror("glass", [0, 1.6, -5.9], 0, "planar")
    for sky, ceiling in ((False, False), (True, False), (True, True)):
        room = {**ROOM, "ceiling": ceiling}
        e, backend = make([{**WEST, "reflection": "dynamic"}, glass], method, sky=sky, room=room)
        e.step()
        drawn = {p.name: p.data.draw_sky for p in backend.passes if p.kind == "scene"}
        assert {"main", "planar"} <= set(drawn) and any(n.startswith("capture:") for n in drawn)
        # Under a ceiling every view from inside the room meets a wall first
        # (engine/render/sky.py); the planar mirror's camera stands outside it.
        assert drawn == {n: sky and (not ceiling or n == "planar") for n in drawn}


def test_a_room_opened_to_the_sky_is_drawn_with_it_at_once(make):
    # nothing else changes: the kept plans must not keep a sky the room hid
    import esper

    from engine.components import RoomBounds

    e, backend = make([{**WEST, "reflection": "dynamic"}], sky=True)
    drawn = []
    for ceiling in (True, False, True):
        e.world.activate()
        for _, room in esper.get_component(RoomBounds):
            room.ceiling = ceiling
        e.step()
        drawn.append({p.name: p.data.draw_sky for p in backend.passes if p.kind == "scene"})
    assert [set(d.values()) for d in drawn] == [{False}, {True}, {False}]


def test_a_budget_mirror_in_slot_0_is_carried_whole_over_the_swap(make):
    # east first: slot 0 of the recursive pool; west flips, east's 6 layers carried
    e, backend = make([{**EAST, "update": "budget"}, WEST], capture_budget_ms=2.0)
    e.render.budget.ms_per_mpixel = 20.0  # a 256 px face: 1.3 ms, so 2 ms buys one
    e.step()
    m = e.render.build_scene().mirrors
    east = int(m.slot[m.names.index("east")])
    assert east == 0
    swap = by_name(backend)["swap:recursive"]
    assert sorted(swap.data.carry) == list(range(6))


def test_a_mirror_the_budget_gives_no_face_is_not_captured(make):
    # both on the budget, which buys one face: only that face's mirror is captured
    e, backend = make([{**WEST, "update": "budget"}, {**EAST, "update": "budget"}],
                      capture_budget_ms=2.0)  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0
    e.step()
    by = by_name(backend)
    cap, commit = by["capture:recursive"], by["commit:recursive"]
    assert len(cap.data.views) == 1
    m = e.render.build_scene().mirrors
    owner = m.names[int(cap.data.views.exclude_mirror[0])]
    assert cap.writes == (f"cube:{owner}:back",)
    assert commit.writes == (f"commit:{owner}",)


def test_the_main_pass_samples_a_flipped_mirror_where_it_was_just_captured(make):
    # frame 1 captures into rec1, frame 2 into rec0: main reads the buffer written
    e, backend = make([WEST, EAST])
    for _ in range(4):
        e.step()
        by = by_name(backend)
        pool = by["capture:recursive"].data.target.pool
        m = e.render.build_scene().mirrors
        main = by["main"]
        src = sources(main, m)
        assert src and all(s == int(POOL_SOURCE[pool]) for s in src.values())
        assert {f"cube:{n}:back" for n in src} <= set(main.reads)
        assert not any(r.endswith(":front") for r in main.reads)


def test_what_each_capture_shows_of_the_other_mirrors(make):
    # dynamic cubes are all captured in one pass: inside it, another dynamic
    # mirror shows the sky; a recursive capture shows them with this frame's cube
    north = mirror("north", [0, 1.6, -5.9], 0, "recursive")
    west, east = ({**x, "reflection": "dynamic"} for x in (WEST, EAST))
    e, backend = make([west, east, north])
    e.step()
    by, m = by_name(backend), e.render.build_scene().mirrors
    dyn, rec = by["capture:dynamic"], by["capture:recursive"]
    front = "rec0"  # the first frame's
    d = sources(dyn, m)
    assert d.get("east") == int(Source.SKY) or d.get("west") == int(Source.SKY)
    assert d.get("north") == int(POOL_SOURCE[front])
    assert not any(r in ("cube:west", "cube:east") for r in dyn.reads)
    r = sources(rec, m)
    assert r.get("west") == int(Source.DYNAMIC) and r.get("east") == int(Source.DYNAMIC)
    assert {"cube:west", "cube:east"} <= set(rec.reads)


def test_inside_a_planar_pass_other_planar_mirrors_show_the_sky(make):
    # two planar mirrors turned to each other: each is in the other's mirrored view
    a = mirror("a", [-2, 1.6, -5.5], 35, "planar")
    b = mirror("b", [2, 1.6, -5.5], -35, "planar")
    e, backend = make([a, b])
    e.step()
    p = by_name(backend)["planar"]
    drawn = p.data.draws.mirrors
    assert len(drawn) and all(int(s) == int(Source.SKY) for s in drawn[:, 2])
    assert not any(r.startswith("planar:") for r in p.reads)
    assert {"planar:a", "planar:b"} <= set(by_name(backend)["main"].reads)


def test_the_naive_method_reads_each_face_of_a_cube(make):
    glass = mirror("glass", [0, 1.6, -5.9], 0, "planar")
    e, backend = make([{**WEST, "reflection": "dynamic"}, glass], "naive")
    e.step()
    by = by_name(backend)
    faces = {f"cube:west#{f}" for f in ("+x", "-x", "+y", "-y", "+z", "-z")}
    assert faces <= set(by["main"].reads) and faces <= set(by["planar"].reads)
    assert "cube:west" not in by["main"].reads + by["planar"].reads


def test_a_mirror_moved_in_place_is_captured_from_where_it_is(make):
    import esper

    from engine.components import Transform

    e, backend = make([{**WEST, "reflection": "dynamic", "update": "always"}])
    e.step()
    cap = by_name(backend)["capture:dynamic"]
    assert np.allclose(cap.data.views.eye, [-5.9, 1.6, -2], atol=1e-5)
    e.world.activate()
    esper.component_for_entity(e.spawned.mirrors[0], Transform).position = np.float32(
        [-5.9, 1.6, -1]
    )
    e.step()
    cap = by_name(backend)["capture:dynamic"]
    assert np.allclose(cap.data.views.eye, [-5.9, 1.6, -1], atol=1e-5)


@pytest.mark.parametrize("roll", [0.0, 20.0])
def test_a_planar_mirrors_window_is_its_own_quad_unless_its_bump_has_an_amplitude(make, roll):
    from engine.render.planar_windows import planar_windows

    # a bump of no amplitude is flat, whatever its frequency; rolled, each corner of
    # the quad is the screen's extreme in its own direction, so all four count
    flat = {**mirror("flat", [-2, 1.6, -5], 25, "planar"), "size": [3, 1.2],
            "rotation": [25, 0, roll],
            "bump": {"amplitude": 0.0, "frequency": [6, 6], "speed": 1.0}}  # fmt: skip
    e, backend = make([flat])
    e.step()
    v = by_name(backend)["planar"].data.views
    m, cam = e.render.build_scene().mirrors, e.render.main_camera()
    c = m.center[0].astype(np.float64)
    r, u = m.right[0] * 1.5, m.up[0] * 0.6  # half of 3 x 1.2
    corners = np.float32([[c - r - u, c + r - u, c + r + u, c - r + u]])
    cone, rect = planar_windows(corners, cam.proj @ cam.view, (cam.proj @ v.view[0])[None],
                                (160, 90), [False])  # fmt: skip
    assert not np.array_equal(v.rect[0], FULL_RECT)
    assert np.allclose(v.rect[0], rect[0], atol=1e-5) and np.allclose(v.cone[0], cone[0], atol=1e-4)


def _windows_match_their_viewers(e, backend, planar_eyes=None):
    """Each capture pass's views against what this frame's viewers reach
    (cones.sampled_windows given the camera's frustum and the mirrors' reach),
    cut to each face's front hemisphere, a view per window; mirrors not clipped:
    one view per needed face, the whole hemisphere. Returns the mirrors, the
    facts, and which were clipped."""
    from engine.math3d import cube_face_views, frustum_planes, perspective
    from engine.render.cones import sampled_windows
    from engine.render.face_windows import WINDOW_COST, hemisphere_windows, window_rects
    from engine.render.frame import CAPTURE_FAR, CAPTURE_NEAR
    from engine.render.visibility import MirrorFacts

    scene, cam = e.render.build_scene(), e.render.main_camera()
    m = scene.mirrors
    vp = cam.proj @ cam.view
    facts = MirrorFacts.of(m, vp, cam.eye)
    names = list(m.names)
    rows = np.int64(sorted(names.index(n) for n in e.render.report.captured))
    clipped, w = sampled_windows(m, rows, facts.in_view, cam.eye, facts.sees, planar_eyes or {},
                                 frustum_planes(vp)[0], facts.reach, WINDOW_COST)  # fmt: skip
    proj = perspective(90.0, 1.0, CAPTURE_NEAR, CAPTURE_FAR)
    checked = 0
    for p in (p for p in backend.passes if p.name.startswith("capture:")):
        v = p.data.views
        got = sorted(zip(v.layer.tolist(), np.round(v.rect, 4).tolist(), strict=True))
        want = []
        pool = rows[m.kind[rows] == m.kind[v.exclude_mirror[0]]]
        for i in sorted(set(v.exclude_mirror.tolist()) | set(pool.tolist())):
            c, n = m.center[i], m.normal[i]
            for f in np.flatnonzero(facts.faces[i]):
                hemi = hemisphere_windows(n[None], np.int64([f]), facts.reach[i : i + 1])[0]
                wins = [hemi]
                if clipped[i]:
                    sel = (w.mirror == i) & (w.face == f)
                    wins = [np.float32([max(b[0], hemi[0]), min(b[1], hemi[1]),
                                        max(b[2], hemi[2]), min(b[3], hemi[3])])
                            for b in w.bounds[sel]]  # fmt: skip
                for win in wins:
                    face_vp = proj @ cube_face_views(c)[f]
                    rect = window_rects(face_vp[None], c[None], np.int64([f]), win[None])[0]
                    want.append((6 * int(m.slot[i]) + int(f), np.round(rect, 4).tolist()))
        assert len(got) == len(want)
        for (gl, gr), (wl, wr) in zip(got, sorted(want), strict=True):
            assert gl == wl and np.allclose(gr, wr, atol=2e-4)
        checked += len(got)
    assert checked
    return m, facts, clipped


def test_a_captures_windows_are_its_viewers_within_the_hemisphere_it_can_sample(make):
    """Clipped captures (every frame, flat): a view per window the frame's viewers
    reach (the camera within its frustum, the planar mirror's camera mirrored by
    hand, the other cube mirrors within their reach: cones.sampled_windows), cut
    to the face's front hemisphere; mirrors kept for later frames: one view per
    needed face, the whole hemisphere; no view borrows another mirror's window."""
    mirrors = [
        {**WEST, "update": "always"},  # recursive, clipped
        {**mirror("north", [-3.5, 1.6, -5.9], 0, "dynamic"), "update": "auto"},  # whole faces
        {**EAST, "reflection": "dynamic", "update": "always"},  # clipped
        {**mirror("south", [2, 1.6, 5.9], 180, "dynamic"), "update": "auto",
         "bump": {"amplitude": 0.1, "frequency": [4, 4]}},  # a viewer reaching behind its plane
        mirror("glass", [-0.5, 1.6, -5.9], 0, "planar"),
    ]  # fmt: skip
    e, backend = make(mirrors)
    e.set_view((0.5, 1.6, 2), (-5.9, 1.6, -3.5), 60)
    e.step()
    names = list(e.render.build_scene().mirrors.names)
    g = names.index("glass")
    eye = np.float64(e.render.main_camera().eye)
    planar_eye = np.float64([eye[0], eye[1], -11.8 - eye[2]])  # mirrored in z = -5.9
    m, facts, clipped = _windows_match_their_viewers(e, backend, {g: planar_eye})
    assert facts.in_view[g]
    assert clipped[names.index("west")] and clipped[names.index("east")]
    assert not clipped[names.index("north")] and not clipped[names.index("south")]


BUMPY = {**mirror("bumpy", [3, 1.6, -2], 0, "dynamic"), "update": "auto",
         "bump": {"amplitude": 0.1, "frequency": [4, 4]}}  # fmt: skip


@pytest.mark.parametrize("others, view", [
    # a bumped cube mirror whose plane (z = -2) halves "east": it samples up to
    # its reach behind that plane, so sees part of the half behind
    ([BUMPY], ((0, 1.6, 3), (3, 1.6, -2), 40)),
    # grazing: the camera's reflections reach the +Z face, whose hemisphere
    # window (x < 0 in front of "east") is cut along u only
    ([], ((4, 1.6, -5.5), (5.9, 1.6, -2), 60)),
])  # fmt: skip
def test_a_captures_windows_hold_what_other_mirrors_and_grazing_views_reach(make, others, view):
    e, backend = make([{**EAST, "reflection": "dynamic", "update": "always"}, *others])
    e.set_view(*view)
    e.step()
    m, facts, clipped = _windows_match_their_viewers(e, backend)
    assert clipped[list(m.names).index("east")]
    if others:
        bumpy = list(m.names).index("bumpy")
        assert facts.reach[bumpy] > 0.3 and facts.sees[bumpy, list(m.names).index("east")]


def test_a_captures_windows_hold_the_reflections_of_the_mirror_on_screen_only(make):
    """Standing 1 m in front of "east" (x = 5.9, z from -3 to -1), looking toward
    its -z end with a 40-degree lens: the screen shows its part z < about -2.3.
    Every direction the camera's rays reflect to there lies in a window of the
    capture; the reflections of its part z > -1.8, well off screen, in none (no
    other viewer samples the mirror; a window is a rectangle of the face, so
    points off screen beside the part shown may still fall in one)."""
    e, backend = make([{**EAST, "reflection": "dynamic", "update": "always"}])
    e.set_view((4.9, 1.6, -2), (5.9, 1.6, -3.2), 40)
    e.step()
    cam = e.render.main_camera()
    vp = np.float64(cam.proj @ cam.view)
    eye = np.float64([4.9, 1.6, -2])
    assert np.allclose(cam.eye, eye)
    views = by_name(backend)["capture:dynamic"].data.views
    center = np.float64([5.9, 1.6, -2])
    assert np.allclose(views.eye, center, atol=1e-5)

    def in_a_window(d):
        p = np.append(center + d, 1.0)
        return any((np.float64(planes) @ p >= -1e-6).all() for planes in views.cone)

    on, off = 0, 0
    for y in np.linspace(0.7, 2.5, 7):
        for z in np.linspace(-2.95, -1.05, 20):
            hit = np.float64([5.9, y, z])
            clip = vp @ np.append(hit, 1.0)
            r = hit - eye
            r[0] = -r[0]  # reflected in the plane x = 5.9
            ndc = np.abs(clip[:2] / clip[3]).max() if clip[3] > 0 else np.inf  # behind: off
            if ndc < 0.98:
                assert in_a_window(r), (y, z)
                on += 1
            elif z > -1.8:  # 28 degrees and more past the screen's edge
                assert ndc > 1.3
                assert not in_a_window(r), (y, z)
                off += 1
    assert on > 20 and off > 20


@pytest.mark.parametrize("resolution", [64, 512])
def test_a_capture_renders_at_its_pool_resolution(make, resolution):
    # each capture pass's target is its pool's face size (the mirror's resolution at
    # this quality), whatever the default a pool without one would get
    e, backend = make([{**WEST, "reflection": "dynamic", "resolution": resolution}])
    e.step()
    caps = [p for p in backend.passes if p.name.startswith("capture:")]
    assert caps and all(p.data.target.size == (resolution, resolution) for p in caps)


def test_the_naive_main_pass_reads_each_face_of_a_cube_just_captured(make):
    # a flipped recursive mirror is sampled where it was just captured (back),
    # which the naive method writes face by face: main reads those six, every frame
    e, backend = make([WEST, EAST], "naive")
    faces = ("+x", "-x", "+y", "-y", "+z", "-z")
    for _ in range(2):  # front rec0, then rec1
        e.step()
        main = by_name(backend)["main"]
        for n in ("west", "east"):
            assert {f"cube:{n}:back#{f}" for f in faces} <= set(main.reads)
            assert f"cube:{n}:back" not in main.reads
            written = {w for p in backend.passes if p.name.startswith(f"capture:{n}:")
                       for w in p.writes}  # fmt: skip
            assert written == {f"cube:{n}:back#{f}" for f in faces}


BOX = {"mesh": "builtin:box", "scale": 0.05}  # a 5 cm cube: bounding radius 4.3 cm
# 0.1 m behind the plane z = -5.8, 5 m along it: wholly behind, though only
# 1.1 degrees off the plane (inside the filtering margin of a flat mirror's window)
BEHIND = {**BOX, "position": [5, 1.6, -5.9]}
# in front of the mirror, low and to its left
FRONT = {**BOX, "position": [-3, 0.3, -5]}


@pytest.mark.parametrize("extra, shows_behind", [
    ({}, False),
    ({"bump": {"amplitude": 0.0, "frequency": [6, 6]}}, False),  # no amplitude: flat
    ({"bump": {"amplitude": 0.1, "frequency": [6, 6]}}, True),  # tilted normals
    ({"shape": "cylinder", "curvature": 0.5}, True),  # normals up to 30 degrees off
])  # fmt: skip
def test_a_capture_draws_what_its_mirror_can_show_behind_its_plane(make, extra, shows_behind):
    """A flat mirror never shows what lies wholly behind its plane: its capture
    leaves it out. A bumped or curved one reflects rays that go behind it: its
    capture draws it. Either draws what lies in front of it."""
    north = {**mirror("north", [0, 1.6, -5.8], 0, "dynamic"), "update": "auto", **extra}
    e, backend = make([north], entities=[BEHIND, FRONT])
    e.step()
    cap = next(r for r in backend.last if r.name == "capture:dynamic")
    drawn = {ent for d in cap.draws for ent in d.entities}
    behind, front = e.spawned.entities
    assert front in drawn
    assert (behind in drawn) == shows_behind


def test_a_flat_mirrors_capture_draws_no_cluster_wholly_behind_its_plane(make):
    """A 1 m ball halved by the plane of a flat mirror, 4 m along it: the capture
    draws the ball (it pokes out in front), but only clusters of it that reach in
    front of the plane; some of those wholly behind it lie within the filtering
    margin of the mirror's windows (0.05 x 4 m = 0.2 m behind the plane there)."""
    from engine.render.cluster_culling import WHOLE

    ball = {"mesh": "builtin:sphere", "position": [4, 1.6, -5.8]}
    north = {**mirror("north", [0, 1.6, -5.8], 0, "dynamic"), "update": "auto"}
    e, backend = make([north], entities=[ball])
    e.step()
    scene = e.render.build_scene()
    ob = scene.objects
    row = int(np.flatnonzero(ob.entity == e.spawned.entities[0])[0])
    cl = scene.clusters[int(ob.mesh[row])]
    assert len(cl) >= 8
    model = np.float64(ob.model[row])
    centre = cl.sphere[:, :3] @ model[:3, :3].T + model[:3, 3]
    radius = cl.sphere[:, 3]  # scale 1
    z = centre[:, 2] + 5.8  # signed distance to the plane z = -5.8 (normal +z)
    behind, near_behind = z < -radius, (z < -radius) & (z > -radius - 0.2)
    assert near_behind.any()
    draws = by_name(backend)["capture:dynamic"].data.draws
    assert draws.instances[:, 0].tolist().count(row) > 0
    drawn = np.zeros(len(cl), bool)
    at = 0
    for mesh, k, lo, count in draws.commands.tolist():
        rows = draws.instances[at : at + k, 0]
        at += k
        if mesh == ob.mesh[row] and (rows == row).any():
            drawn |= True if count == WHOLE else (cl.first >= lo) & (cl.first < lo + count)
    assert at == len(draws.instances)
    assert drawn.any() and not (drawn & behind).any()


def test_a_planar_pass_draws_only_the_mirrors_seen_through_its_mirror(make):
    """The planar pass looks from the eye mirrored in the glass, through the
    glass: a mirror wholly outside the pyramid from that eye through the glass's
    four edges cannot show in it, though it lies in the mirrored camera's
    frustum, and is not drawn there. The camera is pitched and turned, so no
    plane of the pass's window lies along an axis."""
    from engine.math3d import frustum_planes, reflect_matrix, spheres_visible

    glass = {**mirror("glass", [-2, 1.6, -5], 25, "planar"), "size": [3, 1.2],
             "rotation": [25, 0, 20]}  # fmt: skip
    spots = [([4, 1.6, 5.9], 180), ([-4, 1.6, 5.9], 180), ([5.9, 1.6, 2], -90),
             ([-5.9, 1.6, 2], 90), ([0, 3, 5.9], 180), ([2, 1.6, 4], 180),
             ([-5.9, 1.6, -4], 90), ([5.9, 1.6, -4], -90)]  # fmt: skip
    others = [mirror(f"m{i}", p, yaw, "static") for i, (p, yaw) in enumerate(spots)]
    e, backend = make([glass, *others])
    e.set_view((0.3, 1.2, 2.5), (-2.2, 2.1, -5), 60)
    e.step()
    p = by_name(backend)["planar"]
    assert (np.abs(p.data.views.cone[0, :, :3]) > 1e-3).all()
    m = e.render.build_scene().mirrors
    g = list(m.names).index("glass")
    c, r, u = (np.float64(a[g]) for a in (m.center, m.right, m.up))
    corners = [c - 1.5 * r - 0.6 * u, c + 1.5 * r - 0.6 * u, c + 1.5 * r + 0.6 * u,
               c - 1.5 * r + 0.6 * u]  # fmt: skip
    refl = np.float64(reflect_matrix(m.center[g], m.normal[g]))
    eye = refl[:3, :3] @ np.float64(e.render.main_camera().eye) + refl[:3, 3]
    inward = c + 0.1 * (c - eye)  # on the ray from that eye through the glass's centre
    outside = []
    for i in range(len(m)):
        if i == g:
            continue
        centre, radius = np.float64(m.center[i]), float(m.sphere_radius[i])
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            n = np.cross(a - eye, b - eye)
            n /= np.linalg.norm(n)
            n = n if n @ (inward - eye) > 0 else -n
            if n @ (centre - eye) < -radius:
                outside.append(i)
                break
    spheres = np.hstack([m.center, m.sphere_radius[:, None]]).astype(np.float32)
    in_frustum = spheres_visible(frustum_planes(p.data.views.view_proj), spheres)[0]
    drawn = set(p.data.draws.mirrors[:, 0].tolist())
    assert len([i for i in outside if in_frustum[i]]) >= 3
    assert drawn and not drawn & set(outside)


def test_the_budgets_faces_are_drawn_as_a_plan_of_those_faces_alone_draws_them(make):
    # The budget's faces are taken from a capture plan of every face, kept while
    # the camera turns and a box spins, or planned alone while a box walks
    # about (and on the first frame); either way each frame must draw what a
    # fresh plan of just those faces draws: the same views, instances and
    # mirrors. Planned alone (used for one frame) they draw whole meshes: the
    # clusters' culling would cost more than the vertex work it saves.
    from dataclasses import replace

    import esper

    from engine.components import Transform
    from engine.render.planner import Planner

    boxes = [{"name": f"box{i}", "mesh": "builtin:box", "position": [x, 0.5, z],
              **({"spin": {"axis": [0, 1, 0], "speed": 90}} if i == 0 else {})}
             for i, (x, z) in enumerate([(-3, -2), (3, -2), (0, -4), (-2, 1)])]  # fmt: skip
    e, backend = make([{**WEST, "update": "budget"}, {**EAST, "update": "budget"},
                       mirror("north", [0, 1.6, -5.9], 0, "dynamic", update="budget")],
                      capture_budget_ms=3.0, entities=boxes)  # fmt: skip
    e.render.budget.ms_per_mpixel = 20.0  # a 256 px face: 1.3 ms, so 3 ms buys two
    calls = _record_plans(e)
    compared = skipped = 0
    for f in range(12):
        yaw = np.radians(50) * np.sin(f * 0.7)
        eye = np.float32([0.5 * np.sin(f), 1.6, 2.0])
        e.set_view(eye, eye + np.float32([np.sin(yaw), 0.0, -np.cos(yaw)]))
        if 4 <= f < 8:  # the spinning box walks about too
            e.world.activate()
            box = esper.component_for_entity(e.spawned.entities[0], Transform)
            box.position = np.float32([-3 + 0.7 * f, 0.5, -2])
        backend.passes.clear()
        e.step()
        scene, camera, capture, facts, front, mask = calls[-1][0]  # (RenderSystem's call)
        assert mask is not None
        faces = facts.faces & mask
        alone = replace(facts, faces=faces)
        fresh = Planner("default").plan(scene, camera, capture & faces.any(axis=1), alone, front)
        want = {p.name: p for p in fresh.compile() if p.name.startswith("capture:")}
        got = {p.name: p for p in backend.passes if p.name.startswith("capture:")}
        assert got.keys() == want.keys()
        for name, p in got.items():
            q = want[name]
            assert (p.reads, p.writes) == (q.reads, q.writes)
            for field in ("layer", "exclude_mirror", "view", "cone", "rect"):
                assert np.array_equal(getattr(p.data.views, field), getattr(q.data.views, field))
            got_drawn, want_drawn = _drawn(p.data.draws), _drawn(q.data.draws)
            if f in (0, 4, 5, 6, 7):  # planned alone (objects whose clusters all fail stay)
                assert got_drawn.keys() >= want_drawn.keys()
                assert all(r == [(0, -1)] for r in got_drawn.values())
                skipped += sum(r != [(0, -1)] for r in want_drawn.values())
            else:
                assert got_drawn == want_drawn
            a, b = p.data.draws.mirrors, q.data.draws.mirrors
            assert sorted(map(tuple, a.tolist())) == sorted(map(tuple, b.tolist()))
            compared += 1
    assert compared >= 12  # every frame captured something
    assert skipped  # (planned alone, some instance drew clusters it would have culled)


def test_a_budget_cut_that_comes_back_is_the_part_kept_and_draws_what_a_fresh_cut_does(make):
    # Standing still, the budget takes the stale faces in rounds, so its cuts of
    # the kept capture passes come back: the part kept is handed again (and with
    # it the batches the backend packed for it). Frame by frame it must be what
    # cutting the pass afresh gives (the same scene with nothing kept): the same
    # views, reads, writes and draws.
    from engine.render.planner import KEEP_PARTS

    boxes = [{"name": "spinner", "mesh": "builtin:box", "position": [0, 0.5, -2],
              "spin": {"axis": [0, 1, 0], "speed": 90}}]  # fmt: skip
    runs = []
    for keep in (KEEP_PARTS, 0):
        e, backend = make([{**WEST, "update": "budget"}, {**EAST, "update": "budget"},
                           mirror("north", [0, 1.6, -5.9], 0, "dynamic", update="budget")],
                          capture_budget_ms=3.0, entities=boxes)  # fmt: skip
        e.render.budget.ms_per_mpixel = 20.0  # a 256 px face: 1.3 ms, so 3 ms buys two
        e.render.planner.keep_parts = keep
        runs.append((e, backend))
    first_seen: dict = {}
    again = cuts = 0
    for _ in range(30):
        got = []
        for e, backend in runs:
            backend.passes.clear()
            e.step()
            got.append([p for p in backend.passes if p.name.startswith("capture:")])
        kept, fresh = got
        assert [p.name for p in kept] == [q.name for q in fresh]
        for p, q in zip(kept, fresh):
            assert (p.reads, p.writes) == (q.reads, q.writes)
            for field in ("layer", "exclude_mirror", "view", "cone", "rect"):
                assert np.array_equal(getattr(p.data.views, field), getattr(q.data.views, field))
            assert _drawn(p.data.draws) == _drawn(q.data.draws)
            assert np.array_equal(p.data.draws.mirrors, q.data.draws.mirrors)
            assert p.data.kept_part == q.data.kept_part
            if p.data.kept_part:
                cuts += 1
                key = (p.name, p.data.views.layer.tobytes(), p.writes)
                if key in first_seen:
                    assert first_seen[key] is p  # the same cut: the part kept
                    assert q is not first_seen.get(("fresh", *key))  # (cut afresh)
                    again += 1
                first_seen[key], first_seen[("fresh", *key)] = p, q
    assert cuts >= 10 and again >= 5  # cuts of kept passes, some of them back
    assert all(len(parts) <= KEEP_PARTS for _, parts in runs[0][0].render.planner._parts_of.values())


def _drawn(draws) -> dict:
    """{(object, view): index ranges drawn, merged}: what a draw list rasterises,
    however its commands split a mesh's clusters into runs."""
    out: dict = {}
    start = 0
    for _mesh, count, first, n in draws.commands.tolist():
        for obj, view in draws.instances[start : start + count].tolist():
            out.setdefault((obj, view), []).append((first, first + n) if n >= 0 else (0, -1))
        start += count
    for key, ranges in out.items():
        merged: list = []
        for lo, hi in sorted(ranges):
            if merged and lo <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
            else:
                merged.append((lo, hi))
        out[key] = merged
    return out


def test_a_box_spinning_in_place_keeps_the_draw_lists_and_one_moved_away_leaves_them(make):
    import esper

    from engine.components import Transform

    spinning = {"name": "crate", "mesh": "builtin:box", "position": [0, 0.5, -1],
                "spin": {"axis": [0, 1, 0], "speed": 90}}  # fmt: skip
    e, backend = make([], entities=[spinning])
    e.step()
    first = by_name(backend)["main"].data
    crate = e.spawned.entities[0]
    rows = e.render.build_scene().objects.entity.tolist()
    assert rows.index(crate) in first.draws.instances[:, 0]
    e.step()  # turned a little: its sphere is where it was
    assert by_name(backend)["main"].data is first
    e.world.activate()
    esper.component_for_entity(crate, Transform).position = np.float32([0, 0.5, 5.5])
    e.step()  # behind the camera now
    moved = by_name(backend)["main"].data
    assert moved is not first and rows.index(crate) not in moved.draws.instances[:, 0]


def test_windows_kept_from_frame_to_frame_are_what_a_fresh_plan_gives_while_the_camera_turns(make):
    # What mirrors sample of one another is kept while only the camera moves;
    # each frame's windows must still be those a planner with nothing kept
    # makes, also once a mirror has moved.
    import esper

    from engine.components import Transform
    from engine.render.planner import Planner

    e, backend = make([WEST, EAST, mirror("north", [0, 1.6, -5.9], 0, "recursive")])
    e.render.planner.window_hold = 0.0  # (the moving camera's own windows: exact each frame)
    calls = _record_plans(e)
    for f in range(10):
        yaw = np.radians(40) * np.sin(f * 0.9)
        eye = np.float32([0.6 * np.sin(f), 1.6, 2.5 - 0.2 * f])
        e.set_view(eye, eye + np.float32([np.sin(yaw), 0.0, -np.cos(yaw)]))
        if f == 5:
            e.world.activate()
            north = esper.component_for_entity(e.spawned.mirrors[2], Transform)
            north.position = np.float32([2.5, 1.6, -5.9])
        backend.passes.clear()
        e.step()
        args, kw = calls[-1]
        fresh = Planner("default").plan(*args, **kw)
        want = {p.name: p for p in fresh.compile() if p.name.startswith("capture:")}
        got = {p.name: p for p in backend.passes if p.name.startswith("capture:")}
        assert got.keys() == want.keys() and got
        for name, p in got.items():
            for field in ("layer", "exclude_mirror", "cone", "rect"):
                assert np.array_equal(getattr(p.data.views, field), getattr(want[name].data.views, field))
    assert e.render.planner._mirror_viewers.key is not None


def _record_plans(engine) -> list:
    """The (args, kwargs) of every ``Planner.plan`` call the engine makes from now
    on, to plan the same frame again with a fresh planner."""
    calls: list = []
    plan = engine.render.planner.plan

    def recording(*args, **kw):
        calls.append((args, kw))
        return plan(*args, **kw)

    engine.render.planner.plan = recording
    return calls


def test_a_still_frame_runs_last_frames_passes_and_any_change_plans_afresh(make):
    # Nothing moving: the frame two back (the same front buffer) handed the same
    # pass objects again; a moved box, a moved mirror or a turned camera plan a
    # frame as a planner with nothing kept would.
    import esper

    from engine.components import Moving, Transform
    from engine.render.planner import Planner

    crate = {"name": "crate", "mesh": "builtin:box", "position": [0.5, 0.5, -1]}
    e, backend = make([WEST, EAST], entities=[crate])
    e.render.planner.window_hold = 0.0  # (a moving camera's windows: test_held_windows_*)
    e.world.activate()
    esper.add_component(e.spawned.entities[0], Moving())  # its transform is read every frame
    calls = _record_plans(e)
    frames = []
    for _ in range(4):
        backend.passes.clear()
        e.step()
        frames.append(list(backend.passes))
    assert [p.name for p in frames[2]] == [p.name for p in frames[0]]
    assert all(a is b for a, b in zip(frames[2], frames[0], strict=True))
    assert all(a is b for a, b in zip(frames[3], frames[1], strict=True))
    assert not any(a is b for a, b in zip(frames[1], frames[0]) if a.kind == "scene")

    def moved(change):
        e.world.activate()
        change()
        for _ in range(2):  # each front buffer's kept plan must notice
            backend.passes.clear()
            e.step()
            args, kw = calls[-1]
            fresh = {p.name: p for p in Planner("default").plan(*args, **kw).compile()}
            got = {p.name: p for p in backend.passes}
            assert got.keys() == fresh.keys()
            for name, p in got.items():
                if p.kind == "scene":
                    assert _drawn(p.data.draws) == _drawn(fresh[name].data.draws), name
                    assert np.allclose(p.data.views.view_proj, fresh[name].data.views.view_proj)

    box = esper.component_for_entity(e.spawned.entities[0], Transform)
    moved(lambda: setattr(box, "position", np.float32([0.0, -50.0, 0.0])))  # out of every view
    west = esper.component_for_entity(e.spawned.mirrors[0], Transform)
    moved(lambda: setattr(west, "position", west.position + np.float32([0.0, 0.0, 1.0])))
    for x in (0.0, 0.1):  # a camera of its own, then a step aside
        moved(lambda x=x: e.set_view(np.float32([x, 1.6, 2.0]), np.float32([x, 1.6, -5.0])))


def test_kept_mirror_facts_are_fresh_ones_while_the_camera_walks_and_a_mirror_turns(make):
    # What the mirrors decide alone (who sees whom, which faces, how far behind)
    # is kept while they hold still; every frame's facts must still be fresh ones.
    import esper

    from engine.components import Transform
    from engine.math3d import rotation_ypr
    from engine.render.visibility import MirrorFacts

    e, backend = make([WEST, EAST, mirror("north", [0, 1.6, -5.9], 0, "recursive")])
    calls = _record_plans(e)
    for f in range(8):
        eye = np.float32([0.4 * np.sin(f), 1.6, 2.5 - 0.2 * f])
        e.set_view(eye, eye + np.float32([0.3 * np.cos(f), 0.0, -1.0]))
        if f == 4:
            e.world.activate()
            north = esper.component_for_entity(e.spawned.mirrors[2], Transform)
            north.rotation = rotation_ypr([180.0, 0.0, 0.0]).astype(np.float32)  # turned away
        e.step()
        scene, camera, _capture, facts = calls[-1][0][:4]
        fresh = MirrorFacts.of(scene.mirrors, camera.proj @ camera.view, camera.eye)
        for name in ("in_view", "needed", "sees", "faces", "reach"):
            assert np.array_equal(getattr(facts, name), getattr(fresh, name)), (f, name)
    assert e.render._layout.key is not None


def test_a_room_moved_off_its_box_does_not_hide_the_sky(make):
    # the room's walls are drawn where its transform puts them: the box no longer
    # says where they are, so no view counts on them to hide the sky
    import esper

    from engine.components import Moving, RoomBounds, Transform

    e, backend = make([{**WEST, "reflection": "dynamic"}], sky=True)
    e.step()
    assert not by_name(backend)["main"].data.draw_sky
    e.world.activate()
    room = next(ent for ent, _ in esper.get_component(RoomBounds))
    esper.add_component(room, Moving())  # (how a game says an object moves)
    esper.component_for_entity(room, Transform).position = np.float32([0, 0, 3])
    e.step()
    assert by_name(backend)["main"].data.draw_sky


def test_held_windows_are_kept_while_the_camera_walks_near_and_exact_once_it_stands(make):
    # A walking camera keeps the windows made where it was (cones.WINDOW_HOLD):
    # its capture views are the same object from frame to frame, holding at
    # least what this frame's exact windows hold; a step past the radius makes
    # them anew; a camera that stands gets exactly a fresh planner's windows.
    from engine.render.cones import WINDOW_HOLD
    from engine.render.planner import Planner

    e, backend = make([WEST, EAST])
    calls = _record_plans(e)
    planner = e.render.planner

    def at(x, yaw):
        eye = np.float32([x, 1.6, -1.5])  # looking at the west mirror, turned by yaw
        e.set_view(eye, eye + np.float32([-np.cos(yaw), 0.0, np.sin(yaw)]))
        backend.passes.clear()
        e.step()
        (cap,) = [p for p in backend.passes if p.name.startswith("capture:")]
        args, kw = calls[-1]
        (fresh,) = [p for p in Planner("default").plan(*args, **kw).compile()
                    if p.name.startswith("capture:")]  # fmt: skip
        return cap.data.views, fresh.data.views

    at(0.0, 0.0)
    # moved: held windows made here, then kept within the radius (the views of
    # each recursive buffer: every other frame's)
    views = [at(0.01 + 0.04 * k, 0.3 - 0.15 * k) for k in range(6)]
    assert all(views[k][0] is views[k - 2][0] for k in range(2, 6))
    first = views[-1][0]
    for held, exact in views:  # every exact window lies in a held one of its layer
        for layer, r in zip(exact.layer, exact.rect, strict=True):
            mine = held.rect[held.layer == layer]
            assert ((mine[:, :2] <= r[:2] + 1e-6) & (mine[:, 2:] >= r[2:] - 1e-6)).all(1).any()
    far, _ = at(0.01 + WINDOW_HOLD + 0.05, 0.0)  # past the radius: made anew
    assert far is not first
    standing, exact = at(0.01 + WINDOW_HOLD + 0.05, 0.0)  # the same camera again: it stands
    assert standing is not far
    for field in ("layer", "cone", "rect"):
        assert np.array_equal(getattr(standing, field), getattr(exact, field))
    planner.window_hold = 0.0  # (off: exact every frame, as before)
    off, exact = at(0.3, 0.2)
    assert np.array_equal(off.rect, exact.rect)
