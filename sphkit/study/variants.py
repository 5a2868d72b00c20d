"""One study document checked and its variants resolved: the structure against
:class:`~sphkit.study.model.StudyDocument`, every component spec against the registry,
each variant merged onto the base ``scheme`` and validated again. A problem caused by a
key written in the variant is placed at the variant; one inherited from the base is
reported once, at the base."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from sphkit.contract.registry import Registry
from sphkit.study.diagnostics import Issue, issues_from_validation, show, unique_issues
from sphkit.study.merge import merge_scheme, origin
from sphkit.study.model import ComponentSpec, SchemeConfig, StudyDocument
from sphkit.study.specs import SpecChecks, check_slots

__all__ = ["Resolved", "resolve_document", "resolve_variant"]


@dataclass
class Resolved:
    doc: StudyDocument
    scene: ComponentSpec
    metrics: tuple[ComponentSpec, ...]
    variants: dict[str, SchemeConfig]


def resolve_document(raw: Any, registry: Registry | SpecChecks) -> tuple[Resolved | None, list[Issue]]:
    """Validate a whole document (its sweep aside) and resolve its variants (give a
    :class:`~sphkit.study.specs.SpecChecks` to check each distinct component spec once
    over many documents)."""
    checks = SpecChecks.of(registry)
    if not isinstance(raw, Mapping):
        kind = "nothing (the file is empty)" if raw is None else show(raw)
        return None, [
            Issue((), f"a study file is a mapping with the keys study, scene, scheme and run; found {kind}")
        ]
    issues: list[Issue] = []
    doc: StudyDocument | None = None
    try:
        doc = StudyDocument.model_validate(raw)
    except ValidationError as exc:
        issues += issues_from_validation(exc, raw, model=StudyDocument)
    top, top_issues = check_slots(checks, StudyDocument, raw, ())
    issues += top_issues

    variants: dict[str, SchemeConfig] = {}
    scheme_raw = raw.get("scheme")
    if isinstance(scheme_raw, Mapping):
        base_specs, base_issues = check_slots(checks, SchemeConfig, scheme_raw, ("scheme",))
        issues += base_issues
        inherited = {(i.path[1:], i.message) for i in issues if i.path[:1] == ("scheme",)}
        # a variant without overrides is the base scheme, validated just now (its problems are the base's)
        as_written = doc.scheme.model_copy(update=base_specs) if doc is not None and not base_issues else None
        variants_raw = raw.get("variants", {"base": {}})
        if isinstance(variants_raw, Mapping):
            for name, override in variants_raw.items():
                override = {} if override is None else override
                if not isinstance(name, str) or not isinstance(override, Mapping):
                    continue  # reported by the structural check
                if not override:
                    if as_written is not None:
                        variants[name] = as_written
                    continue
                scheme, own = resolve_variant(checks, scheme_raw, override)
                for issue in own:
                    if (issue.path, issue.message) not in inherited:
                        issues.append(issue.moved(origin(issue.path, name, scheme_raw, override)))
                if scheme is not None:
                    variants[name] = scheme
    if issues or doc is None:
        return None, unique_issues(issues)
    return Resolved(doc, top["scene"], tuple(top["metrics"]), variants), []


def resolve_variant(
    registry: Registry | SpecChecks, base: Mapping[str, Any], override: Mapping[str, Any]
) -> tuple[SchemeConfig | None, list[Issue]]:
    """The merged scheme of a variant, or its issues (paths relative to the scheme)."""
    merged = merge_scheme(base, override)
    issues: list[Issue] = []
    scheme = None
    try:
        scheme = SchemeConfig.model_validate(merged)
    except ValidationError as exc:
        issues += issues_from_validation(exc, merged, model=SchemeConfig)
    specs, spec_issues = check_slots(registry, SchemeConfig, merged, ())
    issues += spec_issues
    if issues or scheme is None:
        return None, issues
    return scheme.model_copy(update=specs), []
