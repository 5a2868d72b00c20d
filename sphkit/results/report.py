"""The study report: Markdown and PNG figures built from stored results only.

``write_report(root, registry)`` reads every case directory under ``root``
(``status.json``, ``config.yaml``, ``series.csv``, ``metrics.json``, the
snapshots) and writes ``report.md`` and ``figures/*.png``. It runs nothing, so
``sphkit report DIR`` regenerates a report at any time.

Cases are grouped by *layout* (their scene and run sweep values, seeds set aside:
the seeds of a layout are repetitions, see :mod:`sphkit.results.verdicts`). Within a layout,
the swept scheme values (e.g. ``scheme.h_factor``) make *settings*, and at each setting the
variants are compared: their ranking by the scene's primary error (and whether
it survives the alternative measures), the mean and spread over seeds of every error
at every output time, and the fraction of seeds in which one variant beats another.
Every figure draws a variant in one colour and a setting in one line style and marker,
each with its legend entry, beside the axes (:mod:`sphkit.results.figures`).
The scene's report hints (its primary error metric, the time series worth plotting,
a reference outline for particle plots) decide the figures; for the elliptical drop
these are the paper's Figure 1 (initial particles, error of ``ab`` against time),
Figure 2 (particles at the output times) and the semi-axes against the analytic
solution. When the study's ``report.claim`` gives rules, the section "The paper's
claim" states each rule and its verdict per layout. When the results carry energy
accounting (series ``E_drift``; summary ``E_drift_end``, ``E_drift_max``,
``energy_balance``), the section "Energy" shows the drift of every case and the
energy-balance residual of every variant. When the study sweeps the resolution, the section
"Convergence with resolution" gives the observed and fitted orders of every error measure
per variant (:mod:`sphkit.results.convergence`). Every report ends with speed against error.

The rules given to :func:`write_report` are stored in ``report_settings.json`` beside
the report, so that ``sphkit report DIR`` decides the same rules again.
"""

from __future__ import annotations

import datetime as _dt
import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sphkit.results import convergence, figures, pareto
from sphkit.contract.output import OutputError, atomic_write_text, read_json, read_table, read_vtu, write_json
from sphkit.contract.registry import Registry
from sphkit.run.casedir import CaseResult, collect_results
from sphkit.contract.scene import ReportHints
from sphkit.study import ComponentSpec, instantiate, read_yaml
from sphkit.study.axes import sweep_leaves
from sphkit.study.model import ClaimRule
from sphkit.results.figures import outside_legend, readable_log_ticks, series_styles, style_of
from sphkit.results.verdicts import (
    Spread,
    by_layout,
    by_setting,
    coordinates,
    decide,
    is_seed,
    format_time,
    layout_label,
    rule_statement,
    seed_of,
    seed_statistics,
    series_label,
    setting_label,
    setting_of,
    value_at,
    win_fractions,
)

SETTINGS_FILE = "report_settings.json"
#: Whole-run numbers of the energy accounting, and its time series column.
ENERGY_SUMMARY = ("E_drift_end", "E_drift_max", "energy_balance")
ENERGY_SERIES = "E_drift"


@dataclass
class _Case:
    result: CaseResult
    config: dict[str, Any]
    series: Any  # a pandas DataFrame (empty when the case wrote none)

    @property
    def group(self) -> str:
        return layout_label(self.result)

    @property
    def seed(self) -> tuple[Any, ...]:
        return seed_of(self.result)

    @property
    def setting(self) -> str:
        """The swept values within the layout (the scheme's), ``""`` for none."""
        return setting_label(setting_of(self.result))

    @property
    def key(self) -> tuple[str, str]:
        """What the case is one seed of: its variant and setting."""
        return self.result.variant, self.setting

    @property
    def label(self) -> str:
        return series_label(self.result)


def _by_setting(members: list[_Case]) -> list[tuple[str, list[_Case]]]:
    """The cases of one layout by setting (:func:`~sphkit.results.verdicts.by_setting`)."""
    by_result = {id(c.result): c for c in members}
    return [(setting_label(s), [by_result[id(r)] for r in rs]) for s, rs in by_setting([c.result for c in members])]


def _slug(text: str, k: int) -> str:
    keep = "".join(ch if ch.isalnum() else "_" for ch in text.lower())
    keep = "_".join(p for p in keep.split("_") if p)[:40]
    return f"g{k}_{keep}" if keep else f"g{k}"


def _load(root: Path) -> list[_Case]:
    cases = []
    for res in _in_study_order(root, collect_results(root)):
        cfg_file = res.directory / "config.yaml"
        config = read_yaml(cfg_file) if cfg_file.exists() else {}
        series_file = res.directory / "series.csv"
        series = read_table(series_file) if series_file.exists() else pd.DataFrame()
        cases.append(_Case(res, config, series))
    return cases


def _in_study_order(root: Path, results: list[CaseResult]) -> list[CaseResult]:
    """The results in the order of ``summary.csv`` (the study's order), others after them."""
    summary = root / "summary.csv"
    if not summary.exists():
        return results
    try:
        order = {case: k for k, case in enumerate(read_table(summary).get("case", []))}
    except (OSError, ValueError):
        return results
    return sorted(results, key=lambda r: order.get(r.case_id, len(order)))


def _hints(case: _Case, registry: Registry | None) -> ReportHints:
    if registry is None or not case.config.get("scene"):
        return ReportHints()
    try:
        scene = instantiate(registry, "scene", ComponentSpec.from_yaml(case.config["scene"]))
        return scene.build().hints
    except Exception:  # noqa: BLE001 - a report must still be written without hints
        return ReportHints()


def _settings(root: Path, claim: Sequence[Any] | None, reference_points: str | None) -> tuple[list[Any], str | None]:
    """The claim rules to decide and the reference-points file: those given (stored for
    the next ``sphkit report``), else those stored with the results, else none."""
    settings = root / SETTINGS_FILE
    stored = read_json(settings) if settings.exists() else {}
    if claim is not None:
        rules = [r if isinstance(r, ClaimRule) else ClaimRule.model_validate(r) for r in claim]
    else:
        rules = [ClaimRule.model_validate(r) for r in stored.get("claim", [])]
    refs = reference_points if claim is not None or reference_points is not None else stored.get("reference_points")
    if claim is not None or reference_points is not None:
        write_json(settings, {"claim": [r.model_dump(mode="json") for r in rules], "reference_points": refs})
    return rules, refs


def _references(path: str | None, error: str) -> tuple[list[pareto.Point], str]:
    """The study's reference points (``report.reference_points``) and a line saying where
    they come from, or why there are none."""
    if path is None:
        return [], ""
    if not Path(path).exists():
        return [], (
            f"Reference points: `{path}` (the study's `report.reference_points`) does not exist, so no other code's "
            "runs are shown; `python benchmarks/pysph_pareto_points.py` makes it where PySPH is installed."
        )
    refs = pareto.read_reference_points(path, error)
    return refs, f"Reference points from `{path}` ({len(refs)} run{'s' if len(refs) != 1 else ''})."


def write_report(
    root: Path,
    registry: Registry | None = None,
    title: str | None = None,
    claim: Sequence[Any] | None = None,
    reference_points: str | None = None,
) -> Path:
    """Write ``report.md`` and its figures for the study results in ``root``.

    ``claim`` is the study's ``report.claim`` rules (:class:`~sphkit.study.model.ClaimRule`
    or their mappings); ``None`` decides the rules stored by the last report of ``root``.
    ``reference_points`` is the study's ``report.reference_points`` (a CSV file of another
    code's runs, :func:`sphkit.results.pareto.read_reference_points`), stored the same way.

    Raises
    ------
    OutputError
        When a file of the report cannot be written (a read-only root, a full disk),
        naming it; the figures and ``report.md`` are each written whole or not at all.
    """
    try:
        return _write_report(root, registry, title, claim, reference_points)
    except OSError as exc:  # matplotlib writing a figure, a directory that cannot be made
        where = f" {exc.filename}" if exc.filename else f" the report in {root}"
        raise OutputError(f"cannot write{where}: {exc.strerror or exc}", exc.errno) from None


def _save_figure(fig: Any, path: Path) -> None:
    """Save ``fig`` (:func:`sphkit.results.figures.save_figure`: whole or not at all)."""
    figures.save_figure(fig, path)


def _write_report(
    root: Path,
    registry: Registry | None,
    title: str | None,
    claim: Sequence[Any] | None,
    reference_points: str | None,
) -> Path:
    import matplotlib  # here, not at the top: matplotlib takes a second to import and only the report needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: F401  (imported for its side effect of backend setup)

    root = Path(root)
    cases = _load(root)
    rules, reference_file = _settings(root, claim, reference_points)
    figdir = root / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    study_name = next((c.config.get("study") for c in cases if c.config.get("study")), root.name)
    lines = [f"# {title or study_name}", ""]
    lines.append(
        f"Generated {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')} from the results in `{root}` "
        f"({len(cases)} case{'s' if len(cases) != 1 else ''}). Regenerate with `sphkit report {root}`."
    )
    lines.append("")
    if not cases:
        lines.append("No finished cases yet.")
        path = root / "report.md"
        atomic_write_text(path, "\n".join(lines) + "\n")
        return path

    hints = _hints(cases[0], registry)
    primary = hints.primary_error
    alternatives = _alternatives(primary, hints.alternative_errors, rules)
    groups: dict[str, list[_Case]] = defaultdict(list)
    for c in cases:
        groups[c.group].append(c)

    if primary:
        lines += _measures_text(primary, alternatives)
    if rules:
        lines += _claim_section(rules, cases)
    lines += _summary_table(cases, primary, alternatives)
    lines += _energy_section(cases, groups, figdir)
    lines += _noise_section(cases, groups, figdir)
    for k, (label, members) in enumerate(groups.items(), 1):
        slug = _slug(label, k)
        lines += ["", f"## {label}", ""]
        lines += _group_text(members, primary, alternatives)
        lines += _statistics_tables(members, primary, alternatives)
        figs = []
        error_series = hints.error_series or primary
        if error_series:
            figs.append(_figure_initial_and_error(members, error_series, figdir / f"{slug}_fig1_initial_and_error.png", label))
        shown = label + (", the first seed of each variant" if len({c.seed for c in members}) > 1 else "")
        figs.append(_figure_particles(_one_per_series(members), hints, figdir / f"{slug}_fig2_particles.png", shown))
        for j, (ftitle, cols, refs) in enumerate(hints.series):
            figs.append(_figure_series(members, ftitle, cols, refs, figdir / f"{slug}_series_{j}.png", label))
        for caption, fig in figs:
            if fig is not None:
                lines += [f"![{caption}](figures/{fig.name})", "", f"*{caption}*", ""]
    measures = list(dict.fromkeys(m for m in (primary, *alternatives, *hints.convergence) if m))
    tables = {c.result.directory: (c.series if not c.series.empty else None) for c in cases}
    lines += convergence.section(
        [c.result for c in cases], measures, figdir, number=lambda v: _fmt(v, 3), read=lambda r: tables.get(r.directory)
    )
    lines += ["", "## Speed against error", ""]
    lines += _speed_table(cases, primary)
    caption, fig = _figure_speed(cases, primary, figdir / "speed_vs_error.png")
    if fig is not None:
        lines += ["", f"![{caption}](figures/{fig.name})", "", f"*{caption}*"]
    # -- the cheapest scheme for a given error (sphkit.results.pareto) --------------------------
    if primary:
        rows = [{"variant": c.label, "group": _layout_text(c), "apart": repr(sorted(map(str, coordinates(c.result).items()))),
                 "particles": c.result.n_particles, "case": c.result.case_id,
                 "wall_time": c.result.wall_time, **{m: _final_error(c, m) for m in (primary, *alternatives)}} for c in cases]
        refs, refs_note = _references(reference_file, primary)
        lines += ["", *pareto.section(rows, primary, figdir / "pareto.png", refs, refs_note, alternatives)]
    path = root / "report.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    _remove_stale_figures(figdir, "\n".join(lines))
    return path


def _remove_stale_figures(figdir: Path, text: str) -> None:
    """Delete the figures of an earlier report that this one does not show (``figures/``
    holds the report's figures only)."""
    for png in figdir.glob("*.png"):
        if f"(figures/{png.name})" not in text:
            png.unlink(missing_ok=True)


def _alternatives(primary: str | None, declared: Sequence[str], rules: Sequence[Any]) -> list[str]:
    """The other measures of the primary error: those the scene declares
    (``ReportHints.alternative_errors``), then those the claim rules name (``also``)."""
    out: list[str] = [m for m in dict.fromkeys(declared) if m != primary]
    for rule in rules:
        if rule.measure == primary:
            out += [m for m in rule.also if m not in out and m != primary]
    return out


def _one_per_series(members: list[_Case]) -> list[_Case]:
    """The first case (lowest seed) of each variant and setting."""
    seen: dict[tuple[str, str], _Case] = {}
    for c in sorted(members, key=lambda c: tuple(str(s) for s in c.seed)):
        seen.setdefault(c.key, c)
    order = list(dict.fromkeys(c.key for c in members))
    return [seen[v] for v in order]


# -- tables -----------------------------------------------------------------------------


def _fmt(v: Any, digits: int = 4) -> str:
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if v == 0.0:
            return "0"
        if abs(v) >= 1e4 or abs(v) < 1e-3:
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def _pct(v: float | None, signed: bool = True) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    return f"{v * 100:+.2f} %" if signed else f"{v * 100:.2f} %"


def _output_times(cases: list[_Case]) -> list[str]:
    times: set[str] = set()
    for c in cases:
        times |= set(c.result.outputs)
    return sorted(times, key=float)


def _measures_text(primary: str, alternatives: list[str]) -> list[str]:
    text = (
        f"**Measures.** Methods are ranked by |{primary}|, the scene's primary error"
        + (f"; each ranking is shown again by {', '.join(f'|{a}|' for a in alternatives)}, and the report says whether it survives." if alternatives else ".")
    )
    return [text, "", "Errors are relative (0.01 = 1 %), against the exact solution.", ""]


def _axis_columns(cases: list[_Case]) -> list[tuple[str, str]]:
    """The swept values of the study as table columns, ``(leaf path, header)``: every
    coordinate (with its unit), then the seeds."""
    leaves: dict[str, tuple[bool, str | None]] = {}
    for c in cases:
        for path in _leaf_values(c):
            leaves.setdefault(path, (is_seed(path, c.result.axes), c.result.axes.get(path, {}).get("unit")))
    out = []
    for path, (_, unit) in sorted(leaves.items(), key=lambda kv: kv[1][0]):
        short = path.split(".", 1)[1] if "." in path else path
        out.append((path, short + (f" [{unit}]" if unit else "")))
    return out


def _leaf_values(c: _Case) -> dict[str, Any]:
    """A case's swept values by leaf path, seeds included."""
    return sweep_leaves(c.result.sweep)


def _distinct_texts(values: Sequence[float | None], digits: int = 3) -> list[str]:
    """The numbers printed with the fewest significant digits (at least ``digits``, at
    most 10) that print distinct values distinctly; ``—`` for a missing one."""
    finite = sorted({v for v in values if v is not None and math.isfinite(v)})
    for d in range(digits, 11):
        if len({_fmt(v, d) for v in finite}) == len(finite):
            break
    return ["—" if v is None else _fmt(v, d) for v in values]


def _summary_table(cases: list[_Case], primary: str | None, alternatives: list[str]) -> list[str]:
    """The cases with what ranks them: their swept values, status, size, cost and the
    error measures at the last output time; every other number is in ``summary.csv``."""
    times = _output_times(cases)
    leaves = [_leaf_values(c) for c in cases]
    axes, same = [], []
    for path, header in _axis_columns(cases):
        values = {repr(mine.get(path)) for mine in leaves}
        (axes if len(values) > 1 else same).append((path, header))
    measures = [m for m in (primary, *alternatives) if m]
    last = float(times[-1]) if times else None
    head = ["case", "variant", *[h for _, h in axes], "status", "particles", "steps", "stepping time [s]", "particle-steps/s"]
    head += [f"{m} at {format_time(last)}" for m in measures] if last is not None else []
    columns: list[list[str]] = [[c.result.case_id for c in cases], [c.result.variant for c in cases]]
    for path, _ in axes:
        values = [mine.get(path) for mine in leaves]
        if all(isinstance(v, int | float) and not isinstance(v, bool) or v is None for v in values) and any(isinstance(v, float) for v in values):
            columns.append(_distinct_texts([None if v is None else float(v) for v in values]))
        else:
            columns.append(["—" if v is None else str(v) for v in values])
    columns.append([c.result.status for c in cases])
    columns.append([str(c.result.n_particles) for c in cases])
    columns.append([str(c.result.steps) for c in cases])
    columns.append(_distinct_texts([c.result.wall_time for c in cases]))
    rates = [c.result.n_particles * c.result.steps / c.result.wall_time if c.result.wall_time > 0 else 0.0 for c in cases]
    columns.append(_distinct_texts(rates))
    if last is not None:
        for m in measures:
            columns.append(_distinct_texts([value_at(c.result, m, last) for c in cases]))
    out = ["## Summary", ""]
    if same:
        out += ["Every case has " + ", ".join(f"{h.split(' [')[0]} = {leaves[0].get(p)}" + (f" {h.split(' [')[1][:-1]}" if " [" in h else "") for p, h in same) + ".", ""]
    out += [_row(head), "|" + "---|" * len(head)]
    out += [_row([col[k] for col in columns]) for k in range(len(cases))]
    out += [
        "",
        "A dash marks a value the case does not have (an output time it did not reach). Every other number "
        "(each output time, the whole-run summaries, start-up and compilation times) is in `summary.csv`.",
    ]
    return out


def _ranking(members: list[_Case], measure: str, time: float) -> list[tuple[float, str, int, int]]:
    """Variants by mean |measure| at ``time`` over the seeds that reached it:
    ``(mean, variant, seeds reached, seeds)``, smallest first; variants that reached it in
    no seed are left out. ``members`` are the cases of one setting."""
    out = []
    for variant in dict.fromkeys(c.result.variant for c in members):
        mine = [c for c in members if c.result.variant == variant]
        values = [abs(v) for c in mine if (v := value_at(c.result, measure, time)) is not None]
        if values:
            out.append((sum(values) / len(values), variant, len(values), len(mine)))
    return sorted(out)


def _group_text(members: list[_Case], primary: str | None, alternatives: list[str]) -> list[str]:
    out: list[str] = []
    times = _output_times(members)
    settings = _by_setting(members)
    for setting, mine in settings:
        at = f"At {setting}: " if setting else ""
        if primary and times and not any(primary in c.result.summary for c in mine):
            t_last = float(times[-1])
            ranked = _ranking(mine, primary, t_last)
            if ranked:
                over = ", mean over the seeds that got there" if any(n > 1 for *_, n in ranked) else ""
                out.append(at + f"|{primary}| at {format_time(t_last)}{over}, smallest first: " + _ranked_text(ranked) + ".")
                order = [v for _, v, _, _ in ranked]
                for alt in alternatives:
                    other = _ranking(mine, alt, t_last)
                    same = "the same order" if [v for _, v, _, _ in other] == order else "a different order"
                    out.append(f"By |{alt}|: {_ranked_text(other)} ({same}).")
        elif primary:
            ranked = [(err, c.result.variant, 1, 1) for c in mine if (err := _final_error(c, primary)) is not None]
            if ranked:
                ranked.sort()
                out.append(at + f"|{primary}| over the run, smallest first: " + ", ".join(f"{v} {_fmt(e, 3)}" for e, v, _, _ in ranked) + ".")
        if len(settings) > 1:
            out.append("")
    out += [""] if out and out[-1] != "" else []
    for series in dict.fromkeys(c.key for c in members):
        mine_r = [c.result for c in members if c.key == series]
        bad = [r for r in mine_r if r.status != "completed"]
        if not bad:
            continue
        name = series_label(bad[0])
        if len(mine_r) == 1:
            r = bad[0]
            out.append(f"- **{name}** is {r.status} at t = {_fmt(r.t_reached, 4)} s: {r.reason}")
        else:
            statuses = ", ".join(sorted({r.status for r in bad}))
            t_lo, t_hi = min(r.t_reached for r in bad), max(r.t_reached for r in bad)
            out.append(
                f"- **{name}** is {statuses} in {len(bad)} of {len(mine_r)} seeds, at t = {format_time(t_lo)}"
                + (f" to {format_time(t_hi)}" if t_hi > t_lo else "")
                + f" (first reason: {bad[0].reason})"
            )
    out.append("")
    return out


def _ranked_text(ranked: list[tuple[float, str, int, int]]) -> str:
    return ", ".join(f"{v} {_pct(e, signed=False)}" + (f" ({k} of {n} seeds)" if n > 1 and k < n else "") for e, v, k, n in ranked)


def _error_columns(members: list[_Case], primary: str | None, alternatives: list[str]) -> list[str]:
    """The primary error, its alternatives, then every other output column with ``error``
    in its name (not the initial offsets, which are whole-run numbers)."""
    seen: dict[str, None] = dict.fromkeys(k for k in (primary, *alternatives) if k)
    for c in members:
        for values in c.result.outputs.values():
            for k in values:
                if "error" in k:
                    seen.setdefault(k, None)
    return list(seen)


def _statistics_tables(members: list[_Case], primary: str | None, alternatives: list[str]) -> list[str]:
    """Mean ± std [min, max] of every error over the seeds, per variant, setting and output
    time, and the fraction of seeds where each variant beats each other at the same setting
    (by the primary and the alternatives, at the last output time)."""
    seeds = {c.seed for c in members}
    if len(seeds) < 2 or not primary:
        return []
    times = [float(t) for t in _output_times(members)]
    columns = _error_columns(members, primary, alternatives)
    if not times or not columns:
        return []
    settings = _by_setting(members)
    head = ["variant", *(["setting"] if any(s for s, _ in settings) else []), "t", "seeds reached", *columns]
    out = [
        f"Over the {len(seeds)} seeds: mean ± standard deviation [smallest, largest] of each error, over the seeds "
        "that reached the time.",
        "",
        _row(head),
        "|" + "---|" * len(head),
    ]
    for setting, mine in settings:
        stats = seed_statistics([c.result for c in mine], columns, times)
        for variant in dict.fromkeys(c.result.variant for c in mine):
            for t in times:
                reached, n, spreads = stats[(variant, t)]
                row = [variant, *([setting] if len(head) > 4 + len(columns) else []), format_time(t), f"{reached} of {n}"]
                row += [_spread_text(spreads[col]) for col in columns]
                out.append(_row(row))
    out.append("")
    for setting, mine in settings:
        variants = list(dict.fromkeys(c.result.variant for c in mine))
        at = f" at {setting}" if setting else ""
        for measure in (primary, *alternatives):
            wins = win_fractions([c.result for c in mine], measure, times[-1])
            out += [
                f"Seeds in which the row's \\|{measure}\\| at {format_time(times[-1])}{at} is lower than the column's "
                "(or the row got there and the column did not):",
                "",
                "| | " + " | ".join(variants) + " |",
                "|" + "---|" * (len(variants) + 1),
            ]
            for a in variants:
                cells = ["—" if a == b else _fraction(*wins[(a, b)]) for b in variants]
                out.append(f"| {a} | " + " | ".join(cells) + " |")
            out.append("")
    return out


def _fraction(k: int, n: int) -> str:
    return f"{k}/{n}" if n else "—"


def _spread_text(sp: Spread | None) -> str:
    if sp is None:
        return "—"
    return f"{_pct(sp.mean)} ± {_pct(sp.std, signed=False)} [{_pct(sp.min)}, {_pct(sp.max)}]"


def _claim_section(rules: Sequence[Any], cases: list[_Case]) -> list[str]:
    layouts = by_layout(c.result for c in cases)
    out = ["## The paper's claim", "", "Decided by the rules of the study's `report.claim`, layout by layout (and setting by setting, where the scheme is swept):", ""]
    for k, rule in enumerate(rules, 1):
        out.append(f"{k}. {rule_statement(rule)}.")
    out += ["", "| rule | layout | verdict | numbers |" + "".join(f" by {m} |" for m in _also_measures(rules)), "|---|---|---|---|" + "---|" * len(_also_measures(rules))]
    for k, rule in enumerate(rules, 1):
        for label, results in layouts.items():
            for setting, mine in by_setting(results):
                where = label + (f"; {setting_label(setting)}" if setting else "")
                v = decide(rule, mine, where)
                cells = [str(k), where, f"**{v.outcome}**", v.detail]
                also = {m: (o, d) for m, o, d in v.also}
                cells += [f"{also[m][0]}: {also[m][1]}" if m in also else "" for m in _also_measures(rules)]
                out.append(_row(cells))
    out.append("")
    return out


def _row(cells: Sequence[str]) -> str:
    """A Markdown table row; a ``|`` inside a cell (``|ab - 1|``) is escaped."""
    return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"


def _also_measures(rules: Sequence[Any]) -> list[str]:
    return list(dict.fromkeys(m for r in rules for m in r.also))


def _energy_section(cases: list[_Case], groups: Mapping[str, list[_Case]], figdir: Path) -> list[str]:
    """The energy drift of every case and the energy-balance residual of every variant,
    when the results carry them."""
    have = [c for c in cases if any(k in c.result.summary for k in ENERGY_SUMMARY)]
    if not have:
        return []
    out = [
        "",
        "## Energy",
        "",
        "Total energy E = kinetic + internal (+ potential); drift (E − E0)/|E0| at the end and its largest "
        "magnitude over the run, for every case. The energy-balance residual is measured from one rate "
        "evaluation: 0 for an energy-consistent scheme, O(1) for one that is not.",
        "",
        _row(["variant", "energy balance", "cases", "E drift at the end: mean [min, max]", "largest |E drift|: max"]),
        "|---|---|---|---|---|",
    ]
    for series in dict.fromkeys(c.key for c in cases):
        mine = [c.result for c in have if c.key == series]
        if not mine:
            continue
        variant = series_label(mine[0])
        balance = [float(r.summary["energy_balance"]) for r in mine if _finite(r.summary.get("energy_balance"))]
        end = Spread.of([float(r.summary["E_drift_end"]) for r in mine if _finite(r.summary.get("E_drift_end"))])
        worst = [abs(float(r.summary["E_drift_max"])) for r in mine if _finite(r.summary.get("E_drift_max"))]
        bal = "—" if not balance else (_fmt(balance[0], 3) if max(balance) == min(balance) else f"{_fmt(min(balance), 3)} to {_fmt(max(balance), 3)}")
        end_text = "—" if end is None else f"{_fmt(end.mean, 3)} [{_fmt(end.min, 3)}, {_fmt(end.max, 3)}]"
        out.append(f"| {variant} | {bal} | {len(mine)} | {end_text} | {_fmt(max(worst), 3) if worst else '—'} |")
    out += ["", _row(["case", "variant", "status", "E drift at the end", "largest |E drift|", "energy balance"]), "|---|---|---|---|---|---|"]
    for c in have:
        r = c.result
        cells = [r.case_id, c.label, r.status] + [_fmt(float(r.summary[k]), 3) if _finite(r.summary.get(k)) else "—" for k in ENERGY_SUMMARY]
        out.append(_row(cells))
    out.append("")
    for k, (label, members) in enumerate(groups.items(), 1):
        caption, fig = _figure_series(members, "energy drift (E − E0)/|E0|", (ENERGY_SERIES,), (), figdir / f"{_slug(label, k)}_energy_drift.png", label)
        if fig is not None:
            out += [f"![{caption}](figures/{fig.name})", "", f"*{caption}*", ""]
    return out


#: The particle-noise diagnostic: its time-series column and the run's noise watch (summary).
NOISE_SERIES = "noise_fraction"
NOISE_SUMMARY = ("noise_fraction_end", "noise_fraction_max", "noise_growth")


def _noise_section(cases: list[_Case], groups: Mapping[str, list[_Case]], figdir: Path) -> list[str]:
    """The particle noise of every case that recorded it (the ``particle_noise`` metric), the
    watchdog's noise flags as warnings, and a figure per layout on a log scale."""
    have = [c for c in cases if NOISE_SERIES in c.series.columns or any(k in c.result.summary for k in NOISE_SUMMARY)]
    if not have:
        return []
    flagged = [c for c in have if c.result.summary.get("noise_flagged") == 1.0]
    out = [
        "",
        "## Particle noise",
        "",
        "The kinetic energy of the velocity's deviation from its local linear fit, as a fraction of the total "
        "(`noise_fraction`): energy on the particle scale, which an instability that conserves the total energy "
        "(so that the energy check cannot see it) puts there. The watchdog flags a case whose noise grows by more "
        "than its factor within its window (`run.watchdog.noise_growth`, `noise_window`; the largest such growth "
        "is `noise_growth`).",
        "",
    ]
    for c in flagged:
        r = c.result
        onset = r.summary.get("noise_onset")
        when = f" from t = {format_time(float(onset))}" if _finite(onset) else ""
        out.append(
            f"- **Warning: {r.case_id}** ({c.label}): its particle noise grows by {_fmt(float(r.summary['noise_growth']), 3)}x "
            f"within the watch's window{when}, a particle-scale instability; its errors after that are not the scheme's "
            "converged accuracy."
        )
    if flagged:
        out.append("")
    else:
        out += ["No case was flagged.", ""]
    out += [_row(["case", "variant", "status", "noise at the end", "largest noise", "largest growth in a window", "flagged"]), "|---|---|---|---|---|---|---|"]
    for c in have:
        r = c.result
        cells = [r.case_id, c.label, r.status] + [_fmt(float(r.summary[k]), 3) if _finite(r.summary.get(k)) else "—" for k in NOISE_SUMMARY]
        flag = r.summary.get("noise_flagged")
        cells.append("—" if not _finite(flag) else ("yes" if flag == 1.0 else "no"))
        out.append(_row(cells))
    out.append("")
    for k, (label, members) in enumerate(groups.items(), 1):
        caption, fig = _figure_noise(members, label, figdir / f"{_slug(label, k)}_noise.png")
        if fig is not None:
            out += [f"![{caption}](figures/{fig.name})", "", f"*{caption}*", ""]
    return out


def _figure_noise(members: list[_Case], label: str, path: Path) -> tuple[str, Path | None]:
    fig, axes = _subplots(1, 1, 7.6, 4.2)
    ax = axes[0][0]
    styles = series_styles(c.result for c in members)
    scale, unit = _time_unit(members)
    drawn = False
    for c in members:
        if c.series.empty or NOISE_SERIES not in c.series.columns:
            continue
        t, n = _column(c.series, "t") * scale, _column(c.series, NOISE_SERIES)
        keep = (t > 0.0) & (n > 0.0)
        if not keep.any():
            continue
        st = style_of(styles, c.result)
        ax.semilogy(t[keep], n[keep], linestyle=st.line, color=st.colour, label=st.label, lw=1.2)
        drawn = True
    if not drawn:
        _close(fig)
        return "", None
    ax.set_xlabel(f"t [{unit}]")
    ax.set_ylabel("noise kinetic energy / total kinetic energy [-]")
    _title(ax, f"particle noise ({label})")
    readable_log_ticks(ax)
    outside_legend(fig)
    _save_figure(fig, path)
    return f"Particle noise against time, {label} (log scale).", path


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


#: What the cost of a case is, said beside the speed table (the Pareto section after it uses the same cost).
_COST_NOTE = (
    "Cost is the stepping time: compilation and start-up are excluded (they are in summary.csv, "
    "`startup_s` and `compile_s`), so a case costs the same whether it compiled first or ran warm."
)


def _speed_table(cases: list[_Case], primary: str | None) -> list[str]:
    head = ["case", "variant", "particles", "stepping time [s]", "particle-steps/s", f"|{primary}| at the last output" if primary else "status"]
    out = [_COST_NOTE, "", _row(head), "|" + "---|" * len(head)]
    walls = _distinct_texts([c.result.wall_time for c in cases])
    rates = _distinct_texts([c.result.n_particles * c.result.steps / c.result.wall_time if c.result.wall_time > 0 else 0.0 for c in cases])
    errors = _distinct_texts([_final_error(c, primary) for c in cases])
    for c, wall, rate, err in zip(cases, walls, rates, errors, strict=True):
        r = c.result
        out.append(_row([r.case_id, c.label, str(r.n_particles), wall, rate, err if err != "—" else r.status]))
    return out


#: Layout parameters that set the particle count: a configuration's size, not its kind of layout.
_SIZE_KEYS = ("dx", "n")


def _layout_text(c: _Case) -> str:
    """The kind of particle layout of a case, for the Pareto table and its markers: the
    swept layout without its seeds and its size (``random, min_separation=0.5``), else the
    scene's layout kind, else ``""``."""
    layout = coordinates(c.result).get("scene.layout")
    if isinstance(layout, Mapping):
        parts = [str(layout["kind"])] if "kind" in layout else []
        parts += [f"{k}={v}" for k, v in layout.items() if k not in ("kind", *_SIZE_KEYS)]
        if parts:
            return ", ".join(parts)
    scene = c.config.get("scene")
    found = scene.get("layout") if isinstance(scene, dict) else None
    return str(found.get("kind", "")) if isinstance(found, dict) else ""


def _final_error(c: _Case, primary: str | None) -> float | None:
    """``|primary|`` of a completed case: its whole-run number, else its value at the last output."""
    if not primary or c.result.status != "completed":
        return None
    found = convergence.measure_value(c.result, primary)
    return found[0] if found is not None else None


# -- figures ------------------------------------------------------------------------------


def _subplots(nrows: int, ncols: int, width: float, height: float, **kw: Any) -> tuple[Any, Any]:
    """A figure of panels in the constrained layout (room for titles, labels and a legend
    beside them), the panels as a 2-D array."""
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, ncols, figsize=(width, height), layout="constrained", squeeze=False, **kw)


def _close(fig: Any) -> None:
    import matplotlib.pyplot as plt

    plt.close(fig)


def _title(ax: Any, text: str, width: int = 60, **kw: Any) -> None:
    """A panel title wrapped to lines of at most ``width`` characters, so that it fits."""
    import textwrap

    ax.set_title(textwrap.fill(text, width), fontsize=kw.pop("fontsize", 10), **kw)


def _column(series: Any, key: str) -> np.ndarray:
    if key not in series.columns:
        return np.full(len(series), np.nan)
    return series[key].to_numpy(dtype=np.float64)


def _series_unit(title: str) -> str:
    """The unit a series title gives in brackets (``semi-axis b [m]``), else ``-``: the
    scenes' series without one are relative errors and fractions."""
    import re

    found = re.findall(r"\[([^\[\]]+)\]", title)
    return found[-1] if found else "-"


def _y_range(members: list[_Case], columns: Sequence[str]) -> tuple[float, float] | None:
    """The y range that shows every completed case's ``columns`` (all cases' when none
    completed), padded; ``None`` without finite values."""
    def values(cases: list[_Case]) -> np.ndarray:
        parts = [_column(c.series, col) for c in cases for col in columns if col in c.series.columns]
        both = np.concatenate(parts) if parts else np.zeros(0)
        return both[np.isfinite(both)]

    finite = values([c for c in members if c.result.status == "completed"])
    if not finite.size:
        finite = values(members)
    if not finite.size:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    pad = 0.08 * max(hi - lo, 1e-12 * max(abs(lo), abs(hi), 1.0))
    return lo - pad, hi + pad


def _within_range(t: np.ndarray, y: np.ndarray, span: tuple[float, float] | None) -> tuple[np.ndarray, np.ndarray, bool]:
    """The part of a curve before it first leaves ``span`` (a case that blew up), and
    whether it was cut."""
    if span is None:
        return t, y, False
    out = np.isfinite(y) & ((y < span[0]) | (y > span[1]))
    if not out.any():
        return t, y, False
    k = int(np.argmax(out))
    return t[:k], y[:k], True


def _plot_case(ax: Any, c: _Case, x: np.ndarray, y: np.ndarray, span: tuple[float, float] | None, st: Any, lw: float) -> None:
    """One case's curve within ``span``, an x where it stopped early or left the range."""
    x, y, cut = _within_range(x, y, span)
    ax.plot(x, y, linestyle=st.line, color=st.colour, label=st.label, lw=lw)
    finite = np.isfinite(y)
    if (cut or c.result.status != "completed") and finite.any():
        k = int(np.flatnonzero(finite)[-1])
        ax.plot(x[k], y[k], "x", color=st.colour, ms=8)


def _figure_initial_and_error(members: list[_Case], primary: str, path: Path, label: str) -> tuple[str, Path | None]:
    fig, axes = _subplots(1, 2, 12.0, 4.6, width_ratios=(1.0, 1.5))
    ax0, ax1 = axes[0]
    x0 = _snapshot_points(members[0], 0)
    if x0 is not None:
        ax0.scatter(x0[:, 0], x0[:, 1], s=2, c="k")
        ax0.set_aspect("equal")
    ax0.set_xlabel("x [m]")
    ax0.set_ylabel("y [m]")
    _title(ax0, f"initial particles ({members[0].result.n_particles})", 40)
    scale, unit = _time_unit(members)
    styles = series_styles(c.result for c in members)
    thin = len({c.seed for c in members}) > 1
    span = _y_range(members, (primary,))
    for c in members:
        if c.series.empty:
            continue
        _plot_case(ax1, c, _column(c.series, "t") * scale, _column(c.series, primary), span, style_of(styles, c.result), 0.8 if thin else 1.5)
    ax1.axhline(0.0, color="0.6", lw=0.8)
    if span is not None:
        ax1.set_ylim(*span)
    ax1.set_xlabel(f"t [{unit}]")
    ax1.set_ylabel(f"{primary} [-]")
    _title(ax1, f"{primary} against time", 50)
    fig.suptitle(_wrapped(label, 110), fontsize=10)
    outside_legend(fig, ax1)
    _save_figure(fig, path)
    return (
        f"Initial particles and {primary} against time ({label}); x marks where an unstable case stopped "
        "(or left the range of the completed cases).",
        path,
    )


def _wrapped(text: str, width: int) -> str:
    import textwrap

    return textwrap.fill(text, width)


def _time_unit(members: list[_Case]) -> tuple[float, str]:
    """Milliseconds for runs shorter than a second, else seconds."""
    t_end = max((float(c.config.get("run", {}).get("t_end", 0.0)) for c in members), default=0.0)
    return (1e3, "ms") if 0.0 < t_end < 1.0 else (1.0, "s")


def _snapshot_points(c: _Case, index: int) -> np.ndarray | None:
    folder = c.result.directory / "snapshots"
    files = sorted(folder.glob("particles_*.vtu"))
    if not files or index >= len(files):
        return None
    pts, _ = read_vtu(files[index])
    return pts


def _snapshot_times(c: _Case) -> list[float]:
    pvd = c.result.directory / "snapshots" / "case.pvd"
    if not pvd.exists():
        return []
    return [float(el.get("timestep", "nan")) for el in ET.parse(pvd).getroot().iter("DataSet")]


def _figure_particles(members: list[_Case], hints: ReportHints, path: Path, label: str) -> tuple[str, Path | None]:
    rows = [c for c in members if _snapshot_times(c)]
    if not rows:
        return "", None
    times = sorted({float(t) for c in rows for t in c.config.get("run", {}).get("output_times", [])})
    if not times:
        return "", None
    if len(times) > 4:  # the first, two in between and the last
        times = [times[round(k * (len(times) - 1) / 3)] for k in range(4)]
    scale, unit = _time_unit(rows)
    fig, axes = _subplots(len(rows), len(times), 2.9 * len(times) + 1.6, 2.7 * len(rows) + 0.8, sharex=True, sharey=True)
    for r, c in enumerate(rows):
        ctimes = _snapshot_times(c)
        shown_last_good = False
        for k, t in enumerate(times):
            ax = axes[r][k]
            index = next((q for q, ct in enumerate(ctimes) if abs(ct - t) <= 1e-12 * max(t, 1.0)), None)
            title = f"t = {t * scale:.4g} {unit}" if r == 0 else ""
            last_good = False
            if index is None and c.result.status != "completed" and not shown_last_good and ctimes:
                index = len(ctimes) - 1  # the last good state, kept by the watchdog
                shown_last_good = last_good = True
                t = ctimes[index]
                ax.text(0.5, 0.98, f"last good: t = {t * scale:.3g} {unit}", transform=ax.transAxes, ha="center", va="top", fontsize=7, color="tab:red")
            if index is not None:
                pts = _snapshot_points(c, index)
                if pts is not None:
                    ax.scatter(pts[:, 0], pts[:, 1], s=1, c="tab:red" if last_good else "tab:blue")
                if hints.outline is not None:
                    ox, oy = hints.outline(t)
                    ax.plot(ox, oy, "k--", lw=0.8)
                ax.set_aspect("equal")
            else:
                ax.text(0.5, 0.5, "not reached", ha="center", va="center", transform=ax.transAxes)
            if title:
                ax.set_title(title, fontsize=9)
            ax.tick_params(labelsize=7)
            if r == len(rows) - 1:
                ax.set_xlabel("x [m]", fontsize=8)
        axes[r][0].set_ylabel("\n".join([c.result.variant, *([_wrapped(c.setting, 30)] if c.setting else []), "y [m]"]), fontsize=8)
    fig.suptitle(_wrapped(f"particles at the output times ({label})", 100), fontsize=10)
    _save_figure(fig, path)
    return (
        f"Particles at the output times ({label}), one row per variant and setting; dashed: the analytic reference; red: the last good state of "
        "a case the watchdog stopped.",
        path,
    )


def _figure_series(
    members: list[_Case], title: str, cols: tuple[str, ...], refs: tuple[str, ...], path: Path, label: str = ""
) -> tuple[str, Path | None]:
    """One panel per column of a series (colour by variant, line style by setting), the
    reference columns dashed in each."""
    present = [col for col in cols if any(col in c.series.columns for c in members if not c.series.empty)]
    if not present:
        return "", None
    unit = _series_unit(title)
    fig, axes = _subplots(1, len(present), 4.6 * len(present) + 2.6, 4.2)
    scale, t_unit = _time_unit(members)
    styles = series_styles(c.result for c in members)
    thin = len({c.seed for c in members}) > 1
    longest = sorted((c for c in members if not c.series.empty), key=lambda c: -len(c.series))
    for ax, col in zip(axes[0], present, strict=True):
        span = _y_range(members, (col, *refs))
        for c in members:
            if c.series.empty or col not in c.series.columns:
                continue
            _plot_case(ax, c, _column(c.series, "t") * scale, _column(c.series, col), span, style_of(styles, c.result), 0.8 if thin else 1.5)
        for ref in refs:
            for c in longest:
                if ref in c.series.columns:
                    ax.plot(_column(c.series, "t") * scale, _column(c.series, ref), "k--", lw=1.0, label=f"{ref} (reference)")
                    break
        if span is not None:
            ax.set_ylim(*span)
        ax.set_xlabel(f"t [{t_unit}]")
        ax.set_ylabel(f"{col} [{unit}]")
        if len(present) > 1:
            _title(ax, col, 40)
    heading = title + (f" ({label})" if label else "")
    fig.suptitle(_wrapped(heading, int(28 * len(present) + 30)), fontsize=10)
    outside_legend(fig)
    _save_figure(fig, path)
    return heading[0].upper() + heading[1:] + "; x marks where a case stopped early (or left the range of the completed cases).", path


def _figure_speed(cases: list[_Case], primary: str | None, path: Path) -> tuple[str, Path | None]:
    pts = [(c.result.wall_time, c.result.n_particles, _final_error(c, primary), c) for c in cases]
    pts = [p for p in pts if p[2] is not None and p[0] > 0]
    if not pts:
        return "", None
    counts = {n for _, n, _, _ in pts}
    panels = 2 if len(counts) > 1 else 1
    fig, axes = _subplots(1, panels, 5.2 * panels + 2.8, 4.4)
    styles = series_styles(c.result for c in cases)
    for wall, n, err, c in pts:
        st = style_of(styles, c.result)
        axes[0][0].loglog(wall, max(err, 1e-16), st.marker, color=st.colour, label=st.label, linestyle="none")
        if panels == 2:
            axes[0][1].loglog(n, max(err, 1e-16), st.marker, color=st.colour, label=st.label, linestyle="none")
    axes[0][0].set_xlabel("stepping time [s] (compilation excluded)")
    if panels == 2:
        axes[0][1].set_xlabel("particles [-]")
    for ax in axes[0]:
        ax.set_ylabel(f"|{primary}| at the last output time [-]")
        ax.grid(True, which="both", alpha=0.3)
        ax.margins(0.08)
        readable_log_ticks(ax)
    one = f" (all cases have {next(iter(counts))} particles)" if panels == 1 else " and particle count"
    fig.suptitle(_wrapped("speed against error" + one, 90), fontsize=10)
    outside_legend(fig)
    _save_figure(fig, path)
    return (
        "Speed against error: every completed case's error against its stepping time (compilation excluded)"
        + (" and particle count" if panels == 2 else f"; all cases have {next(iter(counts))} particles")
        + " (lower left is better); colour by variant, marker by setting.",
        path,
    )
