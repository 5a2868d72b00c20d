"""The study report: Markdown and PNG figures built from stored results only.

``write_report(root, registry)`` reads every case directory under ``root``
(``status.json``, ``config.yaml``, ``series.csv``, ``metrics.json``, the
snapshots) and writes ``report.md`` and ``figures/*.png``. It runs nothing, so
``sphkit report DIR`` regenerates a report at any time.

Cases are grouped by *layout* (their scene and run sweep values, seeds set aside:
the seeds of a layout are repetitions, see :mod:`sphkit.results.verdicts`). Within a layout
the variants are compared: their ranking by the scene's primary error (and whether
it survives the alternative measures), the mean and spread over seeds of every error
at every output time, and the fraction of seeds in which one variant beats another.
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
import io
import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sphkit.results import convergence, pareto
from sphkit.contract.output import OutputError, atomic_write_bytes, atomic_write_text, read_json, read_table, read_vtu, write_json
from sphkit.contract.registry import Registry
from sphkit.run.casedir import CaseResult, collect_results
from sphkit.contract.scene import ReportHints
from sphkit.study import ComponentSpec, instantiate, read_yaml
from sphkit.study.model import ClaimRule
from sphkit.results.verdicts import Spread, by_layout, decide, format_time, layout_label, rule_statement, seed_of, seed_statistics, value_at, win_fractions

STATUS_MARK = {"completed": "", "unstable": " (unstable)", "stopped": " (stopped)", "failed": " (failed)"}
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
        return layout_label(self.result.sweep)

    @property
    def seed(self) -> tuple[Any, ...]:
        return seed_of(self.result.sweep)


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
    """Save ``fig`` as a PNG at ``path`` through an atomic write (a full disk leaves the
    earlier figure, not half of a new one), and close it."""
    import matplotlib.pyplot as plt

    try:
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110)
        atomic_write_bytes(path, buffer.getvalue())
    finally:
        plt.close(fig)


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
        figs.append(_figure_particles(_one_per_variant(members), hints, figdir / f"{slug}_fig2_particles.png", shown))
        for j, (ftitle, cols, refs) in enumerate(hints.series):
            figs.append(_figure_series(members, ftitle, cols, refs, figdir / f"{slug}_series_{j}.png"))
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
        rows = [{"variant": c.result.variant, "group": _layout_kind(c), "particles": c.result.n_particles, "case": c.result.case_id,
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


def _one_per_variant(members: list[_Case]) -> list[_Case]:
    """The first case (lowest seed) of each variant."""
    seen: dict[str, _Case] = {}
    for c in sorted(members, key=lambda c: tuple(str(s) for s in c.seed)):
        seen.setdefault(c.result.variant, c)
    order = list(dict.fromkeys(c.result.variant for c in members))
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


def _summary_table(cases: list[_Case], primary: str | None, alternatives: list[str]) -> list[str]:
    times = _output_times(cases)
    err_keys = [k for k in (primary, *alternatives) if k]
    summary_keys = sorted({k for c in cases for k in c.result.summary})
    if primary in summary_keys:
        err_keys = [k for k in err_keys if k != primary]
    head = ["case", "variant", "status", "particles", "steps", "stepping time [s]", "particle-steps/s"]
    head += summary_keys
    for t in times:
        head += [f"{k} @ t={t}" for k in err_keys]
    out = ["## Summary", "", _row(head), "|" + "---|" * len(head)]
    for c in cases:
        r = c.result
        rate = r.n_particles * r.steps / r.wall_time if r.wall_time > 0 else 0.0
        row = [r.case_id, r.variant, r.status + (f": {r.reason}" if r.reason else ""), str(r.n_particles), str(r.steps), _fmt(r.wall_time, 3), _fmt(rate, 3)]
        row += [_fmt(r.summary[k]) if k in r.summary else "—" for k in summary_keys]
        for t in times:
            m = r.outputs.get(t, {})
            row += [_fmt(m[k]) if k in m else "—" for k in err_keys]
        out.append(_row(row))
    out += ["", "A dash marks an output time the case did not reach."]
    return out


def _ranking(members: list[_Case], measure: str, time: float) -> list[tuple[float, str, int, int]]:
    """Variants by mean |measure| at ``time`` over the seeds that reached it:
    ``(mean, variant, seeds reached, seeds)``, smallest first; variants that reached it in
    no seed are left out."""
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
    if primary and times and not any(primary in c.result.summary for c in members):
        t_last = float(times[-1])
        ranked = _ranking(members, primary, t_last)
        if ranked:
            out.append(f"|{primary}| at {format_time(t_last)}, mean over the seeds that got there, smallest first: " + _ranked_text(ranked) + ".")
            order = [v for _, v, _, _ in ranked]
            for alt in alternatives:
                other = _ranking(members, alt, t_last)
                other_order = [v for _, v, _, _ in other]
                same = "the same order" if other_order == order else "a different order"
                out.append(f"By |{alt}|: {_ranked_text(other)} ({same}).")
    elif primary:
        ranked = []
        for c in members:
            err = _final_error(c, primary)
            if err is not None:
                ranked.append((err, c.result.variant, 1, 1))
        if ranked:
            ranked.sort()
            out.append(f"|{primary}| over the run, smallest first: " + ", ".join(f"{v} {_fmt(e, 3)}" for e, v, _, _ in ranked) + ".")
    out += [""] if out else []
    for variant in dict.fromkeys(c.result.variant for c in members):
        mine = [c.result for c in members if c.result.variant == variant]
        bad = [r for r in mine if r.status != "completed"]
        if not bad:
            continue
        if len(mine) == 1:
            r = bad[0]
            out.append(f"- **{variant}** is {r.status} at t = {_fmt(r.t_reached, 4)} s: {r.reason}")
        else:
            statuses = ", ".join(sorted({r.status for r in bad}))
            t_lo, t_hi = min(r.t_reached for r in bad), max(r.t_reached for r in bad)
            out.append(
                f"- **{variant}** is {statuses} in {len(bad)} of {len(mine)} seeds, at t = {format_time(t_lo)}"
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
    """Mean ± std [min, max] of every error over the seeds, per variant and output time, and
    the fraction of seeds where each variant beats each other (by the primary and the
    alternatives, at the last output time)."""
    seeds = {c.seed for c in members}
    if len(seeds) < 2 or not primary:
        return []
    times = [float(t) for t in _output_times(members)]
    columns = _error_columns(members, primary, alternatives)
    if not times or not columns:
        return []
    stats = seed_statistics([c.result for c in members], columns, times)
    head = ["variant", "t", "seeds reached", *columns]
    out = [
        f"Over the {len(seeds)} seeds: mean ± standard deviation [smallest, largest] of each error, over the seeds "
        "that reached the time.",
        "",
        _row(head),
        "|" + "---|" * len(head),
    ]
    for variant in dict.fromkeys(c.result.variant for c in members):
        for t in times:
            reached, n, spreads = stats[(variant, t)]
            row = [variant, format_time(t), f"{reached} of {n}"]
            row += [_spread_text(spreads[col]) for col in columns]
            out.append(_row(row))
    out.append("")
    variants = list(dict.fromkeys(c.result.variant for c in members))
    for measure in (primary, *alternatives):
        wins = win_fractions([c.result for c in members], measure, times[-1])
        out += [
            f"Seeds in which the row's \\|{measure}\\| at {format_time(times[-1])} is lower than the column's "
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
    out = ["## The paper's claim", "", "Decided by the rules of the study's `report.claim`, layout by layout:", ""]
    for k, rule in enumerate(rules, 1):
        out.append(f"{k}. {rule_statement(rule)}.")
    out += ["", "| rule | layout | verdict | numbers |" + "".join(f" by {m} |" for m in _also_measures(rules)), "|---|---|---|---|" + "---|" * len(_also_measures(rules))]
    for k, rule in enumerate(rules, 1):
        for label, results in layouts.items():
            v = decide(rule, results, label)
            cells = [str(k), label, f"**{v.outcome}**", v.detail]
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
    for variant in dict.fromkeys(c.result.variant for c in cases):
        mine = [c.result for c in have if c.result.variant == variant]
        if not mine:
            continue
        balance = [float(r.summary["energy_balance"]) for r in mine if _finite(r.summary.get("energy_balance"))]
        end = Spread.of([float(r.summary["E_drift_end"]) for r in mine if _finite(r.summary.get("E_drift_end"))])
        worst = [abs(float(r.summary["E_drift_max"])) for r in mine if _finite(r.summary.get("E_drift_max"))]
        bal = "—" if not balance else (_fmt(balance[0], 3) if max(balance) == min(balance) else f"{_fmt(min(balance), 3)} to {_fmt(max(balance), 3)}")
        end_text = "—" if end is None else f"{_fmt(end.mean, 3)} [{_fmt(end.min, 3)}, {_fmt(end.max, 3)}]"
        out.append(f"| {variant} | {bal} | {len(mine)} | {end_text} | {_fmt(max(worst), 3) if worst else '—'} |")
    out += ["", _row(["case", "variant", "status", "E drift at the end", "largest |E drift|", "energy balance"]), "|---|---|---|---|---|---|"]
    for c in have:
        r = c.result
        cells = [r.case_id, r.variant, r.status] + [_fmt(float(r.summary[k]), 3) if _finite(r.summary.get(k)) else "—" for k in ENERGY_SUMMARY]
        out.append(_row(cells))
    out.append("")
    for k, (label, members) in enumerate(groups.items(), 1):
        caption, fig = _figure_series(members, f"energy drift (E − E0)/|E0| ({label})", (ENERGY_SERIES,), (), figdir / f"{_slug(label, k)}_energy_drift.png")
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
            f"- **Warning: {r.case_id}** ({r.variant}): its particle noise grows by {_fmt(float(r.summary['noise_growth']), 3)}x "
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
        cells = [r.case_id, r.variant, r.status] + [_fmt(float(r.summary[k]), 3) if _finite(r.summary.get(k)) else "—" for k in NOISE_SUMMARY]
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
    import matplotlib.pyplot as plt

    colours = _variant_colours(members)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    scale, unit = _time_unit(members)
    labelled: set[str] = set()
    drawn = False
    for c in members:
        if c.series.empty or NOISE_SERIES not in c.series.columns:
            continue
        t, n = _column(c.series, "t") * scale, _column(c.series, NOISE_SERIES)
        keep = (t > 0.0) & (n > 0.0)
        if not keep.any():
            continue
        v = c.result.variant
        ax.semilogy(t[keep], n[keep], "-", color=colours[v], label=None if v in labelled else v, lw=1.2)
        labelled.add(v)
        drawn = True
    if not drawn:
        plt.close(fig)
        return "", None
    ax.set_xlabel(f"t [{unit}]")
    ax.set_ylabel("noise kinetic energy / total kinetic energy [-]")
    ax.set_title(f"particle noise ({label})")
    ax.legend(fontsize=8)
    fig.tight_layout()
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
    for c in cases:
        r = c.result
        rate = r.n_particles * r.steps / r.wall_time if r.wall_time > 0 else 0.0
        err = _final_error(c, primary)
        out.append(
            _row([r.case_id, r.variant, str(r.n_particles), _fmt(r.wall_time, 3), _fmt(rate, 3), _fmt(err, 3) if err is not None else r.status])
        )
    return out


def _layout_kind(c: _Case) -> str:
    """The scene's particle layout kind (``lattice``, ``random``), if the scene has one (for the Pareto figure)."""
    layout = (c.config.get("scene") or {}).get("layout") if isinstance(c.config.get("scene"), dict) else None
    return str(layout.get("kind", "")) if isinstance(layout, dict) else ""


def _final_error(c: _Case, primary: str | None) -> float | None:
    """``|primary|`` of a completed case: its whole-run number, else its value at the last output."""
    if not primary or c.result.status != "completed":
        return None
    found = convergence.measure_value(c.result, primary)
    return found[0] if found is not None else None


# -- figures ------------------------------------------------------------------------------


def _variant_colours(members: list[_Case]) -> dict[str, Any]:
    import matplotlib.pyplot as plt

    variants = sorted({c.result.variant for c in members})
    cmap = plt.get_cmap("tab10")
    return {v: cmap(k % 10) for k, v in enumerate(variants)}


def _column(series: Any, key: str) -> np.ndarray:
    if key not in series.columns:
        return np.full(len(series), np.nan)
    return series[key].to_numpy(dtype=np.float64)


def _figure_initial_and_error(members: list[_Case], primary: str, path: Path, label: str) -> tuple[str, Path | None]:
    import matplotlib.pyplot as plt

    colours = _variant_colours(members)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.6))
    x0 = _snapshot_points(members[0], 0)
    if x0 is not None:
        ax0.scatter(x0[:, 0], x0[:, 1], s=2, c="k")
        ax0.set_aspect("equal")
    ax0.set_title(f"initial particles ({members[0].result.n_particles})")
    scale, unit = _time_unit(members)
    labels = _legend_labels(members)
    thin = len({c.seed for c in members}) > 1
    for c in members:
        if c.series.empty:
            continue
        t = _column(c.series, "t")
        y = _column(c.series, primary)
        ax1.plot(t * scale, y, label=labels.pop(c.result.variant, None), color=colours[c.result.variant], lw=0.8 if thin else 1.5)
        if c.result.status != "completed" and len(t):
            ax1.plot(t[-1] * scale, y[-1], "x", color=colours[c.result.variant], ms=9)
    ax1.axhline(0.0, color="0.6", lw=0.8)
    _limit_to_completed(ax1, members, primary)
    ax1.set_xlabel(f"t [{unit}]")
    ax1.set_ylabel(primary)
    ax1.set_title(f"{primary} against time")
    ax1.legend()
    fig.tight_layout()
    _save_figure(fig, path)
    return f"Initial particles and {primary} against time ({label}); x marks where an unstable case stopped.", path


def _legend_labels(members: list[_Case]) -> dict[str, str]:
    """One legend entry per variant, marked when some of its cases stopped early."""
    out = {}
    for variant in dict.fromkeys(c.result.variant for c in members):
        mine = [c.result for c in members if c.result.variant == variant]
        bad = [r for r in mine if r.status != "completed"]
        mark = "" if not bad else (STATUS_MARK.get(bad[0].status, "") if len(mine) == 1 else f" ({len(bad)} of {len(mine)} stopped)")
        out[variant] = variant + mark
    return out


def _time_unit(members: list[_Case]) -> tuple[float, str]:
    """Milliseconds for runs shorter than a second, else seconds."""
    t_end = max((float(c.config.get("run", {}).get("t_end", 0.0)) for c in members), default=0.0)
    return (1e3, "ms") if 0.0 < t_end < 1.0 else (1.0, "s")


def _limit_to_completed(ax: Any, members: list[_Case], column: str) -> None:
    """Scale the y axis to the completed cases, so a blown-up case does not flatten the others."""
    values = [
        _column(c.series, column) for c in members if c.result.status == "completed" and column in c.series.columns
    ]
    finite = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.zeros(0)
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        pad = 0.15 * max(hi - lo, 1e-12)
        ax.set_ylim(lo - pad, hi + pad)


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
    import matplotlib.pyplot as plt

    rows = [c for c in members if _snapshot_times(c)]
    if not rows:
        return "", None
    times = sorted({float(t) for c in rows for t in c.config.get("run", {}).get("output_times", [])})
    if not times:
        return "", None
    if len(times) > 4:  # the first, two in between and the last
        times = [times[round(k * (len(times) - 1) / 3)] for k in range(4)]
    scale, unit = _time_unit(rows)
    fig, axes = plt.subplots(len(rows), len(times), figsize=(3.6 * len(times), 3.4 * len(rows)), squeeze=False)
    for r, c in enumerate(rows):
        ctimes = _snapshot_times(c)
        shown_last_good = False
        for k, t in enumerate(times):
            ax = axes[r][k]
            index = next((q for q, ct in enumerate(ctimes) if abs(ct - t) <= 1e-12 * max(t, 1.0)), None)
            title = f"{c.result.variant}, t = {t * scale:.4g} {unit}"
            if index is None and c.result.status != "completed" and not shown_last_good and ctimes:
                index = len(ctimes) - 1  # the last good state, kept by the watchdog
                shown_last_good = True
                title = f"{c.result.variant}: last good, t = {ctimes[index] * scale:.3g} {unit} ({c.result.status})"
                t = ctimes[index]
            if index is not None:
                pts = _snapshot_points(c, index)
                if pts is not None:
                    ax.scatter(pts[:, 0], pts[:, 1], s=1, c="tab:blue" if not title.count("last good") else "tab:red")
                if hints.outline is not None:
                    ox, oy = hints.outline(t)
                    ax.plot(ox, oy, "k--", lw=0.8)
                ax.set_aspect("equal")
            else:
                ax.text(0.5, 0.5, "not reached", ha="center", va="center", transform=ax.transAxes)
                ax.set_xticks([])
                ax.set_yticks([])
            ax.set_title(title, fontsize=9)
            ax.tick_params(labelsize=7)
    fig.tight_layout()
    _save_figure(fig, path)
    return (
        f"Particles at the output times ({label}); dashed: the analytic reference; red: the last good state of "
        "a case the watchdog stopped.",
        path,
    )


def _figure_series(members: list[_Case], title: str, cols: tuple[str, ...], refs: tuple[str, ...], path: Path) -> tuple[str, Path | None]:
    import matplotlib.pyplot as plt

    colours = _variant_colours(members)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    drawn = False
    styles = ["-", ":", "-.", "--"]
    scale, unit = _time_unit(members)
    labelled: set[tuple[str, str]] = set()
    thin = len({c.seed for c in members}) > 1
    for c in members:
        if c.series.empty:
            continue
        t = _column(c.series, "t") * scale
        for s, col in enumerate(cols):
            if col in c.series.columns:
                key = (c.result.variant, col)
                lab = None if key in labelled else c.result.variant + (f" {col}" if len(cols) > 1 else "")
                labelled.add(key)
                ax.plot(t, _column(c.series, col), styles[s % 4], color=colours[c.result.variant], label=lab, lw=0.8 if thin else 1.5)
                drawn = True
    longest = sorted((c for c in members if not c.series.empty), key=lambda c: -len(c.series))
    for ref in refs:
        for c in longest:
            if ref in c.series.columns:
                ax.plot(_column(c.series, "t") * scale, _column(c.series, ref), "k--", lw=1.0, label=f"{ref} (reference)")
                break
    if not drawn:
        plt.close(fig)
        return "", None
    if cols:
        _limit_to_completed(ax, members, cols[0])
    ax.set_xlabel(f"t [{unit}]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save_figure(fig, path)
    return title[0].upper() + title[1:] + ".", path


def _figure_speed(cases: list[_Case], primary: str | None, path: Path) -> tuple[str, Path | None]:
    import matplotlib.pyplot as plt

    pts = [(c.result.wall_time, c.result.n_particles, _final_error(c, primary), c) for c in cases]
    pts = [p for p in pts if p[2] is not None and p[0] > 0]
    if not pts:
        return "", None
    colours = _variant_colours(cases)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.4))
    for wall, n, err, c in pts:
        colour = colours[c.result.variant]
        ax0.loglog(wall, max(err, 1e-16), "o", color=colour)
        ax1.loglog(n, max(err, 1e-16), "o", color=colour)
    for v, colour in colours.items():
        ax0.plot([], [], "o", color=colour, label=v)
    ax0.set_xlabel("stepping time [s] (compilation excluded)")
    ax1.set_xlabel("particles")
    for ax in (ax0, ax1):
        ax.set_ylabel(f"|{primary}| at the last output time")
        ax.grid(True, which="both", alpha=0.3)
    ax0.legend(fontsize=8)
    fig.tight_layout()
    _save_figure(fig, path)
    return "Speed against error: every completed case's error against its stepping time (compilation excluded) and particle count (lower left is better).", path
