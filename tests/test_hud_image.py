"""The HUD's image (engine/platform/hud.py) without a window: what Pillow draws,
and each distinct line rendered once."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image, ImageDraw

from engine.platform.hud import ERROR, PANEL, TEXT, Hud, font_size

LINES = ["48.2 fps  quality medium (llvmpipe)", "Tab: HUD  P: parallax  jgy()[]{}|", "ÅÉ ñ — ok", ""]
ERRORS = ["levels/x.json:3:5: unknown key 'mirorr' (did you mean 'mirror'?)"]


def drawn_directly(hud: Hud, lines: list[str], errors: list[str]) -> np.ndarray:
    """The panel and its rows drawn straight onto the image with ImageDraw.text."""
    img = Image.new("RGBA", hud.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(img)
    font, pad = hud.font(), max(4, font_size(hud.size[1]) // 3)
    step = font_size(hud.size[1]) + pad // 2
    rows = [(t, TEXT) for t in lines] + [(t, ERROR) for t in errors]
    width = min(max(draw.textlength(t, font=font) for t, _ in rows), hud.size[0] - 2 * pad)
    right, bottom = int(np.ceil(width + 2 * pad)), pad + step * len(rows) + pad // 2
    draw.rectangle((0, 0, right, bottom), fill=PANEL)
    for i, (t, colour) in enumerate(rows):
        draw.text((pad, pad + i * step), t, font=font, fill=colour)
    return np.asarray(img)


@pytest.mark.parametrize("size", [(320, 180), (1280, 720), (2560, 1440)])
def test_the_hud_image_is_what_pillow_draws_for_its_lines(size):
    hud = Hud(size=size)
    first = hud.image(LINES, ERRORS)
    np.testing.assert_array_equal(first, drawn_directly(hud, LINES, ERRORS))
    again = hud.image([*LINES[:-1], "49.0 fps"], ERRORS)  # lines from the cache, one new
    np.testing.assert_array_equal(again, drawn_directly(hud, [*LINES[:-1], "49.0 fps"], ERRORS))


def test_a_line_already_drawn_is_not_rendered_again(monkeypatch):
    hud = Hud(size=(1280, 720))
    hud.image(LINES, ERRORS)
    rendered: list[str] = []
    real = ImageDraw.ImageDraw.text

    def counting(self, xy, text, *args, **kwargs):
        rendered.append(text)
        return real(self, xy, text, *args, **kwargs)

    monkeypatch.setattr(ImageDraw.ImageDraw, "text", counting)
    hud.image([*LINES[:-1], "49.0 fps"], ERRORS)
    assert rendered == ["49.0 fps"]
