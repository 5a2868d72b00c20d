"""What every figure of a report shares: the look of a series, saving, and the check.

- :func:`series_styles`: one colour per variant and one line style and marker per setting
  (the swept values within a layout, :func:`sphkit.results.verdicts.by_setting`), so that
  every swept value has its own legend entry;
- :func:`readable_log_ticks`: plain numbers (``2``, ``3``, ``5``) on a log axis spanning
  less than a decade or two, instead of ``2×10⁰``;
- :func:`save_figure`: a PNG written whole or not at all;
- :func:`figure_problems`: what a referee would object to in a figure (an axis without a
  label or a unit, a curve outside the limits, a legend over the data, text cut off or
  overlapping). The suite renders reports and asserts that every figure has none.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sphkit.contract.output import atomic_write_bytes
from sphkit.results.verdicts import setting_label, setting_of

__all__ = [
    "LINE_STYLES",
    "MARKERS",
    "SeriesStyle",
    "check_figures",
    "figure_problems",
    "legend_labels",
    "outside_legend",
    "readable_log_ticks",
    "save_figure",
    "series_styles",
    "style_of",
]

LINE_STYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "h", "<", ">")
_UNIT = re.compile(r"\[[^\[\]]+\]")


@dataclass(frozen=True)
class SeriesStyle:
    """How the cases of one variant and setting are drawn, and their legend label."""

    colour: Any
    line: Any
    marker: str
    label: str


def series_styles(results: Iterable[Any]) -> dict[tuple[str, str], SeriesStyle]:
    """``(variant, setting label) -> style`` for the results given (case results, or
    anything with ``variant`` and ``sweep``): colours by variant and line styles and
    markers by setting, each in order of first appearance. A label says how many of the
    series' cases stopped early (``corrected (2 of 8 stopped)``)."""
    import matplotlib.pyplot as plt

    results = list(results)
    variants = list(dict.fromkeys(r.variant for r in results))
    settings = list(dict.fromkeys(setting_label(setting_of(r)) for r in results))
    cmap = plt.get_cmap("tab10")
    members: dict[tuple[str, str], list[Any]] = {}
    for r in results:
        members.setdefault((r.variant, setting_label(setting_of(r))), []).append(r)
    out = {}
    for (variant, s), mine in members.items():
        k, j = variants.index(variant), settings.index(s)
        stopped = [r for r in mine if getattr(r, "status", "completed") != "completed"]
        mark = ""
        if stopped:
            mark = f" ({stopped[0].status})" if len(mine) == 1 else f" ({len(stopped)} of {len(mine)} stopped)"
        label = (f"{variant}, {s}" if s else variant) + mark
        out[(variant, s)] = SeriesStyle(cmap(k % 10), LINE_STYLES[j % len(LINE_STYLES)], MARKERS[j % len(MARKERS)], label)
    return out


def style_of(styles: dict[tuple[str, str], SeriesStyle], result: Any) -> SeriesStyle:
    """The style of ``result``'s series."""
    return styles[(result.variant, setting_label(setting_of(result)))]


def outside_legend(fig: Any, axes: Any = None, *, title: str | None = None) -> Any:
    """A legend of the labelled artists of ``axes`` (default: all of the figure's) beside
    the axes, right of them, never over the data; ``None`` when nothing is labelled.
    The figure must use the constrained layout, which makes room for it."""
    handles, labels, seen = [], [], set()
    for ax in ([axes] if axes is not None else fig.axes):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in seen:
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    if not handles:
        return None
    return fig.legend(handles, labels, loc="outside right upper", fontsize=8, title=title, title_fontsize=8)


def _tick_text(v: float, _pos: Any = None) -> str:
    return f"{v:.3g}"


def readable_log_ticks(ax: Any, which: str = "both") -> None:
    """Plain tick labels (``2``, ``5``, ``0.02``) on the log axes of ``ax`` that span less
    than two decades, with the minor ticks labelled where no major tick would be."""
    from matplotlib import ticker

    for name in ("x", "y") if which == "both" else (which,):
        axis = ax.xaxis if name == "x" else ax.yaxis
        if axis.get_scale() != "log":
            continue
        lo, hi = sorted(ax.get_xlim() if name == "x" else ax.get_ylim())
        if lo <= 0 or math.log10(hi / lo) >= 2.0:
            continue
        axis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(ticker.FuncFormatter(_tick_text))
        axis.set_minor_formatter(ticker.NullFormatter())


def save_figure(fig: Any, path: Path) -> Path:
    """Save ``fig`` as a PNG at ``path`` through an atomic write (a full disk leaves the
    earlier figure, not half of a new one), close it, and return ``path``."""
    import matplotlib.pyplot as plt

    try:
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110)
        atomic_write_bytes(Path(path), buffer.getvalue())
    finally:
        plt.close(fig)
    return Path(path)


# -- the check ------------------------------------------------------------------------------


def legend_labels(fig: Any) -> list[str]:
    """The entries of every legend of ``fig`` (figure legends and axes legends)."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for leg in legends for t in leg.get_texts()]


def _has_data(ax: Any) -> bool:
    lines = [ln for ln in ax.get_lines() if _finite_points(ln, ax).size and ln.get_visible() and not _is_rule(ln)]
    return bool(lines or [c for c in ax.collections if len(c.get_offsets())] or ax.images)


def _is_rule(line: Any) -> bool:
    """A reference rule drawn across the axes (``axhline``/``axvline``: in axes coordinates on one side)."""
    return bool(line.get_transform() != line.axes.transData)


def _finite_points(line: Any, ax: Any) -> np.ndarray:
    x = np.asarray(line.get_xdata(), dtype=float).ravel()
    y = np.asarray(line.get_ydata(), dtype=float).ravel()
    if x.size != y.size:
        return np.zeros((0, 2))
    keep = np.isfinite(x) & np.isfinite(y)
    if ax.get_xscale() == "log":
        keep &= x > 0
    if ax.get_yscale() == "log":
        keep &= y > 0
    return np.column_stack((x[keep], y[keep]))


def _label_of_axis(ax: Any, which: str) -> str:
    """The axis label, or that of an axes sharing the axis with it (a grid of panels
    labels the outer ones only)."""
    own = ax.get_xlabel() if which == "x" else ax.get_ylabel()
    if own:
        return str(own)
    group = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    for other in group.get_siblings(ax):
        text = other.get_xlabel() if which == "x" else other.get_ylabel()
        if text:
            return str(text)
    return ""


def _texts(fig: Any) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    if fig._suptitle is not None:
        out.append(("suptitle", fig._suptitle))
    for ax in fig.axes:
        for where, t in (("title", ax.title), ("left title", ax._left_title), ("right title", ax._right_title)):
            out.append((where, t))
        out += [("x label", ax.xaxis.label), ("y label", ax.yaxis.label)]
        for which, ticks in (("x", ax.get_xticklabels()), ("y", ax.get_yticklabels())):
            out += [("tick label", t) for t in ticks if _inside(t, ax, which)]  # those outside the limits are not drawn
        out += [("text", t) for t in ax.texts]
    for leg in list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]:
        out += [("legend", leg)]
    return [(w, t) for w, t in out if t.get_visible() and (not hasattr(t, "get_text") or t.get_text())]


def _overlap(a: Any, b: Any, slack: float = 1.0) -> bool:
    return a.x0 < b.x1 - slack and b.x0 < a.x1 - slack and a.y0 < b.y1 - slack and b.y0 < a.y1 - slack


def figure_problems(fig: Any, *, name: str = "figure") -> list[str]:
    """What is wrong with ``fig`` for a paper, each as a sentence naming the panel:

    - a panel with data whose x or y axis has no label, or a label without a ``[unit]``;
    - a curve with points outside the panel's limits (the limits hide part of it);
    - a legend over a panel (legends go beside the data);
    - text (a title, a label, a tick label, a legend) outside the figure, or two titles
      overlapping;
    - a log axis whose tick labels are powers of ten times a factor (``2×10⁰``) or that
      has fewer than two labelled ticks.
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    bounds = fig.bbox
    problems: list[str] = []
    panels = [ax for ax in fig.axes if ax.get_visible() and _has_data(ax)]
    for k, ax in enumerate(panels, 1):
        where = f"{name}, panel {k}" + (f" ({ax.get_title()})" if ax.get_title() else "")
        for which in ("x", "y"):
            label = _label_of_axis(ax, which)
            if not label:
                problems.append(f"{where}: the {which} axis has no label")
            elif not _UNIT.search(label):
                problems.append(f"{where}: the {which} axis label {label!r} gives no [unit]")
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        for line in ax.get_lines():
            if _is_rule(line) or not line.get_visible():
                continue
            pts = _finite_points(line, ax)
            if not pts.size:
                continue
            tx, ty = 1e-9 * max(abs(x1 - x0), abs(x1), 1e-300), 1e-9 * max(abs(y1 - y0), abs(y1), 1e-300)
            out = (pts[:, 0] < x0 - tx) | (pts[:, 0] > x1 + tx) | (pts[:, 1] < y0 - ty) | (pts[:, 1] > y1 + ty)
            if out.any():
                problems.append(f"{where}: {int(out.sum())} point(s) of the curve {line.get_label()!r} lie outside the limits")
        for which in ("x", "y"):
            axis = ax.xaxis if which == "x" else ax.yaxis
            if axis.get_scale() != "log":
                continue
            labels = [t.get_text() for t in (axis.get_majorticklabels() + axis.get_minorticklabels()) if t.get_text() and _inside(t, ax, which)]
            if len(labels) < 2:
                problems.append(f"{where}: the log {which} axis has {len(labels)} labelled tick(s)")
            if any(re.search(r"\\times\s*10\^\{?0\}?", t) for t in labels):
                problems.append(f"{where}: the log {which} axis labels its ticks as multiples of 10^0 ({', '.join(labels)})")
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for k, ax in enumerate(panels, 1):
            if _overlap(box, ax.get_window_extent(renderer)):
                problems.append(f"{name}: a legend lies over panel {k}")
    titles = []
    for what, text in _texts(fig):
        box = text.get_window_extent(renderer)
        if box.x0 < bounds.x0 - 1 or box.x1 > bounds.x1 + 1 or box.y0 < bounds.y0 - 1 or box.y1 > bounds.y1 + 1:
            shown = text.get_text() if hasattr(text, "get_text") else "legend"
            problems.append(f"{name}: the {what} {shown!r} is cut off at the figure's edge")
        if what in ("title", "suptitle", "left title", "right title"):
            titles.append((text.get_text(), box))
    for a in range(len(titles)):
        for b in range(a + 1, len(titles)):
            if _overlap(titles[a][1], titles[b][1]):
                problems.append(f"{name}: the titles {titles[a][0]!r} and {titles[b][0]!r} overlap")
    return problems


def _inside(tick: Any, ax: Any, which: str) -> bool:
    """Whether a tick label's tick lies within the axis limits (matplotlib keeps labels of
    ticks outside them, not drawn)."""
    x, y = tick.get_position()
    lo, hi = sorted(ax.get_xlim() if which == "x" else ax.get_ylim())
    v = x if which == "x" else y
    if (ax.get_xscale() if which == "x" else ax.get_yscale()) == "log":
        if v <= 0 or lo <= 0:
            return False
        lo, hi, v = math.log10(lo), math.log10(hi), math.log10(v)
    slack = 1e-9 * (hi - lo)
    return bool(lo - slack <= v <= hi + slack)


def check_figures(figures: Sequence[tuple[str, Any]]) -> list[str]:
    """:func:`figure_problems` of each ``(name, figure)``."""
    return [p for name, fig in figures for p in figure_problems(fig, name=name)]
