"""The frozen rough base: where its grains go, decided before LAMMPS runs.

Two layouts (``base.layout``):

* ``lattice`` (default): a dense rough layer that no grain can fall through. Each layer is a
  square lattice of spacing ``SPACING`` (1.15 d) with seeded random offsets (|dx|, |dy| <=
  ``JITTER_XY``, dz in [-``JITTER_Z``, 0]), successive layers ``LAYER_STEP`` (1 d) apart and
  shifted by half a cell, plus a rim ring of grains spaced ~1.02 d along the circle of radius
  R - d/2 - wall_gap, so that the edge of the base is as closed as its middle. The top layer's
  centres lie at ``thickness - d/2`` (minus the jitter), so the base top is ``thickness``; no
  centre lies below d/2 (no base grain sinks into the floor). A
  candidate closer than ``MIN_GAP`` (1.001 d) to a grain already placed is dropped, so frozen
  grains never overlap. Every position is computed here, the count is known before the run
  and the deck refuses to go on if LAMMPS holds a different number.
* ``random``: ``create_atoms random`` of ``count`` grains in the base zone (the layout of
  granwall <= 0.2); holes between its grains let mobile grains reach the flat floor.

A hole in a layer lets a sphere of diameter d through when some point of the disc that sphere
centres can reach (r <= R - d/2) is at least d, horizontally, from every grain centre of the
layer: ``largest_hole`` measures that on a grid (d/50), ``check_closed`` refuses a layout
whose top layer has one. Lengths in d.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

SPACING = 1.15  # lattice spacing a (d): a - 2 JITTER_XY >= d, and (a + 2 JITTER_XY) sqrt 2 < 2 d: no hole
JITTER_XY = 0.07  # largest horizontal offset (d)
JITTER_Z = 0.2  # largest downward offset (d)
LAYER_STEP = 1.0  # vertical distance between layers (d)
RIM_SPACING = 1.02  # smallest chord between rim grains (d)
MIN_GAP = 1.001  # smallest centre distance between frozen grains (d)
HOLE_GRID = 0.02  # grid step of the hole test (d)
HOLE_LIMIT = 0.9  # holes wider than this (d) get a filler grain
RIM_BAND = 2.5  # fillers are looked for within this distance (d) of the rim


@dataclass(frozen=True)
class BaseLayout:
    """The grains of a lattice base: positions (n x 3, d), the z of each layer's centre plane,
    and the packing fraction they make over pi (R - wall_gap)^2 thickness."""

    positions: np.ndarray
    layers: tuple
    packing_fraction: float
    largest_hole: float

    @property
    def count(self) -> int:
        return len(self.positions)


def layer_heights(thickness: float, diameter: float = 1.0) -> list[float]:
    """Centre planes (d), top first: thickness - d/2, then LAYER_STEP lower while >= d/2."""
    top = thickness - diameter / 2.0
    n = 1 + int(math.floor((top - diameter / 2.0) / (LAYER_STEP * diameter) + 1e-9))
    return [top - k * LAYER_STEP * diameter for k in range(max(n, 1))]


def rim_ring(radius: float, z: float, phase: float, diameter: float = 1.0) -> np.ndarray:
    """Grains on the circle of ``radius`` (d) at height z, chords >= RIM_SPACING d."""
    n = max(3, int(math.floor(math.pi / math.asin(min(1.0, RIM_SPACING * diameter / (2.0 * radius))))))
    angle = 2.0 * math.pi * (np.arange(n) + phase) / n
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(n, z)])


def lattice_layer(reach: float, z: float, shift: float, rng: np.random.Generator,
                  diameter: float = 1.0) -> np.ndarray:
    """Jittered square-lattice grains with r <= ``reach`` (d) after the jitter, at height ~z."""
    a = SPACING * diameter
    k = np.arange(-math.ceil(reach / a) - 1, math.ceil(reach / a) + 2)
    gx, gy = np.meshgrid((k + shift) * a, (k + shift) * a, indexing="ij")
    n = gx.size
    x = gx.ravel() + rng.uniform(-JITTER_XY, JITTER_XY, n) * diameter
    y = gy.ravel() + rng.uniform(-JITTER_XY, JITTER_XY, n) * diameter
    zz = np.maximum(z - rng.uniform(0.0, JITTER_Z, n) * diameter, diameter / 2.0)  # never into the floor
    keep = np.hypot(x, y) <= reach
    return np.column_stack([x[keep], y[keep], zz[keep]])


def _accept(candidates: np.ndarray, placed: list, diameter: float) -> list:
    """Candidates at least MIN_GAP d from every grain placed so far (and from each other).
    Each candidate is measured against the grains in its and the neighbouring cells of a
    MIN_GAP-wide grid only (the distances are the ones a full search computes)."""
    gap = MIN_GAP * diameter
    cells: dict = {}

    def add(p) -> None:
        cells.setdefault(tuple(np.floor(p / gap).astype(int)), []).append(p)

    for p in placed:
        add(p)
    out = []
    for p in candidates:
        i, j, k = np.floor(p / gap).astype(int)
        near = [q for a in (i - 1, i, i + 1) for b in (j - 1, j, j + 1) for c in (k - 1, k, k + 1)
                for q in cells.get((a, b, c), ())]
        if near and np.min(np.linalg.norm(np.asarray(near) - p, axis=1)) < gap:
            continue
        out.append(p)
        add(p)
    return out


def _grid_blocks(reach: float, diameter: float, band: float = math.inf):
    """The grid points (HOLE_GRID d apart) with r <= ``reach`` and r >= ``reach - band``, a block
    of rows at a time (the order of the whole grid; memory bounded at any radius)."""
    g = np.arange(-reach, reach + HOLE_GRID, HOLE_GRID * diameter)
    for rows in np.array_split(g, max(1, len(g) // 200)):
        gx, gy = np.meshgrid(rows, g, indexing="ij")
        r = np.hypot(gx, gy)
        keep = (r <= reach) & (r >= reach - band)
        if keep.any():
            yield np.column_stack([gx[keep], gy[keep]])


def _grid(reach: float, diameter: float, band: float = math.inf) -> np.ndarray:
    blocks = list(_grid_blocks(reach, diameter, band))
    return np.concatenate(blocks) if blocks else np.zeros((0, 2))


def hole_sizes(layer: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Horizontal distance (d) from each point to the nearest grain centre of ``layer``."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    distance, _ = cKDTree(np.asarray(layer)[:, :2]).query(points)
    return distance


def largest_hole(layer: np.ndarray, reach: float, diameter: float = 1.0) -> float:
    """Largest horizontal distance (d) from a point with r <= ``reach`` to the nearest grain
    centre of ``layer``: a sphere of diameter d passes the layer where this is >= d. The grid
    is measured a block of rows at a time (memory bounded at any radius)."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    tree = cKDTree(np.asarray(layer)[:, :2])
    return max(float(tree.query(block)[0].max()) for block in _grid_blocks(reach, diameter))


def fill_holes(layer: list, reach: float, z: float, diameter: float = 1.0) -> list:
    """Add a grain at the centre of the widest hole (> HOLE_LIMIT d) of ``layer`` until none is
    left. The lattice is closed by construction (its widest hole is (a + 2 jitter)/sqrt 2 =
    0.91 d), so only the band within RIM_BAND d of the rim is searched. A filler may come
    closer than MIN_GAP to other frozen grains: base-base pairs are excluded from the neighbour
    list (contact.j2), so they exert no force and the overlap guard never sees them.

    The hole sizes are measured once (a KD-tree) and then lowered by each filler's distance
    alone, so the cost is near linear in the band's grid points and grains."""
    points = _grid(reach, diameter, RIM_BAND * diameter)
    if not len(points):
        return layer
    size = hole_sizes(layer, points)
    for _ in range(len(points)):
        k = int(np.argmax(size))
        if size[k] <= HOLE_LIMIT * diameter:
            break
        x, y = points[k, 0], points[k, 1]
        layer = layer + [np.array([x, y, z])]
        np.minimum(size, np.sqrt((points[:, 0] - x) ** 2 + (points[:, 1] - y) ** 2), out=size)
    return layer


@functools.lru_cache(maxsize=32)
def lattice_base(radius: float, thickness: float, wall_gap: float, seed: int,
                 diameter: float = 1.0) -> BaseLayout:
    """The lattice base of a cylinder of ``radius`` (d): rim ring and jittered lattice per layer."""
    rng = np.random.default_rng(seed)
    ring_r = radius - diameter / 2.0 - wall_gap
    placed: list = []
    heights = layer_heights(thickness, diameter)
    top_layer = None
    for i, z in enumerate(heights):
        ring = rim_ring(ring_r, z, 0.5 * (i % 2), diameter)
        inner = lattice_layer(ring_r - 0.25 * diameter, z, 0.5 * (i % 2), rng, diameter)
        layer = _accept(ring, placed, diameter)
        layer += _accept(inner, placed + layer, diameter)
        layer = fill_holes(layer, ring_r, z, diameter)
        placed += layer
        if i == 0:
            top_layer = np.asarray(layer)
    positions = np.asarray(placed)
    volume = math.pi * (radius - wall_gap) ** 2 * thickness
    fraction = len(positions) * math.pi / 6.0 * diameter**3 / volume
    hole = largest_hole(top_layer, ring_r, diameter)
    return BaseLayout(positions, tuple(heights), fraction, hole)


def check_closed(layout: BaseLayout, diameter: float = 1.0) -> None:
    """Refuse a layout whose top layer lets a grain of diameter d through (see the module doc)."""
    if layout.largest_hole >= diameter:
        raise ValueError(f"the lattice base has a hole of {layout.largest_hole:.3f} d in its top layer: "
                         f"a grain of {diameter} d would fall through it")


def random_count(radius: float, thickness: float, wall_gap: float, packing_fraction: float,
                 diameter: float = 1.0) -> int:
    """Grains of a random base: packing_fraction of pi (R - wall_gap)^2 thickness, at least 1."""
    volume = math.pi * (radius - wall_gap) ** 2 * thickness
    return max(1, int(packing_fraction * volume / (math.pi / 6.0 * diameter**3)))


def base_geometry(scene) -> dict:
    """What the deck needs of a scene's base (d): rim radius of the grain centres, the zone of a
    random base, its grain count, volume pi (R - wall_gap)^2 thickness and one grain's volume,
    and for the lattice every grain position, its layers, packing fraction and widest hole.
    Raises ValueError (check_closed) for a lattice a grain could fall through."""
    b, d, radius = scene.base, scene.particles.diameter, scene.container.radius
    out = {"base_radius": radius - d / 2 - b.wall_gap, "base_lo": d / 2, "base_hi": b.thickness - d / 2,
           "base_volume": math.pi * (radius - b.wall_gap) ** 2 * b.thickness, "grain_volume": math.pi / 6 * d**3}
    if b.layout == "random":
        return out | {"base_count": random_count(radius, b.thickness, b.wall_gap, b.fraction, d)}
    grains = lattice_base(radius, b.thickness, b.wall_gap, scene.seed, d)
    check_closed(grains, d)
    return out | {"base_count": grains.count, "base_positions": grains.positions.tolist(),
                  "base_layers": grains.layers, "base_fraction": grains.packing_fraction,
                  "base_hole": grains.largest_hole, "base_spacing": SPACING * d}
