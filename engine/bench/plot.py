"""Plots of ``funhouse bench`` results (matplotlib, an optional dependency)."""

from __future__ import annotations

import numpy as np

from engine.errors import FunhouseError

LABEL_KEYS = ("method", "update", "parallax", "quality")  # what tells the lines apart
MIB = 1024 * 1024


def check_plotting() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise FunhouseError(
            "--plot needs matplotlib (pip install 'funhouse[plot]' or pip install matplotlib)"
        ) from None


def plot_results(results: list[dict], path: str, title: str | None = None) -> None:
    """Against the mirror count, one line per configuration: ms/frame (median,
    p10..p90 bars) and the mirrors' GPU memory. A level, which has one mirror
    count, is a dashed line across the time plot."""
    check_plotting()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, mem) = plt.subplots(1, 2, figsize=(11, 4.5), dpi=120,
                                  gridspec_kw={"width_ratios": [3, 2]})  # fmt: skip
    room = [r for r in results if "level" not in r]
    varying = [k for k in LABEL_KEYS if len({r.get(k) for r in room}) > 1] or ["method"]
    for key in sorted({tuple(str(r.get(k)) for k in varying) for r in room}):
        rows = sorted((r for r in room if tuple(str(r.get(k)) for k in varying) == key),
                      key=lambda r: r["mirrors"])  # fmt: skip
        x = [r["mirrors"] for r in rows]
        y = np.array([r["ms_median"] for r in rows])
        err = np.array([[m - r["ms_p10"], r["ms_p90"] - m] for r, m in zip(rows, y)]).T
        label = ", ".join(key)
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
        mem.plot(x, [r.get("gpu_memory_bytes", 0) / MIB for r in rows], marker="o", label=label)
    for r in results:
        if "level" in r:
            name = r["level"].replace("\\", "/").rsplit("/", 1)[-1]
            ax.axhline(r["ms_median"], ls="--", lw=1, color="grey")
            ax.annotate(f"{name} ({r['method']}, {r['quality']})", (0, r["ms_median"]),
                        fontsize=7, va="bottom", color="dimgrey")  # fmt: skip
    ticks = sorted({r["mirrors"] for r in room})
    for a, ylabel in ((ax, "ms / frame (median, p10-p90)"), (mem, "mirrors' GPU memory, MiB")):
        a.set_xlabel("mirrors M")
        a.set_ylabel(ylabel)
        a.set_xticks(ticks)
        a.set_ylim(bottom=0)
        a.grid(alpha=0.3)
    if room:
        ax.legend(fontsize=8)
    if title is None and results:
        r = results[0]
        title = f"bench room, {r.get('size', '')}, cube {r.get('cube', '')}, {r['renderer']}"
    fig.suptitle(title or "bench room", fontsize=9)
    fig.tight_layout()
    try:
        fig.savefig(path)
    except OSError as exc:
        raise FunhouseError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
