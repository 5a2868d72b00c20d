"""Statistics over seeds, and the rules that decide a claim: pure functions of stored results.

A study's cases fall into *layouts*: the cases with equal scene and run sweep values
once every seed in them is set aside (a seed is a key its component declares with
:func:`sphkit.contract.components.seed_field`). Within a layout, the other swept values
(the scheme's, e.g. ``scheme.h_factor``) make *settings* (:func:`by_setting`): each value
is its own experiment, compared variant against variant. Within a setting, the cases of
one variant that differ only in their seeds are repetitions of one experiment (without
seeds, a single case). This module gives, per layout and setting:

- :func:`seed_statistics`: per variant and output time, the mean, standard deviation,
  smallest and largest value of each error over the seeds that reached that time;
- :func:`win_fractions`: for each pair of variants, in how many seeds one has the
  smaller ``|error|`` (a seed where only the other stopped early counts as a win);
- :func:`decide`: the verdict of a :class:`~sphkit.study.model.ClaimRule`
  (``beats`` or ``alike``) with the numbers it rests on.

It reads :class:`~sphkit.run.casedir.CaseResult` records only, so the report can be
rebuilt from the files of a run.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from sphkit.study.axes import sweep_leaves

__all__ = [
    "LAYOUT_PREFIXES",
    "SEED_KEY",
    "Spread",
    "Verdict",
    "by_layout",
    "by_setting",
    "coordinates",
    "decide",
    "format_time",
    "is_seed",
    "layout_label",
    "series_label",
    "setting_label",
    "setting_of",
    "rule_statement",
    "seed_of",
    "seed_statistics",
    "value_at",
    "win_fractions",
]

#: In results written before their sweep axes were recorded, a swept leaf of this name is a seed.
SEED_KEY = "seed"
#: Sweep keys under these prefixes set a case's layout (its group in the report); the others
#: (the scheme's) are coordinates within a layout.
LAYOUT_PREFIXES = ("scene.", "run.")


def _sweep_and_axes(case: Any) -> tuple[Mapping[str, Any], Mapping[str, Mapping[str, Any]]]:
    """A case result's sweep and its recorded axes (a bare sweep mapping: no axes)."""
    if isinstance(case, Mapping):
        return case, {}
    return case.sweep, getattr(case, "axes", None) or {}


def is_seed(path: str, axes: Mapping[str, Mapping[str, Any]]) -> bool:
    """Whether the swept leaf ``path`` is a seed, by a case's recorded ``axes`` (for results
    written before axes were recorded, ``{}``: whether the leaf is named ``seed``)."""
    if axes:
        return bool(axes.get(path, {}).get("seed", False))
    return path.rsplit(".", 1)[-1] == SEED_KEY  # results without recorded axes


def _without_seeds(value: Any, path: str, axes: Mapping[str, Mapping[str, Any]]) -> Any:
    if isinstance(value, Mapping) and value:
        return {k: _without_seeds(v, f"{path}.{k}", axes) for k, v in value.items() if not is_seed(f"{path}.{k}", axes)}
    return value


def seed_of(case: Any) -> tuple[Any, ...]:
    """The seed values of a case (a result, or its sweep mapping), in key order; ``()``
    for a case without one. A seed is a key its component declares with
    :func:`sphkit.contract.components.seed_field`."""
    sweep, axes = _sweep_and_axes(case)
    leaves = sweep_leaves(sweep)
    return tuple(v for path, v in sorted(leaves.items()) if is_seed(path, axes))


def coordinates(case: Any) -> dict[str, Any]:
    """Every swept value of a case that is not a seed, by sweep key (a swept mapping
    without its seeds), in the sweep's order."""
    sweep, axes = _sweep_and_axes(case)
    out = {}
    for key, value in sweep.items():
        if is_seed(str(key), axes):
            continue
        kept = _without_seeds(value, str(key), axes)
        if kept != {}:
            out[str(key)] = kept
    return out


def _value_text(v: Any) -> str:
    if isinstance(v, Mapping):
        return ", ".join(f"{a}={b}" for a, b in v.items())
    return str(v)


def layout_label(case: Any) -> str:
    """The label of a case's layout: its scene and run sweep values, seeds left out."""
    kept = {k: v for k, v in coordinates(case).items() if k.startswith(LAYOUT_PREFIXES)}
    if not kept:
        return "all cases"
    return "; ".join(f"{k} = {_value_text(v)}" for k, v in sorted(kept.items()))


def setting_of(case: Any) -> dict[str, Any]:
    """The case's coordinates within its layout: the swept values outside the scene and
    the run (the scheme's), seeds left out."""
    return {k: v for k, v in coordinates(case).items() if not k.startswith(LAYOUT_PREFIXES)}


def setting_label(setting: Mapping[str, Any]) -> str:
    """``h_factor = 1.2, timestep.cfl = 0.05`` (``""`` for no setting)."""
    return ", ".join(f"{k.removeprefix('scheme.')} = {_value_text(v)}" for k, v in setting.items())


def series_label(case: Any, variant: str | None = None) -> str:
    """The variant of a case with its setting: ``standard (h_factor = 1.2)``."""
    name = variant if variant is not None else case.variant
    text = setting_label(setting_of(case))
    return f"{name} ({text})" if text else name


def by_layout(results: Iterable[Any]) -> dict[str, list[Any]]:
    """The results grouped by :func:`layout_label`, in the order the layouts first appear."""
    groups: dict[str, list[Any]] = {}
    for r in results:
        groups.setdefault(layout_label(r), []).append(r)
    return groups


def _key(value: Any) -> str:
    return repr(value) if not isinstance(value, Mapping) else repr(sorted((k, _key(v)) for k, v in value.items()))


def _within(small: Mapping[str, Any], big: Mapping[str, Any]) -> bool:
    return all(k in big and _key(big[k]) == _key(v) for k, v in small.items())


def by_setting(results: Sequence[Any]) -> list[tuple[dict[str, Any], list[Any]]]:
    """The results of one layout by setting, each setting with the cases that belong to it.

    The settings are the cases' distinct settings that are not part of a larger one. A case
    belongs to every setting that holds its own (a variant that does not take a swept key,
    e.g. one that fixes it, is compared at each of that key's values). One setting (``{}``)
    when nothing but the layout is swept.
    """
    own = [setting_of(r) for r in results]
    distinct: list[dict[str, Any]] = []
    for s in own:
        if not any(_key(s) == _key(d) for d in distinct):
            distinct.append(s)
    maximal = [s for s in distinct if not any(len(d) > len(s) and _within(s, d) for d in distinct)]
    return [(s, [r for r, mine in zip(results, own) if _within(mine, s)]) for s in maximal]


def format_time(t: float) -> str:
    """``8 ms`` for times under a second, else ``2.5 s``."""
    return f"{t * 1e3:.4g} ms" if 0.0 < abs(t) < 1.0 else f"{t:.4g} s"


def value_at(result: Any, column: str, time: float) -> float | None:
    """The value of ``column`` at output ``time`` (``None`` where the case did not get
    there or the value is not a finite number). A column the outputs do not have but the
    case's whole-run summary does (e.g. ``ab_error_map_max``, an error's largest value over
    the run) is taken from the summary, for a case that got to ``time``."""
    for key, values in result.outputs.items():
        if math.isclose(float(key), time, rel_tol=1e-9, abs_tol=1e-15):
            v = values.get(column, getattr(result, "summary", {}).get(column))
            if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
                return float(v)
            return None
    return None


@dataclass(frozen=True)
class Spread:
    """Mean, standard deviation (``ddof = 1``; 0 for one value), extremes over ``n`` values."""

    n: int
    mean: float
    std: float
    min: float
    max: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread | None:
        if not values:
            return None
        n = len(values)
        mean = math.fsum(values) / n
        std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
        return cls(n, mean, std, min(values), max(values))


def _by_variant(results: Iterable[Any]) -> dict[str, dict[tuple[Any, ...], Any]]:
    out: dict[str, dict[tuple[Any, ...], Any]] = {}
    for r in results:
        out.setdefault(r.variant, {}).setdefault(seed_of(r), r)
    return out


def seed_statistics(
    results: Sequence[Any], columns: Sequence[str], times: Sequence[float]
) -> dict[tuple[str, float], tuple[int, int, dict[str, Spread | None]]]:
    """Per ``(variant, time)``: the seeds that reached ``time``, the seeds run, and the
    :class:`Spread` of each column's (signed) value over the seeds that reached it."""
    out = {}
    for variant, cases in _by_variant(results).items():
        for t in times:
            spreads = {}
            for col in columns:
                spreads[col] = Spread.of([v for r in cases.values() if (v := value_at(r, col, t)) is not None])
            reached = sum(1 for r in cases.values() if t in _reached_times(r))
            out[(variant, t)] = (reached, len(cases), spreads)
    return out


def _reached_times(result: Any) -> set[float]:
    return {float(k) for k in result.outputs}


def _pairs(mine: Mapping[tuple[Any, ...], Any], theirs: Mapping[tuple[Any, ...], Any]) -> list[tuple[Any, ...]]:
    return [s for s in mine if s in theirs]


def _wins(mine: Mapping[tuple[Any, ...], Any], theirs: Mapping[tuple[Any, ...], Any], measure: str, time: float) -> tuple[int, int]:
    wins = 0
    seeds = _pairs(mine, theirs)
    for s in seeds:
        a, b = value_at(mine[s], measure, time), value_at(theirs[s], measure, time)
        if a is not None and (b is None or abs(a) < abs(b)):
            wins += 1
    return wins, len(seeds)


def win_fractions(results: Sequence[Any], measure: str, time: float) -> dict[tuple[str, str], tuple[int, int]]:
    """``(a, b) -> (wins, seeds)``: in how many of their common seeds variant ``a`` has the
    smaller ``|measure|`` at ``time`` than ``b`` (or reached ``time`` where ``b`` did not)."""
    variants = _by_variant(results)
    return {
        (a, b): _wins(variants[a], variants[b], measure, time) for a in variants for b in variants if a != b
    }


# -- claim rules ---------------------------------------------------------------------------------


def rule_statement(rule: Any) -> str:
    """The rule in words."""
    at = format_time(rule.time)
    if rule.rule == "beats":
        return (
            f"{rule.method} beats {rule.other} if its |{rule.measure}| at {at} is lower "
            f"in at least {rule.at_least} of {rule.of} seeds"
        )
    if getattr(rule, "within", None) is not None:
        return (
            f"{rule.method} behaves like {rule.other} if their mean |{rule.measure}| at {at} differ by at most "
            f"{rule.within * 100:g} % of the larger"
        )
    return (
        f"{rule.method} behaves like {rule.other} if the mean of their per-seed difference in "
        f"|{rule.measure}| at {at} is within the seed spread"
    )


@dataclass(frozen=True)
class Verdict:
    """The outcome of one rule on one layout: ``holds``, ``fails`` or ``not decidable``,
    with the numbers (``detail``), and the same rule decided by each of its ``also`` measures."""

    rule: Any
    layout: str
    outcome: str
    detail: str
    also: tuple[tuple[str, str, str], ...] = ()


def _reached(result: Any, time: float) -> bool:
    return any(math.isclose(t, time, rel_tol=1e-9, abs_tol=1e-15) for t in _reached_times(result))


def _decide_one(rule: Any, measure: str, variants: Mapping[str, Mapping[tuple[Any, ...], Any]]) -> tuple[str, str]:
    for name in (rule.method, rule.other):
        if name not in variants:
            return "not decidable", f"no case of {name} in this layout"
    mine, theirs = variants[rule.method], variants[rule.other]
    seeds = _pairs(mine, theirs)
    if not seeds:
        return "not decidable", f"{rule.method} and {rule.other} share no seed here"
    n = len(seeds)
    at = format_time(rule.time)
    not_reached = {
        name: [s for s in seeds if not _reached(cases[s], rule.time)]
        for name, cases in ((rule.method, mine), (rule.other, theirs))
    }
    stops = "; ".join(
        f"{name} stopped before {at} in {len(lost)} of {n}" for name, lost in not_reached.items() if lost
    )
    if rule.rule == "beats":
        wins, _ = _wins({s: mine[s] for s in seeds}, {s: theirs[s] for s in seeds}, measure, rule.time)
        need = math.ceil(rule.at_least * n / rule.of)
        a = Spread.of([abs(v) for s in seeds if (v := value_at(mine[s], measure, rule.time)) is not None])
        b = Spread.of([abs(v) for s in seeds if (v := value_at(theirs[s], measure, rule.time)) is not None])
        means = ", ".join(
            f"mean |{measure}| of {name} {_pct(sp.mean)} over {sp.n}" for name, sp in ((rule.method, a), (rule.other, b)) if sp
        )
        if all(s == () for s in seeds):  # no seed swept: one case of each
            seeds_word = "case" if n == 1 else "cases"
        else:
            seeds_word = "seed" if n == 1 else "seeds"
        detail = f"lower in {wins} of {n} {seeds_word} (needs {need})" + (f"; {means}" if means else "") + (f"; {stops}" if stops else "")
        return ("holds" if wins >= need else "fails"), detail
    unstable = [(name, lost) for name, lost in not_reached.items() if lost]
    if unstable:
        name, lost = unstable[0]
        statuses = sorted({(mine if name == rule.method else theirs)[s].status for s in lost})
        return "not decidable", f"{name} {'/'.join(statuses)} in {len(lost)} of {n} seeds (before {at})"
    within = getattr(rule, "within", None)
    if n < 2 and within is None:
        return "not decidable", "one case per variant here: no seed spread to compare with"
    em = [abs(value_at(mine[s], measure, rule.time) or math.nan) for s in seeds]
    eo = [abs(value_at(theirs[s], measure, rule.time) or math.nan) for s in seeds]
    if any(math.isnan(v) for v in em + eo):
        return "not decidable", f"{measure} is missing at {at} in some seeds"
    if within is not None:
        mean_m, mean_o = sum(em) / n, sum(eo) / n
        gap = abs(mean_m - mean_o) / max(mean_m, mean_o) if max(mean_m, mean_o) > 0 else 0.0
        cases = "one case each" if n == 1 else f"means over {n} cases"
        detail = (
            f"|{measure}| {_pct(mean_m)} against {_pct(mean_o)}: they differ by {gap * 100:.1f} % of the larger "
            f"(allowed {within * 100:g} %; {cases})"
        )
        return ("holds" if gap <= within else "fails"), detail
    diff = Spread.of([x - y for x, y in zip(em, eo)])
    sa, sb = Spread.of(em), Spread.of(eo)
    assert diff is not None and sa is not None and sb is not None
    spread = max(sa.std, sb.std)
    detail = (
        f"mean difference {_pct(diff.mean, signed=True)} against a seed spread of {_pct(spread)} "
        f"(std of |{measure}|: {rule.method} {_pct(sa.std)}, {rule.other} {_pct(sb.std)}; {n} seeds)"
    )
    return ("holds" if abs(diff.mean) <= spread else "fails"), detail


def decide(rule: Any, results: Sequence[Any], layout: str) -> Verdict:
    """The verdict of ``rule`` on the ``results`` of one layout."""
    variants = _by_variant(results)
    outcome, detail = _decide_one(rule, rule.measure, variants)
    also = tuple((m, *_decide_one(rule, m, variants)) for m in rule.also)
    return Verdict(rule, layout, outcome, detail, also)


def _pct(v: float, signed: bool = False) -> str:
    return f"{v * 100:+.2f} %" if signed else f"{v * 100:.2f} %"
