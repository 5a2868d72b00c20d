"""Tiny elliptical-drop studies (about 300 particles, a few hundred microseconds) for the
tests of the study engine: executors, resume, faults, outputs and the Python API."""

from __future__ import annotations

import csv
from pathlib import Path

from sphkit.run.casedir import TIMING_COLUMNS as _TIMING

#: The summary's timing columns (they differ from run to run; the rest must not).
TIMING_COLUMNS = set(_TIMING)


#: The variants of :func:`tiny_study`: the paper's standard and corrected methods.
STANDARD_AND_CORRECTED = """  standard: {}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
"""


def tiny_study(
    name: str = "tiny",
    t_end: float = 4.0e-4,
    sweep: str | None = "[0.2, 0.3]",
    extra: str = "",
    *,
    dx: float = 0.1,
    variants: str = STANDARD_AND_CORRECTED,
    output_times: list[float] | None = None,
) -> str:
    """Two variants (standard, corrected; or the ``variants`` block given) and, unless
    ``sweep`` is None, a CFL sweep; output at ``t_end / 2`` and ``t_end`` unless given."""
    times = output_times if output_times is not None else [t_end / 2, t_end]
    text = f"""
study: {name}
scene: {{name: elliptical_drop, layout: {{kind: lattice, dx: {dx!r}}}}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {{name: tait, B: 285.714e6, gamma: 7}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.01}}
  corrections: [xsph]
  integrator: predictor_corrector
variants:
{variants}run: {{t_end: {t_end!r}, output_times: [{", ".join(repr(t) for t in times)}]}}
"""
    if sweep is not None:
        text += f"sweep:\n  product:\n    scheme.timestep.cfl: {sweep}\n"
    return text + extra


def write_study(folder: Path, **kwargs: object) -> Path:
    path = Path(folder) / "study.yaml"
    path.write_text(tiny_study(**kwargs))  # type: ignore[arg-type]
    return path


def summary_rows(root: Path, drop: set[str] = TIMING_COLUMNS) -> list[dict[str, str]]:
    """``summary.csv`` without the columns that measure time."""
    with open(Path(root) / "summary.csv", newline="") as fh:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(fh)]


def assert_same_rows(a: list[dict[str, str]], b: list[dict[str, str]]) -> None:
    """Equal rows, cell by cell as written: the numbers to the bit (a case gives the same bits
    in any process, with its compiled code fresh or from numba's cache, on any thread count)."""
    assert [r.get("case") for r in a] == [r.get("case") for r in b]
    for x, y in zip(a, b):
        assert x == y, (x.get("case"), {k: (x.get(k), y.get(k)) for k in set(x) | set(y) if x.get(k) != y.get(k)})


import pytest  # noqa: E402


@pytest.fixture(scope="module")
def one_thread():
    """One numba thread for cases run in the test process: tiny cases run fastest so on a
    busy machine (a parallel loop over 300 particles is all synchronisation)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def count_resolutions(monkeypatch) -> list[int]:
    """Count the study documents resolved from now on (``[n]``, reset by assigning 0): the
    work a study's loading does, bounded in tests instead of its wall-clock time."""
    import sphkit.study.load
    import sphkit.study.sweep
    import sphkit.study.variants

    resolved = [0]
    real = sphkit.study.variants.resolve_document

    def counted(*args, **kwargs):
        resolved[0] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(sphkit.study.load, "resolve_document", counted)
    monkeypatch.setattr(sphkit.study.sweep, "resolve_document", counted)
    return resolved
