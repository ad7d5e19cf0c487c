"""Quality presets: auto's choice per renderer, and what each preset changes on screen."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.gpu_memory import TEXTURE_SIZE
from engine.paths import levels_dir
from engine.render.quality import PRESETS, choose, is_software
from game.cli import main

SHOWCASE = levels_dir() / "showcase.json"


@pytest.mark.parametrize(
    "renderer, software",
    [("llvmpipe (LLVM 15.0.6, 256 bits)", True), ("softpipe", True),
     ("SwiftShader Device (Subzero)", True), ("NVIDIA GeForce RTX 4090/PCIe/SSE2", False),
     ("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.7, DRM 3.54)", False)],
)  # fmt: skip
def test_auto_is_medium_on_a_software_rasteriser_and_high_on_a_gpu(renderer, software):
    assert is_software(renderer) is software
    q = choose("auto", renderer)
    assert q.name == ("medium" if software else "high")
    assert q.label.startswith(f"auto: {q.name} (") and "LLVM" not in q.label
    assert choose("low", renderer).label == "low"


def test_no_preset_below_high_pays_for_what_a_cpu_cannot_afford():
    for name, q in PRESETS.items():
        if name != "high":
            assert q.anisotropy == 1.0 and not q.cube_mips
    assert PRESETS["high"].anisotropy > 1.0 and PRESETS["high"].cube_mips


def test_low_halves_the_cube_sizes_but_never_below_the_schemas_least():
    sizes = PRESETS["low"].cube_sizes(np.array([256, 48, 16], np.int32))
    assert sizes.tolist() == [128, 24, 16]
    same = np.array([256], np.int32)
    assert PRESETS["medium"].cube_sizes(same) is same


def test_unknown_quality_is_refused():
    with pytest.raises(ValueError, match="unknown quality 'ultra'"):
        choose("ultra", "llvmpipe")


def test_render_quality_changes_what_the_mirrors_show(tmp_path, gl_context):
    shots = {}
    for q in ("low", "high"):
        out = tmp_path / f"{q}.png"
        args = ["render", str(SHOWCASE), "-o", str(out), "--size", "320x180", "--quality", q]
        assert main(args) == 0
        shots[q] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    diff = np.abs(shots["low"] - shots["high"]).max(axis=-1)
    assert 0.002 < (diff > 8).mean() < 0.2  # the mirrors (half-size cubes), not the room


@pytest.mark.parametrize("quality", ["low", "medium", "high"])
def test_a_levels_textures_are_filtered_as_the_preset_says(quality, gl_context):
    # Trilinear filtering and anisotropy cost llvmpipe per textured pixel: only
    # high blends two mip levels; low and medium take the nearest texel of the
    # nearest level when minified (bilinear when magnified, up close).
    import moderngl

    from engine.app import Engine
    from engine.gl.backend import GLBackend
    from engine.level.loader import load_level

    backend = GLBackend(gl_context, quality=quality)
    e = Engine(backend, size=(64, 36))
    e.load(load_level(SHOWCASE))
    e.step()
    preset = PRESETS[quality]
    textures = backend.images.textures
    assert textures is not None
    mip = moderngl.LINEAR_MIPMAP_LINEAR if quality == "high" else moderngl.NEAREST_MIPMAP_NEAREST
    assert textures.filter == (mip, moderngl.LINEAR)
    assert textures.anisotropy == preset.anisotropy == (8.0 if quality == "high" else 1.0)
    assert textures.size[:2] == (TEXTURE_SIZE, TEXTURE_SIZE)  # what the memory check counts
    e.close()
    backend.release()
    assert gl_context.error == "GL_NO_ERROR"


def test_unknown_quality_lists_the_choices_and_a_renderer_is_named_without_its_details():
    with pytest.raises(ValueError) as err:
        choose("ultra", "llvmpipe")
    assert str(err.value) == "unknown quality 'ultra' (use auto, low, medium, high)"
    assert choose("high", "llvmpipe (LLVM 15.0.7, 256 bits)").renderer == "llvmpipe"
    assert (
        choose("high", "NVIDIA GeForce RTX 4090/PCIe/SSE2").renderer
        == "NVIDIA GeForce RTX 4090/PCIe/SSE2"
    )
    assert choose("high", "").renderer == ""


def test_scaled_cube_sizes_are_whole_pixels():
    sizes = choose("low", "llvmpipe").cube_sizes(np.array([256, 100, 17], np.int32))
    assert sizes.dtype.kind == "i" and sizes.tolist() == [128, 50, 16]


def test_below_high_a_highlight_fainter_than_the_floor_is_not_drawn():
    # docs: below high a highlight fainter than FAINT_SPECULAR (0.1: the room's 0.05
    # sheen) is matte; high draws every specular above 0; a specular of 0 never shines.
    specular = [0.0, 0.05, 0.1, 0.5, 1.0, 2.0]
    assert PRESETS["high"].shines(specular).tolist() == [False, True, True, True, True, True]
    for name in ("low", "medium"):
        assert PRESETS[name].min_specular == 0.1
        shiny = PRESETS[name].shines(np.array(specular))  # float64: 0.1 exactly at the floor
        assert shiny.tolist() == [False, False, True, True, True, True]
