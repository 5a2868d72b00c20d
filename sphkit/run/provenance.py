"""Where a case's results came from: software versions, configuration, seed, machine.

Each case directory holds ``provenance.json``::

    {
      "sphkit": "0.1.0",
      "plugins": {"sphkit": "0.1.0", "my-kernels": "1.2"},   # distributions in the sphkit group
      "components": {"kernel/cubic_spline": "sphkit:kernels", ...},  # who provided each one used
      "config_sha256": "...",            # hash of the resolved configuration (resume identity)
      "configuration": {...},            # the resolved configuration, as in config.yaml
      "seeds": {"scene.layout.seed": 1},
      "wall_time_s": 1.23,               # the stepping, compilation excluded (the cost)
      "startup_time_s": 0.8,             # assembly, compilation and the first evaluation
      "compile_time_s": 0.3,             # compilation (or loading compiled code) during the stepping
      "started_utc": "...", "executor": "local (2 processes)",
      "machine": {"hostname": ..., "cores": 2, "memory_bytes": ..., "platform": ..., "python": ...,
                  "numpy": ..., "numba": ..., "pydantic": ..., "numba_threads": 1}
    }

:func:`config_hash` is also what decides whether a stored result still belongs
to a study's case (see :mod:`sphkit.run.casedir`).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import socket
import sys
from collections.abc import Mapping
from importlib import metadata
from typing import Any

from sphkit import __version__
from sphkit.contract.registry import Registry
from sphkit.study.model import SchemeConfig, component_slots

__all__ = [
    "component_providers",
    "config_changes",
    "config_hash",
    "find_seeds",
    "machine",
    "plugin_versions",
    "provenance",
]


def config_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 of a resolved configuration (``Case.to_dict()``), independent of key order."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def config_changes(old: Any, new: Any, prefix: str = "") -> list[tuple[str, Any, Any]]:
    """Where two resolved configurations differ: ``(dotted key path, old value, new value)``
    for every leaf that changed, appeared (old ``MISSING``) or went away (new ``MISSING``)."""
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out = []
        for key in [*old, *(k for k in new if k not in old)]:
            path = f"{prefix}.{key}" if prefix else str(key)
            out += config_changes(old.get(key, MISSING), new.get(key, MISSING), path)
        return out
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        return [change for index, (a, b) in enumerate(zip(old, new)) for change in config_changes(a, b, f"{prefix}[{index}]")]
    same = json.dumps(old, sort_keys=True, default=str) == json.dumps(new, sort_keys=True, default=str)
    return [] if same else [(prefix or "<root>", old, new)]


class _Missing:
    def __repr__(self) -> str:
        return "(absent)"


#: A key one of two configurations does not have (see :func:`config_changes`).
MISSING: Any = _Missing()


def find_seeds(config: Any, prefix: str = "") -> dict[str, Any]:
    """Every value under a key called ``seed`` (or ending in ``_seed``), by dotted path."""
    found: dict[str, Any] = {}
    if isinstance(config, Mapping):
        for key, value in config.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            if isinstance(key, str) and (key == "seed" or key.endswith("_seed")) and not isinstance(value, Mapping | list):
                found[path] = value
            else:
                found.update(find_seeds(value, path))
    elif isinstance(config, list):
        for index, value in enumerate(config):
            found.update(find_seeds(value, f"{prefix}[{index}]"))
    return found


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "unknown"


def plugin_versions(group: str = "sphkit") -> dict[str, str]:
    """Version of every installed distribution that declares an entry point in ``group``."""
    out: dict[str, str] = {}
    for ep in metadata.entry_points(group=group):
        dist = getattr(ep, "dist", None)
        if dist is not None:
            out[dist.metadata["Name"]] = dist.version
    return dict(sorted(out.items()))


def component_providers(case: Any, registry: Registry | None) -> dict[str, str]:
    """``"category/name" -> provider`` for every component a case uses."""
    specs: list[tuple[str, Any]] = [("scene", case.scene)]
    specs += [("metric", m) for m in case.metrics]
    for field_name, category, is_list in component_slots(SchemeConfig):
        value = getattr(case.scheme, field_name)
        specs += [(category, v) for v in value] if is_list else [(category, value)]
    out: dict[str, str] = {}
    for category, spec in specs:
        try:
            out[f"{category}/{spec.name}"] = registry.entry(category, spec.name).provider if registry else "unknown"
        except Exception:  # noqa: BLE001 - provenance must never fail a case
            out[f"{category}/{spec.name}"] = "unknown"
    return out


def machine() -> dict[str, Any]:
    """The machine and the numerical software a case ran with."""
    info: dict[str, Any] = {
        "hostname": socket.gethostname(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
    }
    try:
        info["memory_bytes"] = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        info["memory_bytes"] = None
    for dist in ("numpy", "numba", "scipy", "pydantic"):
        info[dist] = _version(dist)
    numba = sys.modules.get("numba")  # only if loaded: the threads the case's compiled code used
    if numba is not None:
        try:
            info["numba_threads"] = numba.get_num_threads()
        except Exception:  # noqa: BLE001
            pass
    return info


def provenance(
    case: Any,
    registry: Registry | None,
    *,
    wall_time: float,
    started: _dt.datetime,
    executor: str = "",
    startup_time: float = 0.0,
    compile_time: float = 0.0,
) -> dict[str, Any]:
    """The provenance record of one case (see the module docstring)."""
    config = case.to_dict()
    return {
        "sphkit": __version__,
        "plugins": plugin_versions(),
        "components": component_providers(case, registry),
        "config_sha256": config_hash(config),
        "configuration": config,
        "seeds": find_seeds(config),
        "wall_time_s": wall_time,
        "startup_time_s": startup_time,
        "compile_time_s": compile_time,
        "started_utc": started.astimezone(_dt.timezone.utc).isoformat(timespec="seconds"),
        "executor": executor,
        "machine": machine(),
    }
