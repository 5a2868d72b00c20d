"""The stages of a rate evaluation are ordered from what they declare they read, set, add to
and override on walls (sphkit.engine.stageorder), not from a fixed ladder."""

from __future__ import annotations

import itertools

import pytest

from pathlib import Path

from sphkit.engine.assembly import assemble
from sphkit.contract.errors import ConfigError
from sphkit.contract.registry import build_registry
from sphkit.engine.stageorder import dependencies, order_stages
from sphkit.engine.stages import Stage
from sphkit.study import load_study
from sphkit.study.specs import instantiate, scheme_parts

ROOT = Path(__file__).resolve().parent.parent


def _stage(name, reads=(), writes=(), loop="pairs", scope="all", adds_to=()):
    return Stage(name, "test", loop, tuple(reads), tuple(writes), lambda b: None, scope=scope, adds_to=tuple(adds_to))


#: A tank's rate evaluation as the built-in components declare it.
TANK = [
    _stage("eos", ["rho"], ["p", "c"], loop="particles"),
    _stage("wall state", ["x", "v", "rho", "p", "kind"], ["p", "c", "rho", "v", "x"], scope="walls"),
    _stage("kernel correction", ["x", "m", "rho"], ["kd"]),
    _stage("formulation", ["x", "v", "rho", "m", "p", "c", "kd"], ["dx/dt", "dv/dt", "drho/dt"]),
    _stage("gravity", ["kind"], adds_to=["dv/dt"], loop="particles"),
    _stage("fixed walls", ["kind"], ["dx/dt", "dv/dt", "drho/dt"], loop="particles", scope="walls"),
]


@pytest.mark.parametrize("perm", list(itertools.permutations(range(len(TANK))))[::37])
def test_any_proposal_order_gives_the_order_the_fields_imply(perm):
    """The tank's stages depend on each other in a chain, so every proposal order (a sample of
    the 720) comes out as eos, wall state, correction, formulation, gravity, fixed walls."""
    ordered = order_stages([TANK[k] for k in perm])
    assert [s.name for s in ordered] == [s.name for s in TANK]


def test_the_reasons_are_the_fields():
    ordered = order_stages(TANK)
    by_name = {s.name: s for s in ordered}
    assert dict(by_name["wall state"].after) == {1: ("p", "c")}  # the EOS's outputs it reads
    assert dict(by_name["gravity"].after) == {4: ("dv/dt",)}  # adds to what the formulation set
    assert dict(by_name["fixed walls"].after) == {4: ("dx/dt", "dv/dt", "drho/dt"), 5: ("dv/dt",)}
    # the EOS reads every rho, but what it computes on walls the wall state replaces: no cycle
    assert by_name["eos"].after == ()


def test_a_per_particle_reader_whose_wall_outputs_survive_waits_for_the_override():
    """The exemption is narrow: a per-particle stage that writes something the wall
    override does not replace must see the walls' new values."""
    stages = [
        _stage("viscous stress", ["rho", "gradv"], ["tau"], loop="particles"),
        _stage("wall state", ["p"], ["p", "rho"], scope="walls"),
    ]
    ordered = order_stages(stages)
    assert [s.name for s in ordered] == ["wall state", "viscous stress"]


def test_independent_stages_keep_the_proposal_order():
    a, b = _stage("a", ["x"], ["u"]), _stage("b", ["x"], ["w"])
    assert [s.name for s in order_stages([a, b])] == ["a", "b"]
    assert [s.name for s in order_stages([b, a])] == ["b", "a"]


def test_two_stages_setting_one_field_are_refused_by_name():
    with pytest.raises(ConfigError) as exc:
        order_stages([_stage("eos", ["rho"], ["p", "c"]), _stage("edac pressure", ["x"], ["p"])])
    text = str(exc.value)
    assert "'p'" in text and "'eos'" in text and "'edac pressure'" in text


def test_a_cycle_is_refused_with_the_stages_and_fields():
    with pytest.raises(ConfigError) as exc:
        order_stages([_stage("a", ["w"], ["u"]), _stage("b", ["u"], ["w"])])
    text = str(exc.value)
    assert "cycle" in text and "'a' needs 'b' (w)" in text and "'b' needs 'a' (u)" in text


def test_aliases_are_resolved():
    """``vstar`` is ``v`` when no filter pass runs: a wall state writing ``v`` comes before
    a formulation reading ``vstar``."""
    stages = [_stage("formulation", ["vstar"], ["dx/dt"]), _stage("wall state", ["p"], ["v"], scope="walls")]
    ordered = order_stages(stages, lambda name: "v" if name == "vstar" else name)
    assert [s.name for s in ordered] == ["wall state", "formulation"]


STUDIES = sorted((ROOT / "studies").glob("*.yaml"))


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_every_shipped_pipeline_runs_each_stage_after_what_it_reads(path):
    """In every variant of every shipped study, each stage comes after the stages its
    declared fields depend on; and proposing the stages in reverse gives the same order
    wherever the fields decide it."""
    registry = build_registry()
    study = load_study(path, registry)
    seen = set()
    for case in study.cases():
        if case.variant in seen:
            continue
        seen.add(case.variant)
        setup = instantiate(registry, "scene", case.scene).build()
        parts = scheme_parts(registry, case.scheme)
        pipeline = assemble(parts, setup.dim, setup.rho0, setup.periods, walls=setup.walls is not None)
        stages = pipeline.stages
        after = dependencies(stages, pipeline.layout.resolve)
        for k, before in after.items():
            assert all(a < k for a in before), f"{path.name} {case.variant}: stage {stages[k].name!r} runs before {[stages[a].name for a in before if a > k]}"
        again = order_stages(list(reversed(stages)), pipeline.layout.resolve)
        position = {s.name: n for n, s in enumerate(again)}
        for k, before in after.items():
            for a in before:
                assert position[stages[a].name] < position[stages[k].name]
