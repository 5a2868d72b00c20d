"""Cases: one run of a study each (a variant with one combination of the sweep values), and their ids."""

from __future__ import annotations

import copy
import hashlib
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from sphkit.study.diagnostics import Issue
from sphkit.study.model import ComponentSpec, RunConfig, SchemeConfig
from sphkit.study.yamlio import canonical, plain

if TYPE_CHECKING:
    from sphkit.study.sweep import SweepEntry
    from sphkit.study.variants import Resolved

__all__ = ["Case", "build_cases", "case_config", "case_id", "signature"]


@dataclass(frozen=True)
class Case:
    """One run of a study: a variant, with one combination of the sweep values.

    Attributes
    ----------
    id
        Stable and unique within the study: the variant's name without a sweep,
        else ``<variant>-<readable values>-<hash of the sweep values>``. It
        depends only on the variant and the sweep values, not on key order.
    variant
        The variant's name.
    sweep
        Dotted key path -> value, for the sweep keys that change this variant
        (empty without a sweep).
    """

    id: str
    variant: str
    sweep: dict[str, Any]
    scene: ComponentSpec
    scheme: SchemeConfig
    run: RunConfig
    metrics: tuple[ComponentSpec, ...] = ()
    study: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved configuration as plain YAML-able data (for ``config.yaml``)."""
        return {
            "study": self.study,
            "case": self.id,
            "variant": self.variant,
            "sweep": copy.deepcopy(self.sweep),
            "scene": plain(self.scene.to_yaml()),
            "scheme": self.scheme.to_dict(),
            "run": self.run.model_dump(mode="json"),
            "metrics": [plain(m.to_yaml()) for m in self.metrics],
        }


def case_config(study: str, variant: str, result: Resolved) -> Case:
    doc = result.doc
    return Case(
        id="",
        variant=variant,
        sweep={},
        scene=result.scene,
        scheme=result.variants[variant],
        run=doc.run,
        metrics=result.metrics,
        study=study,
    )


def signature(case: Case) -> str:
    """What a case computes (its configuration without its names), as text: equal
    configurations, equal text. The validated models serialise their fields in a fixed
    order, and component parameters come out of their ``Params`` model in its order."""
    return "\n".join(
        (
            case.variant,
            canonical(case.scene.to_yaml()),
            case.scheme.model_dump_json(),
            case.run.model_dump_json(),
            canonical([m.to_yaml() for m in case.metrics]),
        )
    )



def build_cases(
    name: str,
    variants: list[str],
    resolved: list[tuple[tuple[SweepEntry, ...], Resolved]],
    effective: dict[str, set[str]] | None,
) -> tuple[list[Case], list[Issue]]:
    cases: list[Case] = []
    for variant in variants:
        keys = effective[variant] if effective is not None else None
        built = _variant_cases(name, variant, resolved, keys)
        if built is None:  # the keys interact: name each case by every sweep value
            built = _variant_cases(name, variant, resolved, None)
            assert built is not None
        cases += built
    issues = []
    seen: dict[str, Case] = {}
    for case in cases:
        if case.id in seen:
            issues.append(
                Issue(("variants", case.variant), f"case id '{case.id}' is used twice; rename the variant")
            )
        seen[case.id] = case
    return cases, issues


def _variant_cases(
    name: str,
    variant: str,
    resolved: list[tuple[tuple[SweepEntry, ...], Resolved]],
    keys: set[str] | None,
) -> list[Case] | None:
    out: list[Case] = []
    by_signature: set[str] = set()
    by_sweep: dict[str, str] = {}
    for combo, result in resolved:
        case = case_config(name, variant, result)
        identity = signature(case)
        sweep = {e.key: copy.deepcopy(e.value) for e in combo if keys is None or e.key in keys}
        canon = canonical(sorted(sweep.items()))
        if identity in by_signature:
            continue
        if canon in by_sweep and by_sweep[canon] != identity:
            return None
        by_signature.add(identity)
        by_sweep[canon] = identity
        out.append(_with_id(case, sweep))
    return out


def _with_id(case: Case, sweep: dict[str, Any]) -> Case:
    return Case(
        id=case_id(case.variant, sweep),
        variant=case.variant,
        sweep=sweep,
        scene=case.scene,
        scheme=case.scheme,
        run=case.run,
        metrics=case.metrics,
        study=case.study,
    )


_SLUG = re.compile(r"[^A-Za-z0-9._-]+")


def case_id(variant: str, sweep: Mapping[str, Any]) -> str:
    """``variant`` without a sweep, else ``<variant>-<readable values>-<8-hex hash>``.

    The hash covers the variant and the sweep values, in key order, so the id
    does not depend on the order the keys were written in.
    """
    if not sweep:
        return variant
    items = sorted(sweep.items())
    digest = hashlib.sha1(canonical([variant, items]).encode()).hexdigest()[:8]
    words = []
    for key, value in items:
        last = key.rsplit(".", 1)[-1]
        if isinstance(value, Mapping) and isinstance(value.get("name"), str):
            value = value["name"]
        elif isinstance(value, Mapping):  # a sub-mapping: its scalar entries, e.g. "random_n1308_seed1"
            value = "_".join(
                str(v) if k in ("kind", "name") else f"{k}{v}"
                for k, v in value.items()
                if isinstance(v, str | int | float) and not isinstance(v, bool)
            )
        if isinstance(value, bool):
            words.append(f"{last}-{'true' if value else 'false'}")
        elif isinstance(value, (int, float)):
            words.append(f"{last}{value}")
        elif isinstance(value, str):
            words.append(value)
    readable = _SLUG.sub("-", "_".join(words)).strip("-")[:40].rstrip("-_.")
    return f"{variant}-{readable}-{digest}" if readable else f"{variant}-{digest}"
