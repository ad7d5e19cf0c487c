"""``funhouse bench --level``: the bench protocol on the levels people play."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bench.level_table import table
from engine.paths import levels_dir
from game.cli import main

ONE_MIRROR = levels_dir() / "examples" / "one_mirror.json"
TINY = ["--frames", "2", "--warmup", "1", "--size", "64x36"]


@pytest.fixture(scope="module")
def gl_available():
    from engine.errors import GLUnavailableError
    from engine.gl.context import headless_context

    try:
        headless_context().release()
    except GLUnavailableError as exc:  # pragma: no cover - CI has llvmpipe
        pytest.skip(str(exc))


def _lines(capsys) -> list[dict]:
    return [json.loads(x) for x in capsys.readouterr().out.splitlines()]


def test_a_level_gets_one_line_with_the_contract_fields(gl_available, capsys):
    assert main(["bench", "--level", str(ONE_MIRROR), *TINY]) == 0
    (line,) = _lines(capsys)
    for key in ("level", "ms_median", "ms_p10", "ms_p90", "renderer", "quality", "method"):
        assert key in line, key
    assert line["level"] == str(ONE_MIRROR) and line["method"] == "default"
    assert line["mirrors"] == 1
    assert line["ms_p10"] <= line["ms_median"] <= line["ms_p90"]
    assert line["quality"].startswith("auto: ")


def test_levels_and_the_bench_room_run_in_the_same_frames_at_each_quality(gl_available, capsys):
    args = ["bench", "--level", str(ONE_MIRROR), "--mirrors", "0", "--quality", "low,high"]
    assert main([*args, *TINY]) == 0
    lines = _lines(capsys)
    got = sorted((x.get("level", ""), x["quality"]) for x in lines)
    assert got == [("", "high"), ("", "low"), (str(ONE_MIRROR), "high"), (str(ONE_MIRROR), "low")]
    low = next(x for x in lines if x.get("level") and x["quality"] == "low")
    high = next(x for x in lines if x.get("level") and x["quality"] == "high")
    # low renders the cubes at half their authored size (a quarter of the texels)
    # and without mip chains; high keeps them
    assert low["mip_memory_bytes"] == 0 < high["mip_memory_bytes"]
    base = high["gpu_memory_bytes"] - high["mip_memory_bytes"]
    assert low["gpu_memory_bytes"] * 4 == base


def test_the_levels_camera_can_be_placed(gl_available, capsys):
    args = ["bench", "--level", str(ONE_MIRROR), "--eye", "0,1.7,3", "--target", "0,1.7,-3"]
    assert main([*args, *TINY]) == 0
    assert len(_lines(capsys)) == 1


def test_a_walking_player_is_seen_from_their_eyes_round_a_circle(gl_available, capsys):
    import esper

    from engine.bench.runner import (
        WALK_FRAMES,
        WALK_RADIUS,
        BenchOptions,
        _new_level_run,
        walk_player,
    )
    from engine.components import Player, Transform
    from engine.render.null_backend import NullBackend

    assert main(["bench", "--level", str(ONE_MIRROR), "--walk", *TINY]) == 0
    (line,) = _lines(capsys)
    assert line["walk"] is True
    opts = BenchOptions(levels=(str(ONE_MIRROR),), walk=True, size=(64, 36))
    run = _new_level_run(str(ONE_MIRROR), "default", opts, NullBackend((64, 36)))
    try:
        start = run.walk[0].copy()
        eyes = []
        for _ in range(WALK_FRAMES // 4):
            walk_player(run)
            run.engine.step()
            eyes.append(run.engine.render.main_camera().eye.copy())
        run.engine.world.activate()
        _, (_, body) = next(iter(esper.get_components(Player, Transform)))
        # a quarter lap: WALK_RADIUS to the side and as far back, the eyes with them
        assert np.allclose(body.position - start, [WALK_RADIUS, 0, WALK_RADIUS], atol=1e-4)
        assert np.allclose(eyes[-1][[0, 2]], body.position[[0, 2]], atol=0.05)
        assert len({tuple(np.round(e, 4)) for e in eyes}) == len(eyes)  # a new view every frame
    finally:
        run.engine.close()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--level", "nope.json"], "nope.json"),
        (["--level", str(ONE_MIRROR), "--eye", "0,1,0"], "--eye and --target go together"),
        (["--level", str(ONE_MIRROR), "--quality", "ultra"], "unknown --quality 'ultra'"),
        (["--level", str(ONE_MIRROR), "--cpu"], "--cpu times the bench room only"),
        (["--level", str(ONE_MIRROR), "--walk", "--eye", "0,1,0", "--target", "0,1,-1"],
         "--walk moves the player"),
        (["--mirrors", "0", "--walk"], "--walk moves the player"),
    ],
)
def test_bad_bench_input_is_one_line(args, message, capsys):
    assert main(["bench", *args, *TINY]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_the_level_table_compares_each_level_with_the_bench_room_of_its_quality():
    rows = [
        {"method": "default", "mirrors": 8, "quality": "low", "ms_median": 20.0},
        {"level": "a.json", "mirrors": 3, "quality": "low", "method": "default",
         "ms_median": 10.0, "ms_p10": 9.0, "ms_p90": 11.0},
        {"level": "b.json", "mirrors": 5, "quality": "low", "method": "default",
         "ms_median": 30.0, "ms_p10": 28.0, "ms_p90": 33.0},
    ]  # fmt: skip
    text = table(rows)
    assert "| a.json | 3 | low | 10.0 | 9.0 | 11.0 | 0.50 | yes |" in text
    assert "| b.json | 5 | low | 30.0 | 28.0 | 33.0 | 1.50 | no |" in text


def test_the_level_plot_draws_each_runs_ratios_beside_the_line_at_one(tmp_path, capsys):
    from PIL import Image

    from bench.level_table import main as level_main
    from bench.level_table import ratios

    room = {"method": "default", "mirrors": 8, "quality": "auto: medium (llvmpipe)",
            "ms_median": 20.0}  # fmt: skip
    files = []
    for name, ms, walk in (("still", 10.0, False), ("walking", 30.0, True)):
        level = {"level": "levels/a.json", "mirrors": 1, "quality": room["quality"],
                 "method": "default", "ms_median": ms, "ms_p10": ms, "ms_p90": ms, "walk": walk}
        path = tmp_path / f"{name}.jsonl"
        path.write_text(json.dumps(room) + "\n" + json.dumps(level) + "\n")
        files.append(str(path))
        assert ratios([room, level]) == {"a (auto: medium)": ms / 20.0}
    out = tmp_path / "levels.png"
    assert level_main([*files, "--plot", str(out)]) == 0
    assert "0.50 | yes" in capsys.readouterr().out
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    # matplotlib's first two colours: a bar of each run
    for colour in ((31, 119, 180), (255, 127, 14)):
        assert (np.abs(img - colour).sum(axis=-1) < 30).sum() > 500
    assert level_main([files[0], "--plot", "levels.svg"]) == 2


def test_progress_is_drawn_on_a_terminal_and_silent_otherwise():
    import io

    from engine.bench.progress import Progress

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        with Progress(4, "bench", stream) as bar:
            for _ in range(4):
                bar.step()
    assert "bench [" in tty.getvalue() and "100%" in tty.getvalue()
    assert pipe.getvalue() == ""


def test_the_bench_room_takes_up_to_32_mirrors_and_plots_time_and_memory(gl_available, tmp_path,
                                                                          capsys):  # fmt: skip
    pytest.importorskip("matplotlib")
    from engine.bench.room import MAX_MIRRORS, mirror_corners

    assert MAX_MIRRORS == 32
    corners = np.stack([mirror_corners(i) for i in range(MAX_MIRRORS)])
    assert (np.abs(corners[..., [0, 2]]) < 6).all() and (corners[..., 1] < 4).all()  # inside
    plot = tmp_path / "bench.png"
    args = ["bench", "--mirrors", "0,32", "--method", "default", "--cube", "16", "--plot", str(plot)]
    assert main([*args, *TINY]) == 0
    lines = _lines(capsys)
    assert [x["mirrors"] for x in lines] == [0, 32] and lines[1]["gpu_memory_bytes"] > 0
    assert plot.stat().st_size > 10_000
