"""Reading a study: the public entry points and the :class:`Study` they return.

:func:`load_study` collects *every* problem of a file and raises them together
in one :class:`~sphkit.contract.errors.ConfigError`, each placed at its file, key path
and line. The steps, each in its module of :mod:`sphkit.study`:

1. :mod:`~sphkit.study.variants`: the document against
   :class:`~sphkit.study.model.StudyDocument` (keys, types, ranges), every
   component spec against the registry (:mod:`~sphkit.study.specs`), each variant
   merged onto the base ``scheme`` (:mod:`~sphkit.study.merge`) and validated again;
2. :mod:`~sphkit.study.sweep`: each sweep combination applied and validated like
   the base;
3. :mod:`~sphkit.study.cases`: the cases and their ids;
4. :mod:`~sphkit.study.checks`: the checks across fields and against physics,
   placed where the offending value is written.

The base document (without its sweep) must be valid by itself: a sweep varies a
runnable study.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sphkit.contract.errors import ConfigError, Problem, format_path
from sphkit.contract.registry import Registry
from sphkit.study.cases import Case, build_cases
from sphkit.study.checks import check_cases, max_cases
from sphkit.study.diagnostics import Issue, KeyPath, did_you_mean, one_of, show, unique_issues
from sphkit.study.merge import origin
from sphkit.study.model import ComponentSpec, OutputsConfig, ReportConfig, RunConfig, SchemeConfig, SweepConfig
from sphkit.study.specs import SpecChecks
from sphkit.study.sweep import SweepEntry, effective_keys, expand_sweep, related
from sphkit.study.variants import Resolved, resolve_document
from sphkit.study.yamlio import SourceMap, YamlDocument, canonical, load_yaml_document, parse_yaml

__all__ = ["Study", "load_study", "load_study_text"]


@dataclass(frozen=True)
class Study:
    """A validated study with its variants resolved.

    ``variants`` holds the merged, validated scheme of each variant (before any
    sweep); :meth:`cases` gives every run, sweeps expanded.
    """

    name: str
    description: str | None
    reference: str | None
    file: Path | None
    scene: ComponentSpec
    run: RunConfig
    metrics: tuple[ComponentSpec, ...]
    outputs: OutputsConfig
    report: ReportConfig
    variants: dict[str, SchemeConfig]
    sweep: SweepConfig | None = None
    _cases: tuple[Case, ...] = field(default=(), repr=False)

    def cases(self) -> list[Case]:
        """Every case, grouped by variant in file order, then in sweep order."""
        return list(self._cases)

    def case(self, case_id: str) -> Case:
        """The case called ``case_id``; a :class:`ConfigError` with a did-you-mean otherwise."""
        for case in self._cases:
            if case.id == case_id:
                return case
        ids = [c.id for c in self._cases]
        raise ConfigError(
            [
                Problem(
                    message=f"study '{self.name}' has no case '{case_id}'{did_you_mean(case_id, ids)}",
                    file=str(self.file) if self.file else None,
                    expected=one_of(ids),
                )
            ]
        )


# -- public functions ---------------------------------------------------------------------


def load_study(path: str | Path, registry: Registry) -> Study:
    """Read, validate and resolve the study file at ``path``.

    Raises
    ------
    ConfigError
        With every problem found in the file.
    """
    doc = load_yaml_document(path)
    with _collector_paused():
        return _study_from_document(doc, registry, Path(path))


def load_study_text(text: str, registry: Registry, file: str | None = None) -> Study:
    """Like :func:`load_study`, from YAML text (``file`` names it in messages)."""
    with _collector_paused():
        return _study_from_document(parse_yaml(text, file=file), registry, Path(file) if file else None)


@contextmanager
def _collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused while a study is resolved: resolving
    allocates many objects that live on (the cases) and almost no garbage cycles, and the
    collector's passes over the growing heap took half the time of a 10^5-case sweep."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()



def _too_many_cases(raw: Any) -> Issue | None:
    """Variants times sweep combinations above :func:`~sphkit.study.checks.max_cases`,
    counted before anything is resolved."""
    if not isinstance(raw, Mapping):
        return None
    variants = raw.get("variants")
    n_variants = len(variants) if isinstance(variants, Mapping) else 1
    sweep = raw.get("sweep") if isinstance(raw.get("sweep"), Mapping) else {}
    product = sweep.get("product") if isinstance(sweep.get("product"), Mapping) else {}
    zipped = sweep.get("zip") if isinstance(sweep.get("zip"), Mapping) else {}
    combos = math.prod(len(v) for v in product.values() if isinstance(v, list))
    combos *= max((len(v) for v in zipped.values() if isinstance(v, list)), default=1)
    n_cases = n_variants * max(combos, 1)
    limit, why = max_cases()
    if n_cases <= limit:
        return None
    return Issue(
        ("variants",) if n_variants > limit or combos <= 1 else ("sweep",),
        f"{n_variants} variant(s) times {combos:,} sweep combination(s) make {n_cases:,} cases, more than "
        f"{limit:,} in one study: {why}",
        "fewer variants or sweep values, or the sweep split into several studies",
    )


def _study_from_document(doc: YamlDocument, registry: Registry, file: Path | None) -> Study:
    raw = doc.data
    too_many = _too_many_cases(raw)
    if too_many is not None:
        raise ConfigError(_problems(doc, [too_many]))
    checks = SpecChecks(registry)  # each distinct component spec is checked once, however many cases
    base, issues = resolve_document(raw, checks)
    sweep: SweepConfig | None = None
    if isinstance(raw, Mapping) and raw.get("sweep") is not None:
        try:
            sweep = SweepConfig.model_validate(raw["sweep"])
        except ValidationError:
            sweep = None  # reported by the structural check
    resolved: list[tuple[tuple[SweepEntry, ...], Resolved]] = []
    if sweep is not None and sweep.keys():
        assert isinstance(raw, Mapping)
        resolved, sweep_issues = expand_sweep(raw, sweep, {i.key for i in issues}, checks)
        issues += sweep_issues
    elif base is not None:
        resolved = [((), base)]
    cases: list[Case] = []
    if base is not None and not issues:
        variants = list(base.variants)
        effective = None
        if sweep is not None and sweep.keys():
            assert isinstance(raw, Mapping)
            effective = effective_keys(raw, sweep, base, checks)
        cases, id_issues = build_cases(base.doc.study, variants, resolved, effective)
        issues += id_issues
        if not issues:
            assert isinstance(raw, Mapping)
            issues += _cross_checks(cases, raw, sweep, registry)
    problems = _problems(doc, issues)
    if problems:
        raise ConfigError(problems)
    assert base is not None
    d = base.doc
    outputs = d.outputs if d.outputs.dir else d.outputs.model_copy(update={"dir": f"results/{d.study}"})
    return Study(
        name=d.study,
        description=d.description,
        reference=d.reference,
        file=file,
        scene=base.scene,
        run=d.run,
        metrics=base.metrics,
        outputs=outputs,
        report=d.report,
        variants=dict(base.variants),
        sweep=sweep if sweep is not None and sweep.keys() else None,
        _cases=tuple(cases),
    )


def _cross_checks(cases: list[Case], raw: Mapping[str, Any], sweep: SweepConfig | None, registry: Registry) -> list[Issue]:
    """The problems :mod:`sphkit.study.checks` finds in the resolved cases, placed where the
    offending value is written: the sweep entry that set it, else the variant, else the base."""
    issues = []
    for finding in check_cases(cases, registry):
        path, prefix = _locate(finding.case, finding.path, raw, sweep)
        issues.append(Issue(path, prefix + finding.message, finding.expected, finding.found))
    return unique_issues(issues)


def _config_path(key: str, variant: str) -> KeyPath | None:
    """A sweep key as a path of a case's resolved configuration (``None``: another variant's)."""
    parts: list[str | int] = [int(p) if p.isdigit() else p for p in key.split(".")]
    if parts[0] == "variants":
        if len(parts) < 2 or parts[1] != variant:
            return None
        return ("scheme",) + tuple(parts[2:])
    return tuple(parts)


def _locate(case: Case, path: KeyPath, raw: Mapping[str, Any], sweep: SweepConfig | None) -> tuple[KeyPath, str]:
    """Where the value at ``path`` of a case's configuration is written, and a message prefix."""
    if sweep is not None:
        for key, value in case.sweep.items():
            swept = _config_path(key, case.variant)
            if swept is None or not related(swept, path):
                continue
            group = "product" if key in sweep.product else "zip"
            values = (sweep.product if group == "product" else sweep.zip)[key]
            canon = canonical(value)
            index = next((i for i, v in enumerate(values) if canonical(v) == canon), None)
            where: KeyPath = ("sweep", group, key) + ((index,) if index is not None else ())
            return where, f"with the value {show(value)} of sweep '{key}': "
    if path[:1] == ("scheme",):
        variants = raw.get("variants")
        override = variants.get(case.variant) if isinstance(variants, Mapping) else None
        base = raw.get("scheme")
        if isinstance(override, Mapping) and isinstance(base, Mapping):
            return origin(path[1:], case.variant, base, override), ""
        return path, ""
    return path, ""


def _problems(doc: YamlDocument, issues: list[Issue]) -> list[Problem]:
    source: SourceMap = doc.source
    problems = list(doc.problems) + [i.problem(source.file, source.line(i.path)) for i in unique_issues(issues)]
    return sorted(problems, key=lambda p: (p.line or 0, format_path(p.path)))
