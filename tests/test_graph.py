"""The render graph orders passes by what they read and write, and drops the unused."""

from __future__ import annotations

import pytest

from engine.render.graph import GraphError, RenderGraph, RenderPass


def names(passes):
    return [p.name for p in passes]


def test_readers_run_after_writers_whatever_the_insertion_order():
    g = RenderGraph()
    g.add(RenderPass("main", "scene", reads=("cube:a", "planar:b"), writes=("frame",)))
    g.add(RenderPass("planar", "scene", reads=("cube:a",), writes=("planar:b",)))
    g.add(RenderPass("capture", "scene", writes=("cube:a",)))
    assert names(g.compile()) == ["capture", "planar", "main"]


def test_pass_whose_output_nobody_reads_is_dropped():
    g = RenderGraph()
    g.add(RenderPass("capture:unseen", "scene", writes=("cube:unseen",)))
    g.add(RenderPass("capture:seen", "scene", writes=("cube:seen",)))
    g.add(RenderPass("main", "scene", reads=("cube:seen",), writes=("frame",)))
    assert names(g.compile()) == ["capture:seen", "main"]


def test_dropping_is_transitive():
    g = RenderGraph()
    g.add(RenderPass("a", "scene", writes=("x",)))
    g.add(RenderPass("b", "scene", reads=("x",), writes=("y",)))
    g.add(RenderPass("main", "scene", writes=("frame",)))
    assert names(g.compile()) == ["main"]


def test_history_is_read_before_it_is_overwritten():
    # A recursive capture reads last frame's front cube; the swap writes the new one.
    g = RenderGraph()
    g.add_history(["cube:a:front"])
    g.add(RenderPass("swap", "swap", reads=("cube:a:back",), writes=("cube:a:front",)))
    g.add(RenderPass("main", "scene", reads=("cube:a:back",), writes=("frame",)))
    g.add(RenderPass("capture", "scene", reads=("cube:a:front",), writes=("cube:a:back",)))
    order = names(g.compile())
    assert order.index("capture") < order.index("swap")
    assert order.index("capture") < order.index("main")


def test_cycle_is_an_error_naming_the_passes():
    g = RenderGraph()
    g.add(RenderPass("a", "scene", reads=("y",), writes=("x",)))
    g.add(RenderPass("b", "scene", reads=("x",), writes=("y",)))
    g.add(RenderPass("main", "scene", reads=("x",), writes=("frame",)))
    with pytest.raises(GraphError, match="cycle: a, b"):
        g.compile()


def test_two_writers_of_one_resource_is_an_error():
    g = RenderGraph()
    g.add(RenderPass("a", "scene", writes=("frame",)))
    g.add(RenderPass("b", "scene", writes=("frame",)))
    with pytest.raises(GraphError, match="written by both 'a' and 'b'"):
        g.compile()


def test_a_pass_reading_what_it_writes_depends_on_nothing_but_its_writers():
    # a commit copies layers within the recursive pool: it reads and writes "cube:front"
    g = RenderGraph()
    g.add(RenderPass("capture", "scene", writes=("cube:back",)))
    g.add(RenderPass("commit", "commit", reads=("cube:back", "cube:front"), writes=("cube:front",)))
    g.add(RenderPass("main", "scene", reads=("cube:front",), writes=("frame",)))
    assert names(g.compile()) == ["capture", "commit", "main"]


def test_a_cycle_names_only_the_passes_left_waiting():
    g = RenderGraph()
    g.add(RenderPass("sky", "scene", writes=("s",)))
    g.add(RenderPass("a", "scene", reads=("y", "s"), writes=("x",)))
    g.add(RenderPass("b", "scene", reads=("x",), writes=("y",)))
    g.add(RenderPass("main", "scene", reads=("x",), writes=("frame",)))
    with pytest.raises(GraphError) as err:
        g.compile()
    assert str(err.value) == "render passes depend on each other in a cycle: a, b, main"


def test_a_pass_shows_its_name_and_resources():
    p = RenderPass("main", "scene", reads=("cube:a", "planar:b"), writes=("frame",))
    assert repr(p) == "RenderPass('main', reads=['cube:a', 'planar:b'], writes=['frame'])"
