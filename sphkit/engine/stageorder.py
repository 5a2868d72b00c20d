"""The order of a rate evaluation's stages, from the fields each stage reads and writes.

The assembly proposes the stages a scheme needs (:mod:`sphkit.engine.assembly`); this module
orders them so that every stage runs after the stages whose results it reads. What a
stage does with a field is one of four things:

``reads``
    it uses the field's value;
``writes``
    it sets the field for every particle (the equation of state's ``p``, the
    formulation's rates);
``adds_to``
    it adds to a field some other stage set (a body force to ``dv/dt``);
``writes`` with ``scope="walls"``
    it overrides the values of the wall particles only (a wall state's ``p`` and ``rho``,
    the fixed walls' zero rates).

For every field this gives the order setter, then adders, then wall overrides, then
readers: an edge from each stage in one group to each stage in a later one. One read
gives no edge: a per-particle stage (``loop == "particles"``) reading a field that a wall
override rewrites, when the override also rewrites everything that stage writes (the
equation of state reads every particle's ``rho``, but the wall state then replaces the
walls' ``p`` and ``c`` it computed from it: the walls' part of that read is dead).

Two stages setting one field, or a cycle, are configuration errors that name the stages
and the fields. Stages with no path between them keep the order in which the assembly
proposed them, so a scheme whose proposal is already consistent runs as proposed.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from dataclasses import replace

from sphkit.contract.errors import ConfigError, Problem
from sphkit.engine.stages import Stage


def _outputs(stage: Stage) -> set[str]:
    return {*stage.writes, *stage.adds_to}


def _dead_at_walls(reader: Stage, override: Stage) -> bool:
    """Whether everything ``reader`` computes at a wall particle is replaced by ``override``
    (so ``reader`` need not see the walls' values ``override`` writes)."""
    return reader.loop == "particles" and reader.scope == "all" and _outputs(reader) <= set(override.writes)


def dependencies(stages: Sequence[Stage], resolve: Callable[[str], str] = lambda name: name) -> dict[int, dict[int, list[str]]]:
    """For each stage (by index), the stages it must follow and the fields that say so."""
    setters: dict[str, list[int]] = {}
    adders: dict[str, list[int]] = {}
    overrides: dict[str, list[int]] = {}
    readers: dict[str, list[int]] = {}
    problems: list[Problem] = []
    for k, s in enumerate(stages):
        for name in dict.fromkeys(resolve(n) for n in s.writes):
            (overrides if s.scope == "walls" else setters).setdefault(name, []).append(k)
        for name in dict.fromkeys(resolve(n) for n in s.adds_to):
            adders.setdefault(name, []).append(k)
        for name in dict.fromkeys(resolve(n) for n in s.reads):
            readers.setdefault(name, []).append(k)
    for name, ks in setters.items():
        if len(ks) > 1:
            who = " and ".join(f"{stages[k].name!r} [{stages[k].provider}]" for k in ks)
            problems.append(
                Problem(
                    f"two stages set the field {name!r} for every particle: {who}",
                    expected="one component that provides it (the others read it, add to it, or override it on walls)",
                )
            )
    if problems:
        raise ConfigError(problems)

    after: dict[int, dict[int, list[str]]] = {k: {} for k in range(len(stages))}

    def edge(a: int, b: int, name: str) -> None:
        if a != b:
            fields = after[b].setdefault(a, [])
            if name not in fields:
                fields.append(name)

    for name in dict.fromkeys([*setters, *adders, *overrides, *readers]):  # (a fixed order: explain's text)
        groups = [setters.get(name, []), adders.get(name, []), overrides.get(name, [])]
        for g, group in enumerate(groups):
            for later in groups[g + 1 :]:
                for a in group:
                    for b in later:
                        edge(a, b, name)
        for r in readers.get(name, []):
            for a in (*groups[0], *groups[1]):
                edge(a, r, name)
            for o in groups[2]:
                if not _dead_at_walls(stages[r], stages[o]):
                    edge(o, r, name)
    return after


def order_stages(stages: Sequence[Stage], resolve: Callable[[str], str] = lambda name: name) -> list[Stage]:
    """The stages in an order that respects :func:`dependencies`, the proposal order among
    independent ones; each returned stage's ``after`` names the earlier stages it waits for
    (by their 1-based place in the result) and why."""
    after = dependencies(stages, resolve)
    waiting = {k: set(before) for k, before in after.items()}
    ready = [k for k, before in waiting.items() if not before]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        k = heapq.heappop(ready)
        order.append(k)
        for b, before in waiting.items():
            if k in before:
                before.discard(k)
                if not before:
                    heapq.heappush(ready, b)
    if len(order) < len(stages):
        stuck = sorted(set(range(len(stages))) - set(order))
        def needs(b: int) -> str:
            return ", ".join(f"{stages[a].name!r} ({', '.join(f)})" for a, f in after[b].items() if a in stuck)

        cycle = "; ".join(f"{stages[b].name!r} needs {needs(b)}" for b in stuck)
        raise ConfigError(
            [
                Problem(
                    f"the scheme's stages depend on each other in a cycle: {cycle}",
                    expected="components whose declared reads and writes can be ordered (Component.fields)",
                )
            ]
        )
    place = {k: n for n, k in enumerate(order, 1)}
    return [
        replace(stages[k], after=tuple((place[a], tuple(f)) for a, f in sorted(after[k].items(), key=lambda kv: place[kv[0]])))
        for k in order
    ]
