"""Particle state: one packed float64 array with a named column layout.

Every particle is a row of ``P[n, ncols]``; a field is a block of columns. The
first columns are the *evolved* fields, in the order ``x`` (``dim``), ``v``
(``dim``), ``rho`` (1) and then any other evolved field a component declares;
their time derivatives sit in the same columns of the rate array ``R[n,
n_evolved]``, so an integrator treats the evolved block as one vector. The
remaining columns are auxiliary fields (mass, pressure, sound speed, and only
those the assembled scheme needs: XSPH velocity, kernel-correction data,
velocity gradient, viscous stress, ...).

Packing the fields of a particle into one row gives every compiled pair
function the same signature (it reads a neighbour's fields from ``P[j]`` at
column offsets fixed when the scheme is assembled) and fetches a neighbour's
data in one or two cache lines.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Column:
    """A field's place in the packed array."""

    name: str
    offset: int
    width: int
    evolved: bool
    description: str

    @property
    def slice(self) -> slice:
        return slice(self.offset, self.offset + self.width)


@dataclass
class Layout:
    """The column layout of a scheme's particle array.

    Fields are declared with :meth:`add` (the standard ones by :meth:`standard`);
    offsets are fixed by :meth:`freeze`: evolved fields first, in declaration
    order, then auxiliary fields. Offsets can be read only after freezing.
    """

    dim: int
    _declared: list[tuple[str, int, bool, str]] = field(default_factory=list)
    _columns: dict[str, Column] | None = None
    #: Names that stand for another field (e.g. ``vstar`` for ``v`` when no filter pass runs).
    _aliases: dict[str, str] = field(default_factory=dict)

    @classmethod
    def standard(cls, dim: int, evolved_pressure: bool = False) -> Layout:
        """The fields every scheme has; ``evolved_pressure``: ``p`` is evolved (a formulation
        with its own pressure equation), not set from ``rho`` by the EOS."""
        layout = cls(dim)
        layout.add("x", dim, evolved=True, description="position [m]")
        layout.add("v", dim, evolved=True, description="velocity [m/s]")
        layout.add("rho", 1, evolved=True, description="density [kg/m^dim]")
        layout.add("m", 1, description="mass [kg]")
        layout.add("p", 1, evolved=evolved_pressure, description="pressure [Pa]")
        layout.add("c", 1, description="sound speed [m/s]")
        return layout

    def add(self, name: str, width: int, *, evolved: bool = False, description: str = "") -> None:
        """Declare a field; declaring an existing name again is allowed if it matches."""
        if self._columns is not None:
            raise RuntimeError(f"layout is frozen; cannot add field {name!r}")
        for other, w, e, _ in self._declared:
            if other == name:
                if (w, e) != (width, evolved):
                    raise ValueError(f"field {name!r} already declared with width {w}, evolved={e}")
                return
        self._declared.append((name, int(width), evolved, description))

    def alias(self, name: str, target: str) -> None:
        """Let ``name`` stand for the declared field ``target`` (same columns)."""
        if self._columns is not None:
            raise RuntimeError(f"layout is frozen; cannot add alias {name!r}")
        if name in self:
            raise ValueError(f"field {name!r} is declared; it cannot also be an alias")
        self._aliases[name] = target

    def resolve(self, name: str) -> str:
        """The declared field a name stands for (itself, unless it is an alias)."""
        return self._aliases.get(name, name)

    def freeze(self) -> Layout:
        if self._columns is None:
            cols: dict[str, Column] = {}
            offset = 0
            for want_evolved in (True, False):
                for name, width, evolved, desc in self._declared:
                    if evolved == want_evolved:
                        cols[name] = Column(name, offset, width, evolved, desc)
                        offset += width
            self._columns = cols
        return self

    @property
    def columns(self) -> dict[str, Column]:
        if self._columns is None:
            raise RuntimeError("layout offsets are fixed only after freeze()")
        return self._columns

    def __contains__(self, name: str) -> bool:
        """Whether ``name`` is a declared field (aliases are not)."""
        return any(d[0] == name for d in self._declared)

    def __getitem__(self, name: str) -> Column:
        return self.columns[self.resolve(name)]

    def offset(self, name: str) -> int:
        return self[name].offset

    @property
    def ncols(self) -> int:
        return sum(d[1] for d in self._declared)

    @property
    def n_evolved(self) -> int:
        return sum(d[1] for d in self._declared if d[2])

    def allocate(self, n: int) -> np.ndarray:
        self.freeze()
        return np.zeros((n, self.ncols), dtype=np.float64)


@dataclass
class ParticleState:
    """The packed particle array, its layout and the time."""

    layout: Layout
    P: np.ndarray
    t: float = 0.0
    #: Original index of each row; rows may be reordered for memory locality.
    ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def n(self) -> int:
        return self.P.shape[0]

    @property
    def dim(self) -> int:
        return self.layout.dim

    def field(self, name: str) -> np.ndarray:
        """A view of one field: ``[n, width]``, or ``[n]`` for scalar fields."""
        col = self.layout[name]
        view = self.P[:, col.slice]
        return view[:, 0] if col.width == 1 else view

    def sorted_field(self, name: str) -> np.ndarray:
        """A copy of a field in the original particle order."""
        order = np.argsort(self.ids, kind="stable")
        return np.array(self.field(name)[order])

    def reorder(self, perm: np.ndarray) -> None:
        """Permute the rows (e.g. into spatial order) keeping track of identities."""
        self.P[:] = self.P[perm]
        self.ids[:] = self.ids[perm]
