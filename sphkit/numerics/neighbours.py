"""Fixed-radius neighbour search with a cell-linked list, compiled with numba.

A neighbour list holds, for every particle ``i``, every particle ``j`` with

.. math::

    |\\mathbf{x}_i - \\mathbf{x}_j| < r_{\\mathrm{search}},

``i`` itself included, in compressed sparse row (CSR) form. Separations are
taken as ``dx = x_i - x_j`` per component, replaced in a periodic dimension of
length ``L`` by its minimum image ``dx - L * floor(dx / L + 0.5)``, and
compared squared (``r2 = dx_0**2 + ... < radius * radius``, summed in order of
dimension), so the cell list and the O(N^2) reference
:func:`brute_force_neighbours` agree bit for bit. Consumers that filter pairs
by distance should compute it the same way.

The search (the "chaining mesh" of R. W. Hockney & J. W. Eastwood, *Computer
Simulation Using Particles*, Adam Hilger 1988, ISBN 978-0-85274-392-8) bins
particles into cells no smaller than the radius with a counting sort, so the
neighbours of a particle lie in its own cell and the ``3**dim`` cells around
it. A count pass and a fill pass over the particles, run in parallel, give the
CSR arrays; a prefix sum of the counts between them gives the row offsets. Work
and memory are O(N) for a bounded number density: the number of cells is
capped at ``4 * n + 1024`` by enlarging cells where the radius is tiny relative
to the extent of the points.

:class:`NeighbourSearch` keeps a list across time steps with a skin (a Verlet
list), rebuilding only when some particle has moved more than half the skin.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphkit.contract.errors import ConfigError, NumericalError, Problem
from sphkit.contract.jit import njit, njit_parallel, njit_particles, prange, threads_for

__all__ = [
    "Box",
    "NeighbourList",
    "NeighbourSearch",
    "brute_force_neighbours",
    "build_neighbours",
    "sort_rows",
    "spatial_order",
]

#: Cells are at least this much (relatively) larger than the search radius, so
#: that rounding in the binning cannot put two neighbours two cells apart (it
#: errs by a few ulps of the cell coordinate: safe below ~10**8 cells a side).
_CELL_MARGIN = 1e-6
#: The cell grid has at most ``_CELLS_PER_PARTICLE * n + _CELLS_EXTRA`` cells.
_CELLS_PER_PARTICLE = 4
_CELLS_EXTRA = 1024
#: Particles per work block of the parallel passes (a block is a contiguous
#: run of particles in cell order, so it reads neighbouring memory).
_BLOCK_PARTICLES = 256
_MAX_BLOCKS = 4096
#: Odd multiplier spreading blocks over threads: consecutive blocks (which may
#: all lie in one dense cluster) go to different threads. Any odd number is a
#: bijection modulo the power-of-two block count.
_BLOCK_SPREAD = 0x9E3779B1
_MAX_PARTICLES = np.iinfo(np.int32).max
_DIMENSIONS = (1, 2, 3)


# -- data ---------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Box:
    """An axis-aligned domain, periodic or not in each dimension.

    Parameters
    ----------
    lower
        Lower corner ``[dim]``.
    upper
        Upper corner ``[dim]``, strictly greater than ``lower`` in every dimension.
    periodic
        Whether each dimension is periodic, ``dim`` booleans. A periodic
        dimension has length ``upper - lower``; positions outside the box in a
        periodic dimension are wrapped into it for binning (the positions
        themselves are not changed), and separations use the minimum image. In
        a non-periodic dimension the bounds do not restrict the search: the
        cell grid spans the points there, so points may lie outside the box.

    Raises
    ------
    ConfigError
        If the lengths of the three fields differ or ``upper <= lower``.
    """

    lower: np.ndarray
    upper: np.ndarray
    periodic: tuple[bool, ...]

    def __post_init__(self) -> None:
        lower = np.array(self.lower, dtype=np.float64, ndmin=1)
        upper = np.array(self.upper, dtype=np.float64, ndmin=1)
        periodic = tuple(bool(p) for p in np.atleast_1d(self.periodic))
        problems = []
        if lower.ndim != 1 or upper.ndim != 1 or not (len(lower) == len(upper) == len(periodic)):
            problems.append(
                Problem(
                    "the box's lower corner, upper corner and periodic flags need one entry per dimension",
                    path=("box",),
                    expected="three sequences of equal length",
                    found=f"lower {lower.shape}, upper {upper.shape}, periodic of length {len(periodic)}",
                )
            )
        elif not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
            problems.append(
                Problem(
                    "the box's corners must be finite, the upper above the lower in every dimension",
                    path=("box",),
                    expected="lower < upper",
                    found=f"lower {lower.tolist()}, upper {upper.tolist()}",
                )
            )
        if problems:
            raise ConfigError(problems)
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "periodic", periodic)

    @property
    def dim(self) -> int:
        return len(self.periodic)

    @property
    def lengths(self) -> np.ndarray:
        """Edge lengths ``upper - lower`` ``[dim]``."""
        return self.upper - self.lower

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Box):
            return NotImplemented
        return (
            self.periodic == other.periodic
            and np.array_equal(self.lower, other.lower)
            and np.array_equal(self.upper, other.upper)
        )

    def __hash__(self) -> int:
        return hash((tuple(self.lower.tolist()), tuple(self.upper.tolist()), self.periodic))


@dataclass(frozen=True, eq=False)
class NeighbourList:
    """Neighbours of every particle within ``radius``, in CSR form.

    Row ``i`` is ``indices[offsets[i]:offsets[i + 1]]``: every ``j`` with
    ``|x_i - x_j| < radius``, ``i`` itself included. The order within a row is
    deterministic (the same input gives the same order, whatever the number of
    threads) but otherwise unspecified; :func:`sort_rows` sorts it. The arrays
    are made read-only, since a list may be handed out more than once.

    Attributes
    ----------
    offsets
        Row starts ``[n + 1]``, int64, ``offsets[0] == 0``, ``offsets[n] == nnz``.
    indices
        Neighbour indices ``[nnz]``, int32.
    radius
        The radius the list was built with.
    """

    offsets: np.ndarray
    indices: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        self.offsets.setflags(write=False)
        self.indices.setflags(write=False)

    @property
    def n(self) -> int:
        """Number of particles (rows)."""
        return len(self.offsets) - 1

    @property
    def nnz(self) -> int:
        """Number of (i, j) pairs, self-pairs included."""
        return int(self.offsets[-1])

    def row(self, i: int) -> np.ndarray:
        """The neighbours of particle ``i`` ``[counts()[i]]`` (a view)."""
        return self.indices[self.offsets[i] : self.offsets[i + 1]]

    def counts(self) -> np.ndarray:
        """Number of neighbours of each particle ``[n]``, int64, self included."""
        return np.diff(self.offsets)

    def to_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """All pairs as two arrays ``(i, j)``, each ``[nnz]`` int32, in list order."""
        i = np.repeat(np.arange(self.n, dtype=np.int32), self.counts())
        return i, np.array(self.indices)


# -- input checks and the cell grid ----------------------------------------------


def _as_positions(x: np.ndarray, box: Box | None) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] not in _DIMENSIONS:
        raise ConfigError(
            [
                Problem(
                    "positions must be a 2-D array with one row per particle and one column per dimension",
                    expected="shape [n, dim] with dim in 1, 2 or 3",
                    found=f"shape {list(x.shape)}",
                )
            ]
        )
    if x.shape[0] > _MAX_PARTICLES:
        raise ConfigError(
            [
                Problem(
                    "too many particles for int32 neighbour indices",
                    expected=f"at most {_MAX_PARTICLES}",
                    found=str(x.shape[0]),
                )
            ]
        )
    if box is not None and box.dim != x.shape[1]:
        raise ConfigError(
            [
                Problem(
                    "the box and the positions have different dimensions",
                    path=("box",),
                    expected=f"a box of dimension {x.shape[1]}",
                    found=f"a box of dimension {box.dim}",
                )
            ]
        )
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(x), axis=1))[0])
        raise NumericalError(f"particle {bad} has a non-finite position {x[bad].tolist()}")
    return x


def _check_radius(radius: float, name: str = "radius") -> float:
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0.0):
        problem = Problem(f"{name} must be positive and finite", path=(name,), expected="> 0", found=repr(radius))
        raise ConfigError([problem])
    return radius


def _check_periodic_lengths(box: Box | None, radius: float, what: str) -> None:
    """Raise if a periodic length is shorter than twice the search radius.

    Below that, a particle could lie within the radius of another through two
    periodic images at once, and the minimum image would be ambiguous.
    """
    if box is None:
        return
    problems = [
        Problem(
            f"periodic dimension {d} is shorter than twice the {what} ({2 * radius:g}): a particle "
            "could then be a neighbour of another through two periodic images, and the minimum "
            "image convention would be ambiguous; enlarge the box or reduce the radius",
            path=("box", "upper", d),
            expected=f"upper - lower >= {2 * radius:g}",
            found=f"{length:g}",
        )
        for d, (length, periodic) in enumerate(zip(box.lengths.tolist(), box.periodic, strict=True))
        if periodic and length < 2.0 * radius
    ]
    if problems:
        raise ConfigError(problems)


@dataclass(frozen=True, eq=False)
class _Grid:
    """A cell grid over the points: the arrays the compiled passes take.

    Cell ``(c_0, ..., c_{dim-1})`` has linear index ``sum(c_d * strides[d])``.
    ``lo[d]..hi[d]`` are the cell offsets to visit in dimension ``d``: ``-1..1``
    except in periodic dimensions of one or two cells, where wrapping would
    visit a cell twice.
    """

    lower: np.ndarray  # [dim] float64
    inv_size: np.ndarray  # [dim] float64, cells per unit length (0 for a flat dimension)
    ncell: np.ndarray  # [dim] int64
    strides: np.ndarray  # [dim] int64
    periodic: np.ndarray  # [dim] bool
    lengths: np.ndarray  # [dim] float64, periodic lengths (unused where not periodic)
    lo: np.ndarray  # [dim] int64
    hi: np.ndarray  # [dim] int64

    @property
    def total(self) -> int:
        return int(np.prod(self.ncell))


def _make_grid(x: np.ndarray, cell_size: float, box: Box | None) -> _Grid:
    """Cells of at least ``cell_size`` (slightly more) over the points ``x`` ``[n, dim]``."""
    n, dim = x.shape
    periodic = np.array(box.periodic if box is not None else (False,) * dim, dtype=np.bool_)
    lower, upper = _bounds(x) if n else (np.zeros(dim), np.zeros(dim))
    lengths = np.ones(dim)
    if box is not None:
        lower = np.where(periodic, box.lower, lower)
        upper = np.where(periodic, box.upper, upper)
        lengths = np.where(periodic, box.lengths, 1.0)
    extent = upper - lower
    cap = _CELLS_PER_PARTICLE * n + _CELLS_EXTRA
    wanted = np.floor(np.minimum(extent / (cell_size * (1.0 + _CELL_MARGIN)), cap))
    ncell = np.maximum(wanted, 1.0).astype(np.int64)
    while np.prod(ncell.astype(np.float64)) > cap:
        shrink = (np.prod(ncell.astype(np.float64)) / cap) ** (1.0 / dim)
        smaller = np.maximum(np.floor(ncell / shrink), 1).astype(np.int64)
        if np.array_equal(smaller, ncell):
            smaller[np.argmax(ncell)] //= 2
        ncell = smaller
    inv_size = np.where(extent > 0.0, ncell / np.where(extent > 0.0, extent, 1.0), 0.0)
    strides = np.ones(dim, dtype=np.int64)
    for d in range(dim - 2, -1, -1):
        strides[d] = strides[d + 1] * ncell[d + 1]
    lo = np.where(periodic & (ncell < 3), 0, -1).astype(np.int64)
    hi = np.where(periodic & (ncell == 1), 0, 1).astype(np.int64)
    return _Grid(lower, inv_size, ncell, strides, periodic, lengths, lo, hi)


def _block_count(n: int) -> int:
    """A power of two near ``n / _BLOCK_PARTICLES``, at least 1."""
    wanted = min(max(n // _BLOCK_PARTICLES, 1), _MAX_BLOCKS)
    return 1 << (wanted.bit_length() - 1)


# -- compiled passes -------------------------------------------------------------


def _minimum_image(dx: Any, length: Any) -> Any:
    """The periodic image of a separation nearest zero (scalars or arrays)."""
    return dx - length * np.floor(dx / length + 0.5)


_minimum_image_jit = njit(inline="always")(_minimum_image)


@njit_particles
def _bounds(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners ``[dim]`` of the bounding box of ``x`` ``[n, dim]``, n > 0.

    (numpy's ``x.min(axis=0)`` is several times slower on a tall ``[n, dim]`` array.)
    """
    n, dim = x.shape
    nblocks = 64
    block = (n + nblocks - 1) // nblocks
    lows = np.empty((nblocks, dim))
    highs = np.empty((nblocks, dim))
    for b in prange(nblocks):
        for d in range(dim):
            lows[b, d] = x[0, d]
            highs[b, d] = x[0, d]
        for i in range(b * block, min(n, (b + 1) * block)):
            for d in range(dim):
                lows[b, d] = min(lows[b, d], x[i, d])
                highs[b, d] = max(highs[b, d], x[i, d])
    lower = np.empty(dim)
    upper = np.empty(dim)
    for d in range(dim):
        lower[d] = lows[:, d].min()
        upper[d] = highs[:, d].max()
    return lower, upper


@njit(inline="always")
def _cell_coordinate(xd: float, lower: float, inv_size: float, ncell: int, periodic: bool, length: float) -> int:
    """The cell of coordinate ``xd`` along one dimension, wrapped if periodic, clamped into the grid."""
    s = xd - lower
    if periodic:
        s = s - length * np.floor(s / length)
    c = int(np.floor(s * inv_size))
    if c < 0:
        return 0
    if c >= ncell:
        return ncell - 1
    return c


@njit_particles
def _bin(
    x: np.ndarray,
    lower: np.ndarray,
    inv_size: np.ndarray,
    ncell: np.ndarray,
    strides: np.ndarray,
    periodic: np.ndarray,
    lengths: np.ndarray,
) -> np.ndarray:
    """Linear cell index of every particle ``[n]``."""
    n, dim = x.shape
    cell_of = np.empty(n, dtype=np.int64)
    for i in prange(n):
        c = 0
        for d in range(dim):
            cd = _cell_coordinate(x[i, d], lower[d], inv_size[d], ncell[d], periodic[d], lengths[d])
            c += strides[d] * cd
        cell_of[i] = c
    return cell_of


@njit
def _counting_sort(cell_of: np.ndarray, ncells: int) -> tuple[np.ndarray, np.ndarray]:
    """Stable sort of particles by cell: ``(cell_start [ncells + 1], order [n])``.

    The particles of cell ``c`` are ``order[cell_start[c]:cell_start[c + 1]]``,
    in ascending index.
    """
    n = cell_of.shape[0]
    cell_start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(n):
        cell_start[cell_of[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    cursor = cell_start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell_of[i]
        order[cursor[c]] = i
        cursor[c] += 1
    return cell_start, order


@njit_particles
def _gather(x: np.ndarray, cell_of: np.ndarray, order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``[n, dim]`` and cells ``[n]`` in cell order."""
    n, dim = x.shape
    x_sorted = np.empty((n, dim), dtype=np.float64)
    cell_sorted = np.empty(n, dtype=np.int64)
    for k in prange(n):
        i = order[k]
        cell_sorted[k] = cell_of[i]
        for d in range(dim):
            x_sorted[k, d] = x[i, d]
    return x_sorted, cell_sorted


@njit(inline="always")
def _neighbour_cells(
    c: int,
    ncell: np.ndarray,
    strides: np.ndarray,
    periodic: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    out: np.ndarray,
) -> None:
    """Write the linear indices of the cells around cell ``c`` into ``out[:3**dim]``, -1 for none.

    ``out[3**dim:]`` is scratch space for the coordinates of ``c``.
    """
    dim = ncell.shape[0]
    m = 3**dim
    for d in range(dim):
        out[m + d] = (c // strides[d]) % ncell[d]
    for k in range(m):
        rem = k
        linear = 0
        for d in range(dim):
            o = rem % 3 - 1
            rem //= 3
            q = out[m + d] + o
            if o < lo[d] or o > hi[d]:
                linear = -1
                break
            if periodic[d]:
                if q < 0:
                    q += ncell[d]
                elif q >= ncell[d]:
                    q -= ncell[d]
            elif q < 0 or q >= ncell[d]:
                linear = -1
                break
            linear += q * strides[d]
        out[k] = linear


@functools.cache
def _pair_pass(dim: int, fill: bool) -> Any:
    """The count pass (``fill=False``) or the fill pass for ``dim`` dimensions.

    Compiled for each dimension and pass, so that the loops over dimensions
    unroll (this triples the speed of the search) and each pass keeps only its
    own work.
    """
    m = 3**dim

    @njit_parallel
    def pair_pass(
        x_sorted: np.ndarray,
        cell_sorted: np.ndarray,
        order: np.ndarray,
        cell_start: np.ndarray,
        ncell: np.ndarray,
        strides: np.ndarray,
        periodic: np.ndarray,
        lengths: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        r2max: float,
        nblocks: int,
        counts: np.ndarray,
        offsets: np.ndarray,
        indices: np.ndarray,
    ) -> None:
        """Count (``fill=False``, into ``counts [n]``) or list (``fill=True``,
        into ``indices`` at ``offsets [n + 1]``) the neighbours of every particle.

        Both passes visit candidates in the same order, so the fill pass finds
        exactly the neighbours the count pass counted, in a fixed order.
        """
        n = x_sorted.shape[0]
        block = (n + nblocks - 1) // nblocks
        scratch = np.empty((nblocks, m + dim), dtype=np.int64)
        for b in prange(nblocks):
            pb = (b * _BLOCK_SPREAD) % nblocks
            around = scratch[pb]
            current = -1
            for k in range(pb * block, min(n, (pb + 1) * block)):
                c = cell_sorted[k]
                if c != current:
                    _neighbour_cells(c, ncell, strides, periodic, lo, hi, around)
                    current = c
                i = order[k]
                found = 0
                if fill:
                    # Store every candidate and advance only past neighbours:
                    # branch-free, and the row is known full at ``wanted``.
                    base = offsets[i]
                    wanted = offsets[i + 1] - base
                for t in range(m):
                    nc = around[t]
                    if nc < 0:
                        continue
                    for q in range(cell_start[nc], cell_start[nc + 1]):
                        r2 = 0.0
                        for d in range(dim):
                            dx = x_sorted[k, d] - x_sorted[q, d]
                            if periodic[d]:
                                dx = _minimum_image_jit(dx, lengths[d])
                            r2 += dx * dx
                        if fill:
                            indices[base + found] = order[q]
                            found += r2 < r2max
                            if found == wanted:
                                break
                        else:
                            found += r2 < r2max
                    if fill and found == wanted:
                        break
                if not fill:
                    counts[i] = found

    return pair_pass


@njit_particles
def _max_displacement2(x: np.ndarray, x_ref: np.ndarray, periodic: np.ndarray, lengths: np.ndarray) -> float:
    """Largest squared displacement ``|x - x_ref|**2`` (minimum image where periodic);
    ``inf`` if a position is not finite."""
    n, dim = x.shape
    nblocks = 64
    block = (n + nblocks - 1) // nblocks
    largest = np.zeros(nblocks)
    for b in prange(nblocks):
        worst = 0.0
        for i in range(b * block, min(n, (b + 1) * block)):
            r2 = 0.0
            for d in range(dim):
                dx = x[i, d] - x_ref[i, d]
                if periodic[d]:
                    dx = _minimum_image_jit(dx, lengths[d])
                r2 += dx * dx
            if r2 > worst or r2 != r2:
                worst = r2 if r2 == r2 else math.inf  # a NaN position moved "infinitely"
        largest[b] = worst
    return largest.max()


@njit_parallel
def _morton_keys(
    x: np.ndarray,
    lower: np.ndarray,
    inv_size: np.ndarray,
    ncell: np.ndarray,
    periodic: np.ndarray,
    lengths: np.ndarray,
    shift: int,
) -> np.ndarray:
    """Z-order key of the (coarsened by ``shift`` bits) cell of every particle ``[n]``."""
    n, dim = x.shape
    bits = 63 // dim
    keys = np.empty(n, dtype=np.int64)
    for i in prange(n):
        key = 0
        for d in range(dim):
            c = _cell_coordinate(x[i, d], lower[d], inv_size[d], ncell[d], periodic[d], lengths[d]) >> shift
            for b in range(bits):
                key |= ((c >> b) & 1) << (b * dim + d)
        keys[i] = key
    return keys


# -- public functions ------------------------------------------------------------


def build_neighbours(x: np.ndarray, radius: float, box: Box | None = None) -> NeighbourList:
    """All pairs closer than ``radius``, by a cell-linked list.

    Parameters
    ----------
    x
        Positions ``[n, dim]``, ``dim`` in 1, 2, 3.
    radius
        Search radius; a pair is listed when ``r2 < radius * radius``.
    box
        The domain, for periodicity. Without one (or in its non-periodic
        dimensions) the cell grid spans the bounding box of the points.
        Positions outside the box in a periodic dimension are wrapped into it.

    Returns
    -------
    NeighbourList
        Every row contains its own particle. Rows are in a deterministic order:
        by the neighbouring cells visited, then by ascending index.

    Raises
    ------
    ConfigError
        For a non-positive radius, a box of the wrong dimension, positions not
        shaped ``[n, dim]``, or a periodic length below ``2 * radius``.
    NumericalError
        If a position is not finite.
    """
    radius = _check_radius(radius)
    x = _as_positions(x, box)
    _check_periodic_lengths(box, radius, "search radius")
    if len(x) == 0:
        return NeighbourList(np.zeros(1, dtype=np.int64), np.empty(0, dtype=np.int32), radius)
    with threads_for(len(x)):
        offsets, indices = _cell_list(x, radius, box)
    return NeighbourList(offsets, indices, radius)


def _cell_list(x: np.ndarray, radius: float, box: Box | None) -> tuple[np.ndarray, np.ndarray]:
    """The CSR arrays ``(offsets [n + 1], indices [nnz])`` of :func:`build_neighbours`, n > 0."""
    n, dim = x.shape
    grid = _make_grid(x, radius, box)
    cell_of = _bin(x, grid.lower, grid.inv_size, grid.ncell, grid.strides, grid.periodic, grid.lengths)
    cell_start, order = _counting_sort(cell_of, grid.total)
    x_sorted, cell_sorted = _gather(x, cell_of, order)
    counts = np.empty(n, dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    indices = np.empty(0, dtype=np.int32)
    nblocks = _block_count(n)

    def run(fill: bool) -> None:
        _pair_pass(dim, fill)(
            x_sorted, cell_sorted, order, cell_start,
            grid.ncell, grid.strides, grid.periodic, grid.lengths, grid.lo, grid.hi,
            radius * radius, nblocks, counts, offsets, indices,
        )  # fmt: skip

    run(fill=False)
    np.cumsum(counts, out=offsets[1:])
    indices = np.empty(int(offsets[-1]), dtype=np.int32)
    run(fill=True)
    return offsets, indices


def brute_force_neighbours(x: np.ndarray, radius: float, box: Box | None = None) -> NeighbourList:
    """The same list as :func:`build_neighbours` by testing all ``n**2`` pairs with numpy.

    A reference for tests: O(N^2) time, rows sorted by ``j``. Parameters,
    return value and errors as :func:`build_neighbours`.
    """
    radius = _check_radius(radius)
    x = _as_positions(x, box)
    _check_periodic_lengths(box, radius, "search radius")
    n, dim = x.shape
    periodic = box.periodic if box is not None else (False,) * dim
    lengths = box.lengths if box is not None else np.ones(dim)
    r2max = radius * radius
    counts = np.zeros(n, dtype=np.int64)
    columns = []
    rows_per_chunk = max(1, 2**22 // max(n, 1))
    for start in range(0, n, rows_per_chunk):
        xi = x[start : start + rows_per_chunk]
        r2 = np.zeros((len(xi), n))
        for d in range(dim):
            dx = xi[:, None, d] - x[None, :, d]
            if periodic[d]:
                dx = _minimum_image(dx, lengths[d])
            r2 = r2 + dx * dx
        close = r2 < r2max
        counts[start : start + len(xi)] = close.sum(axis=1)
        columns.append(np.nonzero(close)[1].astype(np.int32))
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    indices = np.concatenate(columns) if columns else np.empty(0, dtype=np.int32)
    return NeighbourList(offsets, indices, radius)


def sort_rows(nl: NeighbourList) -> NeighbourList:
    """The same list with every row sorted by ascending ``j``."""
    i, j = nl.to_pairs()
    order = np.lexsort((j, i))
    return NeighbourList(np.array(nl.offsets), j[order], nl.radius)


def spatial_order(x: np.ndarray, cell_size: float, box: Box | None = None) -> np.ndarray:
    """A permutation that sorts particles along a Z (Morton) curve through cells.

    Particles in one cell stay in ascending index, and nearby cells come close
    together in the order, so ``x[perm]`` keeps neighbours close in memory.

    Parameters
    ----------
    x
        Positions ``[n, dim]``.
    cell_size
        Edge of the cells, typically the search radius. The cells are enlarged
        as in :func:`build_neighbours` where they would be too many.
    box
        As for :func:`build_neighbours`; periodic positions are wrapped.

    Returns
    -------
    numpy.ndarray
        ``perm`` ``[n]``, int64: apply as ``x[perm]`` (and to every other
        per-particle array).
    """
    cell_size = _check_radius(cell_size, "cell_size")
    x = _as_positions(x, box)
    if x.shape[0] == 0:
        return np.empty(0, dtype=np.int64)
    grid = _make_grid(x, cell_size, box)
    bits = 63 // x.shape[1]
    shift = max(0, int(grid.ncell.max() - 1).bit_length() - bits)
    with threads_for(len(x)):
        keys = _morton_keys(x, grid.lower, grid.inv_size, grid.ncell, grid.periodic, grid.lengths, shift)
    return np.argsort(keys, kind="stable").astype(np.int64)


class NeighbourSearch:
    """A neighbour list kept across time steps with a skin (a Verlet list).

    The list is built with radius ``radius + skin`` and reused until some
    particle has moved more than ``skin / 2`` since the build: until then,
    every pair now closer than ``radius`` was closer than ``radius + skin``
    then, so it is in the list. The list also holds pairs in the skin, up to
    ``radius + skin`` apart: **consumers must still test** ``r < radius`` for
    every pair (a kernel with compact support does so by itself).

    Parameters
    ----------
    radius
        The interaction radius (e.g. the kernel's support radius).
    skin
        Extra search distance, >= 0. ``0`` rebuilds whenever any particle moved.
    box
        The domain, as for :func:`build_neighbours`. Displacements are measured
        with the minimum image, so wrapping particles into a periodic box does
        not count as moving them.

    Attributes
    ----------
    builds
        How many times the list was built.
    calls
        How many times :meth:`update` was called.
    """

    def __init__(self, radius: float, skin: float = 0.0, box: Box | None = None) -> None:
        self.radius = _check_radius(radius)
        skin = float(skin)
        if not (math.isfinite(skin) and skin >= 0.0):
            problem = Problem("skin must be finite and >= 0", path=("skin",), expected=">= 0", found=repr(skin))
            raise ConfigError([problem])
        self.skin = skin
        self.box = box
        _check_periodic_lengths(box, self.list_radius, "search radius plus the skin")
        self.builds = 0
        self.calls = 0
        self._reference: np.ndarray | None = None
        self._list: NeighbourList | None = None
        self._periodic: np.ndarray | None = None
        self._lengths: np.ndarray | None = None

    def state(self) -> dict[str, Any]:
        """What a checkpoint needs to continue with the very same lists."""
        out: dict[str, Any] = {"builds": self.builds, "calls": self.calls}
        if self._list is not None and self._reference is not None:
            out.update(offsets=np.array(self._list.offsets), indices=np.array(self._list.indices), reference=self._reference.copy())
        return out

    def restore(self, state: dict[str, Any]) -> None:
        """Undo :meth:`state`."""
        self.builds = int(state["builds"])
        self.calls = int(state["calls"])
        if "offsets" in state:
            self._list = NeighbourList(np.array(state["offsets"]), np.array(state["indices"]), self.list_radius)
            self._reference = np.array(state["reference"])
        else:
            self._list = None
            self._reference = None

    @property
    def list_radius(self) -> float:
        """The radius the list is built with, ``radius + skin``."""
        return self.radius + self.skin

    def max_displacement(self, x: np.ndarray) -> float:
        """The largest distance a particle of ``x`` ``[n, dim]`` moved since the last build.

        ``inf`` before the first build or when the particle count changed.
        """
        return self._max_displacement(_as_positions(x, self.box))

    def update(self, x: np.ndarray, force: bool = False) -> NeighbourList:
        """The neighbour list for positions ``x`` ``[n, dim]``, rebuilt only if needed.

        Rebuilds on the first call, when the number of particles changed, when
        ``force`` is true, or when a particle moved more than ``skin / 2``
        since the last build; otherwise returns the previous list.
        """
        self.calls += 1
        # the common case first: no rebuild, and ``x`` (any layout, e.g. a view of the
        # particle array) read in place; a non-finite position shows as an infinite
        # displacement and is reported by the rebuild's checks
        if not force and self._list is not None and self._max_displacement(x) <= 0.5 * self.skin:
            return self._list
        x = _as_positions(x, self.box)
        self._list = build_neighbours(x, self.list_radius, self.box)
        self._reference = x.copy()
        self.builds += 1
        return self._list

    def _max_displacement(self, x: np.ndarray) -> float:
        reference = self._reference
        if reference is None or reference.shape != np.shape(x) or np.ndim(x) != 2:
            return math.inf
        if len(x) == 0:
            return 0.0
        if self._periodic is None or len(self._periodic) != x.shape[1]:
            dim = x.shape[1]
            self._periodic = np.array(self.box.periodic if self.box is not None else (False,) * dim, dtype=np.bool_)
            self._lengths = self.box.lengths if self.box is not None else np.ones(dim)
        return math.sqrt(_max_displacement2(np.asarray(x, dtype=np.float64), reference, self._periodic, self._lengths))
