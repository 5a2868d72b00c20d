"""Tests of the cell-list neighbour search against the O(N^2) reference."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphkit.contract.errors import ConfigError, NumericalError
from sphkit.contract.jit import PARALLEL_FROM
from sphkit.numerics.neighbours import (
    Box,
    NeighbourList,
    NeighbourSearch,
    brute_force_neighbours,
    build_neighbours,
    sort_rows,
    spatial_order,
)

KINDS = ("uniform", "clustered", "duplicates", "lattice", "single", "empty")


@dataclass(frozen=True, eq=False)
class Scene:
    """A point cloud, a radius and a box (or none) for one example."""

    x: np.ndarray
    radius: float
    box: Box | None
    kind: str

    def __repr__(self) -> str:  # hypothesis prints this for a failing example
        box = "None" if self.box is None else f"Box({self.box.lower}, {self.box.upper}, {self.box.periodic})"
        shape = f"n={len(self.x)}, dim={self.x.shape[1]}"
        return f"Scene(kind={self.kind}, {shape}, radius={self.radius!r}, box={box})"


@st.composite
def scenes(draw: st.DrawFn, max_n: int = 300, kinds: tuple[str, ...] = KINDS, min_n: int = 2) -> Scene:
    """Clouds of every shape the search must handle, in 1, 2 and 3 dimensions.

    Positions come from a seeded numpy generator (fast, and hypothesis still
    shrinks the structure: kind, size, dimension, periodicity, radius).
    """
    dim = draw(st.sampled_from((1, 2, 3)))
    kind = draw(st.sampled_from(kinds))
    n = {"single": 1, "empty": 0}.get(kind)
    if n is None:
        n = draw(st.integers(min_n, max_n))
    periodic = tuple(draw(st.lists(st.booleans(), min_size=dim, max_size=dim)))
    with_box = any(periodic) or draw(st.booleans())
    lower = np.array(draw(st.lists(st.sampled_from((0.0, -1.0, 0.25)), min_size=dim, max_size=dim)))
    lengths = np.array(draw(st.lists(st.sampled_from((1.0, 0.75, 1.5, 2.0)), min_size=dim, max_size=dim)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))

    if kind == "lattice":
        # dyadic coordinates and radius: many pairs exactly at the radius
        x = lower + lengths * rng.integers(0, 8, size=(n, dim)) / 8
        radius = draw(st.integers(1, 4)) / 8 * float(lengths.min())
    else:
        x = lower + lengths * rng.random((n, dim))
        radius = draw(st.floats(0.01, 0.5)) * float(lengths.min())
    if kind == "clustered":
        blobs = draw(st.integers(1, 4))
        centres = lower + lengths * rng.random((blobs, dim))
        widths = 10.0 ** rng.uniform(-4, -1, size=blobs) * lengths.min()
        which = rng.integers(0, blobs, size=n)
        x = centres[which] + widths[which, None] * rng.standard_normal((n, dim))
    if kind == "duplicates":
        copies = rng.integers(0, n, size=n // 2)
        x[rng.integers(0, n, size=n // 2)] = x[copies]

    box = Box(lower, lower + lengths, periodic) if with_box else None
    if box is not None and n and draw(st.booleans()):
        # points exactly on the faces, and (periodic dimensions) a period outside
        on_face = rng.random((n, dim)) < 0.2
        x = np.where(on_face, np.where(rng.random((n, dim)) < 0.5, box.lower, box.upper), x)
        shifted = (rng.random((n, dim)) < 0.1) & np.array(periodic)
        x = x + shifted * lengths * rng.choice([-1.0, 1.0], size=(n, dim))
    return Scene(np.ascontiguousarray(x), radius, box, kind)


def box_of(lower: list[float], upper: list[float], periodic: tuple[bool, ...]) -> Box:
    return Box(np.array(lower, dtype=float), np.array(upper, dtype=float), periodic)


def pair_set(nl: NeighbourList) -> set[tuple[int, int]]:
    i, j = nl.to_pairs()
    return set(zip(i.tolist(), j.tolist(), strict=True))


def squared_separations(x: np.ndarray, i: np.ndarray, j: np.ndarray, box: Box | None) -> np.ndarray:
    """``|x_i - x_j|**2`` ``[m]`` as the module defines it (minimum image, summed in order)."""
    r2 = np.zeros(len(i))
    for d in range(x.shape[1]):
        dx = x[i, d] - x[j, d]
        if box is not None and box.periodic[d]:
            length = box.lengths[d]
            dx = dx - length * np.floor(dx / length + 0.5)
        r2 = r2 + dx * dx
    return r2


def assert_same(a: NeighbourList, b: NeighbourList) -> None:
    a, b = sort_rows(a), sort_rows(b)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.indices, b.indices)


# -- the cell list equals brute force ----------------------------------------------


@settings(max_examples=500, deadline=None)
@given(scenes())
def test_cell_list_equals_brute_force(scene: Scene) -> None:
    nl = build_neighbours(scene.x, scene.radius, scene.box)
    assert nl.offsets.dtype == np.int64 and nl.indices.dtype == np.int32
    assert nl.n == len(scene.x) and nl.radius == scene.radius
    assert_same(nl, brute_force_neighbours(scene.x, scene.radius, scene.box))


@settings(max_examples=60, deadline=None)
@given(scenes(kinds=("uniform", "clustered", "duplicates", "lattice")))
def test_every_row_holds_itself_and_the_relation_is_symmetric(scene: Scene) -> None:
    nl = build_neighbours(scene.x, scene.radius, scene.box)
    i, j = nl.to_pairs()
    assert all(k in nl.row(k) for k in range(nl.n))
    assert np.count_nonzero(i == j) == nl.n
    assert pair_set(nl) == {(b, a) for a, b in pair_set(nl)}


@settings(max_examples=8, deadline=None)
@given(scenes(min_n=PARALLEL_FROM, max_n=PARALLEL_FROM + 1000, kinds=("uniform", "clustered", "duplicates")))
def test_large_clouds_searched_in_parallel_match_and_do_not_depend_on_the_thread_count(scene: Scene) -> None:
    threads = numba.get_num_threads()
    parallel = build_neighbours(scene.x, scene.radius, scene.box)
    numba.set_num_threads(1)
    try:
        serial = build_neighbours(scene.x, scene.radius, scene.box)
    finally:
        numba.set_num_threads(threads)
    again = build_neighbours(scene.x, scene.radius, scene.box)
    for other in (serial, again):
        np.testing.assert_array_equal(parallel.offsets, other.offsets)
        np.testing.assert_array_equal(parallel.indices, other.indices)
    assert_same(parallel, brute_force_neighbours(scene.x, scene.radius, scene.box))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_empty_and_single_particle(dim: int) -> None:
    empty = build_neighbours(np.empty((0, dim)), 0.1)
    assert empty.n == 0 and empty.nnz == 0 and empty.offsets.tolist() == [0]
    assert empty.to_pairs()[0].size == 0
    single = build_neighbours(np.full((1, dim), 0.5), 0.1, Box(np.zeros(dim), np.ones(dim), (True,) * dim))
    assert single.offsets.tolist() == [0, 1] and single.indices.tolist() == [0]


def test_list_helpers_on_a_small_example() -> None:
    x = np.array([[0.0], [0.5], [1.2], [0.9]])
    nl = sort_rows(build_neighbours(x, 0.6))
    assert (nl.n, nl.nnz) == (4, 10)
    assert nl.counts().tolist() == [2, 3, 2, 3]
    assert nl.row(1).tolist() == [0, 1, 3]
    i, j = nl.to_pairs()
    assert i.tolist() == [0, 0, 1, 1, 1, 2, 2, 3, 3, 3]
    assert j.tolist() == [0, 1, 0, 1, 3, 2, 3, 1, 2, 3]
    with pytest.raises(ValueError):
        nl.indices[0] = 5  # handed-out lists are read-only


def test_pairs_exactly_at_the_radius_are_excluded() -> None:
    x = np.array([[0.0, 0.0], [0.25, 0.0], [0.0, 0.5]])
    nl = sort_rows(build_neighbours(x, 0.25))
    assert nl.counts().tolist() == [1, 1, 1]


@pytest.mark.parametrize(
    ("length", "radius"),
    [(1.0, 0.5), (1.0, 0.45), (1.0, 0.3), (1.0, 0.2)],  # one, two, three and more cells per period
)
def test_periodic_neighbours_across_the_boundary_with_few_cells(length: float, radius: float) -> None:
    x = np.array([[0.01, 0.5], [length - 0.01, 0.5], [0.5 * length, 0.5], [0.0, 0.5], [length, 0.5]])
    box = box_of([0.0, 0.0], [length, 1.0], (True, False))
    nl = build_neighbours(x, radius, box)
    assert_same(nl, brute_force_neighbours(x, radius, box))
    assert {(0, 1), (1, 0), (3, 4)} <= pair_set(nl)  # through the boundary, faces coincide
    assert nl.counts().max() <= len(x)  # no pair listed twice


def test_points_outside_a_periodic_box_are_wrapped() -> None:
    box = box_of([0.0], [1.0], (True,))
    x = np.array([[0.05], [0.95], [3.05], [-1.95]])
    nl = sort_rows(build_neighbours(x, 0.2, box))
    assert all(nl.row(k).tolist() == [0, 1, 2, 3] for k in range(4))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cell_grid_stays_small_when_the_radius_is_tiny(dim: int) -> None:
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.random((50, dim)) * 1e12, np.zeros((2, dim))])
    nl = build_neighbours(x, 1e-6)
    assert_same(nl, brute_force_neighbours(x, 1e-6))
    assert pair_set(nl) >= {(50, 51), (51, 50)}

    from sphkit.numerics.neighbours import _make_grid  # the guard itself: O(n) cells

    assert _make_grid(x, 1e-6, None).total <= 4 * len(x) + 1024


# -- spatial order ---------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(scenes())
def test_spatial_order_is_a_permutation_that_keeps_the_neighbours(scene: Scene) -> None:
    perm = spatial_order(scene.x, scene.radius, scene.box)
    assert perm.dtype == np.int64
    np.testing.assert_array_equal(np.sort(perm), np.arange(len(scene.x)))
    np.testing.assert_array_equal(perm, spatial_order(scene.x, scene.radius, scene.box))
    original = build_neighbours(scene.x, scene.radius, scene.box)
    reordered = build_neighbours(scene.x[perm], scene.radius, scene.box)
    i, j = reordered.to_pairs()
    assert {(int(perm[a]), int(perm[b])) for a, b in zip(i, j, strict=True)} == pair_set(original)


def test_spatial_order_groups_cells_and_keeps_ties_in_index_order() -> None:
    rng = np.random.default_rng(2)
    sites = rng.permutation(np.array([[a, b] for a in range(4) for b in range(4)], dtype=float))
    x = np.repeat(sites, 3, axis=0) + 0.5  # three copies at each of the centres of 4 x 4 unit cells
    perm = spatial_order(x, 0.9, box_of([0.0, 0.0], [4.0, 4.0], (True, True)))
    groups = perm.reshape(16, 3)
    assert all(np.all(np.diff(g) == 1) for g in groups)  # each site contiguous, ascending
    first_sites = x[groups[:4, 0]]  # a Z curve visits the lower-left 2 x 2 block first
    assert np.all(first_sites < 2.0)


# -- the skin search ---------------------------------------------------------------


Trajectory = tuple[Scene, float, list[np.ndarray]]  # a cloud, a skin, displacements per step


@st.composite
def trajectories(draw: st.DrawFn) -> Trajectory:
    """A uniform cloud, a skin and a few steps of small random displacements."""
    scene = draw(scenes(max_n=200, kinds=("uniform", "clustered")))
    dim = scene.x.shape[1]
    skin = draw(st.floats(0.05, 0.5)) * scene.radius
    if scene.box is not None:
        skin = min(skin, 0.5 * float(scene.box.lengths.min()) - scene.radius)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    steps = draw(st.integers(2, 12))
    largest_step = draw(st.floats(0.02, 0.2)) * skin / np.sqrt(dim)  # |step| <= 0.2 skin
    moves = [rng.uniform(-largest_step, largest_step, size=scene.x.shape) for _ in range(steps)]
    return scene, skin, moves


@settings(max_examples=100, deadline=None)
@given(trajectories())
def test_skin_search_holds_the_fresh_pairs_and_rebuilds_rarely(case: Trajectory) -> None:
    scene, skin, moves = case
    box = scene.box
    search = NeighbourSearch(scene.radius, skin=skin, box=box)
    x = scene.x.copy()
    for move in moves:
        x = x + move
        if box is not None:  # the integrator wraps positions into the periodic box
            wrapped = box.lower + np.mod(x - box.lower, box.lengths)
            x = np.where(box.periodic, wrapped, x)
        listed = search.update(x)
        fresh = build_neighbours(x, scene.radius, box)
        assert listed.radius == scene.radius + skin
        assert pair_set(fresh) <= pair_set(listed)
        i, j = listed.to_pairs()
        inside = squared_separations(x, i, j, box) < scene.radius * scene.radius
        assert set(zip(i[inside].tolist(), j[inside].tolist(), strict=True)) == pair_set(fresh)
    assert search.calls == len(moves)
    assert search.builds < search.calls


def test_skin_search_rebuilds_on_a_new_particle_count_force_and_large_moves() -> None:
    rng = np.random.default_rng(3)
    x = rng.random((100, 2))
    search = NeighbourSearch(0.1, skin=0.02)
    first = search.update(x)
    assert search.update(x + 0.006) is first  # moved 0.006 * sqrt(2) < skin / 2
    assert search.builds == 1
    search.update(x + 0.011)
    assert search.builds == 2  # moved more than skin / 2
    search.update(x[:50])
    assert search.builds == 3
    search.update(x[:50], force=True)
    assert (search.builds, search.calls) == (4, 5)


def test_wrapping_into_a_periodic_box_is_not_a_displacement() -> None:
    box = box_of([0.0, 0.0], [1.0, 1.0], (True, True))
    x = np.array([[0.999, 0.5], [0.3, 0.3]])
    search = NeighbourSearch(0.1, skin=0.02, box=box)
    search.update(x)
    moved = np.array([[0.001, 0.5], [0.3, 0.3]])  # crossed the boundary by 0.002
    assert search.max_displacement(moved) == pytest.approx(0.002)
    search.update(moved)
    assert search.builds == 1


# -- errors ------------------------------------------------------------------------


def test_a_periodic_length_below_twice_the_radius_is_refused() -> None:
    box = box_of([0.0, 0.0], [1.0, 0.5], (False, True))
    x = np.array([[0.1, 0.1]])
    with pytest.raises(ConfigError, match="shorter than twice") as info:
        build_neighbours(x, 0.3, box)
    assert info.value.problems[0].path == ("box", "upper", 1)
    with pytest.raises(ConfigError, match="minimum image"):
        brute_force_neighbours(x, 0.3, box)
    build_neighbours(x, 0.25, box)  # exactly twice is unambiguous
    with pytest.raises(ConfigError, match="plus the skin"):
        NeighbourSearch(0.2, skin=0.1, box=box)


@pytest.mark.parametrize(
    ("lower", "upper", "periodic"),
    [([0.0, 0.0], [1.0, 0.0], (True, True)), ([0.0], [1.0, 1.0], (True,)), ([0.0], [np.inf], (False,))],
)
def test_an_invalid_box_is_refused(lower: list[float], upper: list[float], periodic: tuple[bool, ...]) -> None:
    with pytest.raises(ConfigError):
        box_of(lower, upper, periodic)


def test_invalid_inputs_are_refused() -> None:
    x = np.zeros((3, 2))
    with pytest.raises(ConfigError, match="positive"):
        build_neighbours(x, 0.0)
    with pytest.raises(ConfigError, match="one row per particle"):
        build_neighbours(np.zeros(3), 0.1)
    with pytest.raises(ConfigError, match="different dimensions"):
        build_neighbours(x, 0.1, box_of([0.0], [1.0], (True,)))
    with pytest.raises(NumericalError, match="particle 1"):
        build_neighbours(np.array([[0.0, 0.0], [np.nan, 0.0]]), 0.1)
    with pytest.raises(ConfigError, match="skin"):
        NeighbourSearch(0.1, skin=-1.0)


def test_box_equality() -> None:
    a = box_of([0, 0], [1, 2], (True, False))
    assert a == Box(np.array([0.0, 0.0]), (1.0, 2.0), [True, False])  # type: ignore[arg-type]  # array-likes convert
    assert a != box_of([0, 0], [1, 2], (True, True))
    assert hash(a) == hash(box_of([0, 0], [1, 2], (True, False)))
    assert a.dim == 2 and a.lengths.tolist() == [1.0, 2.0]
