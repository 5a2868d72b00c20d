"""The study schema: what a study file may contain, as pydantic models.

These models check the *structure* of a study (keys, types, ranges). Which
component names exist and what parameters they take is known only to the
registry; :mod:`sphkit.study.specs` checks those against it. Every model
forbids unknown keys and non-finite numbers, and is strict (a quoted ``"1.3"``
is not a number).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import PurePosixPath, PureWindowsPath
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainSerializer,
    PlainValidator,
    WithJsonSchema,
    field_validator,
    model_validator,
)

from sphkit.study.diagnostics import custom_error, did_you_mean, one_of, show

__all__ = [
    "MAX_NAME_LENGTH",
    "NAME_RE",
    "Category",
    "ClaimRule",
    "ComponentSpec",
    "NeighboursConfig",
    "OutputsConfig",
    "ReportConfig",
    "RunConfig",
    "SchemeConfig",
    "StudyDocument",
    "SweepConfig",
    "TimestepConfig",
    "component_slots",
]

#: Study and variant names: they name directories (matched whole: ``fullmatch``).
NAME_RE = re.compile(r"[A-Za-z0-9_-]+")
#: The longest study or variant name: a case directory is the variant's name and up to 50
#: characters of sweep values and hash, well inside the 255 bytes a file name may have.
MAX_NAME_LENGTH = 100
#: The longest name of one directory (``NAME_MAX`` of the usual file systems).
MAX_FILE_NAME_BYTES = 255


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


# -- component specs -------------------------------------------------------------


@dataclass(frozen=True)
class ComponentSpec:
    """A component by name, with its parameters.

    In YAML a spec is either the bare name (``kernel: cubic_spline``) or a
    mapping with a ``name`` and the component's own parameters beside it
    (``eos: {name: tait, B: 285.714e6}``). ``params`` is not to be mutated.
    """

    name: str
    params: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_yaml(cls, value: Any) -> ComponentSpec:
        """Read the YAML form; raises a pydantic custom error if it is malformed."""
        if isinstance(value, ComponentSpec):
            return value
        if isinstance(value, str):
            if not value.strip():
                raise custom_error("expected a component name, found an empty string")
            return cls(value, {})
        if isinstance(value, Mapping):
            if "name" not in value:
                raise custom_error(
                    "missing required key 'name' (the component's name)", at=("name",), kind="missing"
                )
            name = value["name"]
            if not isinstance(name, str) or not name.strip():
                raise custom_error(f"expected a component name, found {show(name)}", at=("name",))
            params = {}
            for key, item in value.items():
                if not isinstance(key, str):
                    raise custom_error(f"expected a parameter name, found the key {show(key)}", at=(key,))
                if key != "name":
                    params[key] = item
            return cls(name, params)
        raise custom_error(
            f"expected a component name or a mapping with a 'name' key, found {show(value)}"
        )

    def to_yaml(self) -> str | dict[str, Any]:
        """The YAML form: the bare name when there are no parameters."""
        return {"name": self.name, **self.params} if self.params else self.name

    def __str__(self) -> str:
        return self.name


Spec = Annotated[
    ComponentSpec,
    PlainValidator(ComponentSpec.from_yaml),
    PlainSerializer(ComponentSpec.to_yaml),
    WithJsonSchema(
        {
            "anyOf": [
                {"type": "string"},
                {"type": "object", "properties": {"name": {"type": "string"}}, "required": ["name"]},
            ]
        }
    ),
]


@dataclass(frozen=True)
class Category:
    """Marks a field as a component spec (or a list of them) of a registry category."""

    name: str


def component_slots(model: type[BaseModel]) -> Iterator[tuple[str, str, bool]]:
    """The component fields of ``model``: ``(field name, category, is a list)``."""
    yield from _component_slots(model)


@lru_cache(maxsize=None)
def _component_slots(model: type[BaseModel]) -> tuple[tuple[str, str, bool], ...]:
    return tuple(
        (name, meta.name, _is_list(info.annotation))
        for name, info in model.model_fields.items()
        for meta in info.metadata
        if isinstance(meta, Category)
    )


def _is_list(annotation: Any) -> bool:
    return getattr(annotation, "__origin__", None) is list


# -- the scheme ------------------------------------------------------------------


class TimestepConfig(_Model):
    """Time-step control.

    In ``adaptive`` mode the step is the smallest of the acoustic (CFL), force
    and viscous limits, each scaled by its factor, capped by ``dt_max``; in
    ``fixed`` mode it is ``dt``.
    """

    mode: Literal["adaptive", "fixed"] = "adaptive"
    cfl: float = Field(0.3, gt=0, description="acoustic CFL factor")
    force_factor: float = Field(0.25, gt=0, description="factor of the force (acceleration) limit")
    viscous_factor: float = Field(0.125, gt=0, description="factor of the viscous diffusion limit")
    dt: float | None = Field(None, gt=0, description="the fixed step (mode: fixed only)")
    dt_max: float | None = Field(None, gt=0, description="cap on the adaptive step")
    signal: Literal["sound_and_speed", "pysph"] = Field(
        "sound_and_speed",
        description="the acoustic limit's signal speed: max_i (c_i + |v_i|), or PySPH 1.0b2's pair signal "
        "max_ij (c0 + h |v_ij . r_ij| / r_ij^2) over the kernel's support (one more pass over the pairs per step)",
    )
    ramp_steps: int = Field(
        0, ge=0, le=100000, description="shorten the first N steps as PySPH's n_damp does (0: none; 50 in its examples)"
    )

    @model_validator(mode="after")
    def _dt_matches_mode(self) -> TimestepConfig:
        if self.mode == "fixed" and self.dt is None:
            raise custom_error(
                "missing required key 'dt': a fixed time step needs its value",
                at=("dt",),
                expected="dt: a number > 0 (seconds)",
                kind="missing",
            )
        if self.mode == "adaptive" and self.dt is not None:
            raise custom_error(
                "dt is only used with mode: fixed; remove it, or set mode: fixed "
                "(use dt_max to cap an adaptive step)",
                at=("dt",),
            )
        return self


class NeighboursConfig(_Model):
    """Neighbour search settings."""

    skin: float = Field(
        0.2,
        ge=0,
        description="extra search radius in units of h: lists are rebuilt only when a particle has moved "
        "more than skin/2 (0 rebuilds at every evaluation)",
    )


class SchemeConfig(_Model):
    """A complete scheme: the components and numerical settings of one variant."""

    kernel: Annotated[Spec, Category("kernel")]
    h_factor: float = Field(1.3, gt=0, description="smoothing length h = h_factor * particle spacing")
    eos: Annotated[Spec, Category("eos")]
    formulation: Annotated[Spec, Category("formulation")]
    viscosity: Annotated[Spec, Category("viscosity")] = ComponentSpec("none")
    corrections: Annotated[list[Spec], Category("correction")] = Field(default_factory=list)
    integrator: Annotated[Spec, Category("integrator")]
    timestep: TimestepConfig = Field(default_factory=TimestepConfig)
    neighbours: NeighboursConfig = Field(default_factory=NeighboursConfig)
    boundaries: Annotated[list[Spec], Category("boundary")] = Field(default_factory=list)
    body_forces: Annotated[list[Spec], Category("body_force")] = Field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain YAML-able data (component specs in their YAML form)."""
        return self.model_dump(mode="json")


# -- run control, outputs, report --------------------------------------------------


#: At most this many rows in a time series (``t_end / series_interval``).
MAX_SERIES_ROWS = 1_000_000
#: At most this many checkpoints of one case (``t_end / checkpoint_interval``).
MAX_CHECKPOINTS = 100_000


class WatchdogConfig(_Model):
    """When a case is stopped as ``unstable`` (besides NaN and particles leaving the domain)."""

    energy_growth: float | None = Field(
        0.05,
        gt=0,
        description="stop when the total energy exceeds its initial value by more than this fraction of |E0| "
        "(null: no check, for a scene with energy input)",
    )
    density_band: list[float] = Field(
        default_factory=lambda: [0.2, 5.0], min_length=2, max_length=2,
        description="allowed range of rho / rho0: [lowest, highest]",
    )
    dt_collapse: float = Field(
        1e-4, gt=0, lt=1, description="stop when the adaptive time step falls below this fraction of the first one"
    )
    noise_growth: float | None = Field(
        4.0,
        gt=1,
        description="flag a case whose particle noise (noise_column) grows by more than this factor within "
        "noise_window * t_end (null: no watch); the report warns of flagged cases",
    )
    noise_window: float = Field(
        0.25, gt=0, lt=1, description="the time over which noise_growth is measured, as a fraction of t_end"
    )
    noise_stop: bool = Field(False, description="stop a flagged case as unstable instead of only flagging it")
    noise_column: str = Field(
        "noise_fraction",
        pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
        description="the time-series column watched (the particle_noise metric's)",
    )

    @model_validator(mode="after")
    def _band_around_one(self) -> WatchdogConfig:
        lo, hi = self.density_band
        if not (0.0 < lo < 1.0 < hi):
            raise custom_error(
                f"density_band [{show(lo)}, {show(hi)}] must contain rho0: 0 < lowest < 1 < highest, e.g. [0.2, 5.0]"
            )
        return self


class RunConfig(_Model):
    """When to stop and when to write.

    After validation ``output_times`` and ``series_interval`` are always set
    (defaults: ``[t_end]`` and ``t_end / 200``).
    """

    t_end: float = Field(gt=0, description="simulated end time [s]")
    output_times: list[Annotated[float, Field(gt=0)]] = Field(
        default_factory=list, min_length=1, description="times of the snapshots and metrics"
    )
    series_interval: float | None = Field(None, gt=0, description="simulated-time spacing of the time series")
    max_steps: int = Field(10_000_000, gt=0, description="stop (as failed) after this many steps")
    max_wall_time: float | None = Field(None, gt=0, description="stop (as failed) after this many seconds")
    checkpoint_interval: float | None = Field(
        None,
        gt=0,
        description="simulated time between restart checkpoints (checkpoint.npz in the case directory); "
        "`sphkit study run --resume` continues a case from its last one",
    )
    watchdog: WatchdogConfig = Field(default_factory=WatchdogConfig, description="when a case is stopped as unstable")

    @model_validator(mode="before")
    @classmethod
    def _defaults_from_t_end(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            t_end = data.get("t_end")
            if isinstance(t_end, (int, float)) and not isinstance(t_end, bool) and 0 < t_end < float("inf"):
                data = dict(data)
                if data.get("output_times") is None:
                    data["output_times"] = [float(t_end)]
                if data.get("series_interval") is None:
                    data["series_interval"] = t_end / 200
        return data

    @model_validator(mode="after")
    def _output_times_in_range(self) -> RunConfig:
        previous = None
        for index, time in enumerate(self.output_times):
            if time > self.t_end:
                raise custom_error(
                    f"output time {show(time)} is after t_end = {show(self.t_end)}",
                    at=("output_times", index),
                    expected=f"times in (0, {show(self.t_end)}]",
                )
            if previous is not None and time == previous:
                raise custom_error(f"output time {show(time)} is listed twice", at=("output_times", index))
            if previous is not None and time < previous:
                raise custom_error(
                    f"output times must be in ascending order: {show(time)} comes after {show(previous)}",
                    at=("output_times", index),
                )
            previous = time
        for key, limit, what in (
            ("series_interval", MAX_SERIES_ROWS, "rows of the time series"),
            ("checkpoint_interval", MAX_CHECKPOINTS, "checkpoints"),
        ):
            interval = getattr(self, key)
            if interval is not None and self.t_end / interval > limit:
                raise custom_error(
                    f"{key} {show(interval)} would make {self.t_end / interval:.3g} {what} up to t_end = "
                    f"{show(self.t_end)}, more than {limit:,}",
                    at=(key,),
                    expected=f"{key} >= t_end / {limit:,} = {self.t_end / limit:.3g}",
                )
        return self


class OutputsConfig(_Model):
    """Where results go and what is written."""

    dir: str | None = Field(None, description="results directory, relative; default results/<study>")
    snapshots: Literal["vtu", "none"] = "vtu"

    @field_validator("dir")
    @classmethod
    def _relative_dir(cls, value: str | None) -> str | None:
        if value is None:
            return None
        if not value.strip():
            raise custom_error("expected a relative directory, found an empty string")
        if PurePosixPath(value).is_absolute() or PureWindowsPath(value).is_absolute() or PureWindowsPath(value).drive:
            raise custom_error(
                f"the results directory must be a relative path, found {show(value)}",
                expected="a relative path such as results/my_study",
            )
        if value.startswith("~"):
            raise custom_error(
                f"'~' is not expanded in outputs.dir, found {show(value)}: it would make a directory called '~'",
                expected="a path relative to the working directory, or give a home path on the command line with --output",
            )
        parts = PurePosixPath(value.replace("\\", "/")).parts
        if ".." in parts:
            raise custom_error(f"the results directory must not contain '..', found {show(value)}")
        long = next((part for part in parts if len(part.encode("utf-8")) > MAX_FILE_NAME_BYTES), None)
        if long is not None:
            raise custom_error(
                f"a directory name has at most {MAX_FILE_NAME_BYTES} bytes (the file system's limit), found "
                f"{len(long.encode('utf-8'))}: {show(long, 40)}"
            )
        return value


class ClaimRule(_Model):
    """A rule of the report's section "The paper's claim", decided per layout and per
    setting of the swept scheme values (the cases of one sweep group, their seeds as
    repetitions); see :mod:`sphkit.results.report`.

    ``beats``: ``method`` beats ``other`` if its ``|measure|`` at ``time`` is lower in at
    least ``at_least`` of every ``of`` seeds (a seed where only ``other`` stopped early
    counts as a win). ``alike``: ``method`` behaves like ``other`` if the mean of their
    per-seed difference in ``|measure|`` is within the seed spread (the larger standard
    deviation of the two over seeds), or, with ``within``, if their mean ``|measure|``
    differ by at most that fraction of the larger; not decidable when either stopped
    early on a seed.
    """

    rule: Literal["beats", "alike"]
    method: str = Field(description="the variant the rule is about")
    other: str = Field(description="the variant it is compared with")
    measure: str = Field(description="the error column compared, by its absolute value (e.g. ab_error_extent)")
    time: float = Field(gt=0, description="the output time compared at [s]")
    at_least: int = Field(7, ge=1, description="beats: wins needed in every `of` seeds")
    of: int = Field(8, ge=1, description="beats: the number of seeds `at_least` counts in")
    also: list[str] = Field(default_factory=list, description="other measures the verdict is shown for")
    within: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="alike: instead of the seed spread, a relative tolerance: method behaves like other if their "
        "mean |measure| differ by at most this fraction of the larger (0.25: by a quarter); decidable with one "
        "case per variant (a deterministic scene)",
    )


class ReportConfig(_Model):
    """Settings of the study report."""

    title: str | None = None
    claim: list[ClaimRule] = Field(default_factory=list, description='rules of the section "The paper\'s claim"')
    reference_points: str | None = Field(
        None,
        min_length=1,
        description="a CSV file of another code's runs (columns method, group, particles, wall_time and the "
        "study's error, e.g. ab_error_extent), drawn on the error-cost figure; relative to the working "
        "directory, like outputs.dir. The report says so when the file does not exist.",
    )


# -- sweeps -----------------------------------------------------------------------

SweepValues = Annotated[list[Any], Field(min_length=1)]


class SweepConfig(_Model):
    """Parameter sweeps over dotted key paths.

    ``product`` is a cross product; ``zip`` lists go together element by element
    (equal lengths). The two combine by cross product.

    What a swept key is to the report and the Datasets comes from the parameter that
    takes it: a key its component declares a seed (``seed_field``, e.g. a random
    layout's ``seed``) makes repetitions of one experiment, given as a mean and spread;
    any other is an axis. Scene and run keys make the report's layouts (its sections);
    scheme keys (e.g. ``scheme.h_factor``) are coordinates within a layout, with a line
    style and marker of their own in every figure, a column in the tables, and claims
    decided at each value.
    """

    product: dict[str, SweepValues] = Field(default_factory=dict)
    zip: dict[str, SweepValues] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> SweepConfig:
        for group, table in (("product", self.product), ("zip", self.zip)):
            for key in table:
                if not key or any(not part.strip() for part in key.split(".")):
                    raise custom_error(
                        f"a sweep key is a dotted path such as scene.layout.n, found {show(key)}", at=(group, key)
                    )
        for key in self.zip:
            if key in self.product:
                raise custom_error(f"'{key}' is swept both in product and in zip; keep one", at=("zip", key))
        lengths = {key: len(values) for key, values in self.zip.items()}
        if len(set(lengths.values())) > 1:
            first = next(iter(lengths))
            for key, n in lengths.items():
                if n != lengths[first]:
                    raise custom_error(
                        f"zip lists must have equal lengths: '{key}' has {_count(n)}, "
                        f"'{first}' has {_count(lengths[first])}",
                        at=("zip", key),
                    )
        return self

    def keys(self) -> list[str]:
        return [*self.product, *self.zip]


def _count(n: int) -> str:
    return f"{n} value" if n == 1 else f"{n} values"


# -- the whole file ------------------------------------------------------------------

Variant = dict[str, Any] | None


class StudyDocument(_Model):
    """A study file as written: the base scheme and its variants are not merged yet."""

    study: str = Field(description="the study's name (names its results directory)")
    description: str | None = None
    reference: str | None = Field(None, description="the literature reference of the study")
    scene: Annotated[Spec, Category("scene")]
    scheme: SchemeConfig
    variants: dict[str, Variant] = Field(default_factory=lambda: {"base": {}})
    sweep: SweepConfig | None = None
    run: RunConfig
    metrics: Annotated[list[Spec], Category("metric")] = Field(default_factory=list)
    outputs: OutputsConfig = Field(default_factory=OutputsConfig)
    report: ReportConfig = Field(default_factory=ReportConfig)

    @field_validator("study")
    @classmethod
    def _study_name(cls, value: str) -> str:
        problem = name_problem(value, "a study name")
        if problem:
            raise custom_error(problem)
        return value

    @field_validator("variants")
    @classmethod
    def _variant_names(cls, value: dict[str, Variant]) -> dict[str, Variant]:
        if not value:
            raise custom_error(
                "expected at least one variant; leave 'variants' out to run the scheme as it is",
                expected="variant-name: {overrides of scheme}",
            )
        for name in value:
            problem = name_problem(name, "a variant name")
            if problem:
                raise custom_error(problem, at=(name,))
        return value


def name_problem(name: str, what: str) -> str | None:
    """Why ``name`` cannot be a study's or a variant's name (``None`` if it can)."""
    if not NAME_RE.fullmatch(name):
        return f"{what} has only letters, digits, '_' and '-' (it names a directory), found {show(name)}"
    if len(name) > MAX_NAME_LENGTH:
        return f"{what} has at most {MAX_NAME_LENGTH} characters (it names a directory), found {len(name)}: {show(name, 40)}"
    return None


def unknown_variant_message(name: str, variants: list[str]) -> tuple[str, str]:
    """Message and expected text for a reference to a variant that does not exist."""
    return f"unknown variant '{name}'{did_you_mean(name, variants)}", one_of(variants)
