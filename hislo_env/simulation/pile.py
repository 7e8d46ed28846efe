"""The settled pile: column heights over the body floor, mirrored into the scene's geoms.

When a lump has come to rest in the body it leaves the simulation as a free body and
joins the body's rigid payload (`hislo_env.simulation.material`); its bulk volume
(mass / loose bulk density, so the voids between lumps are counted) is added to the
columns under its footprint. Later lumps land on those columns, whose contact
parameters are the pile's (softer, rougher): the pile cushions later passes.
"""

from __future__ import annotations

import numpy as np

from hislo_env.model.scene import LoadingScene
from hislo_env.model.truck_mjcf import SURFACE_CONTYPE
from hislo_env.simulation import _kernels

# Clearance between a new or moving lump and the material under it: a sphere must not
# start touching (or inside) a surface, or the solver would push it out violently.
LUMP_GAP_M = 0.02

# Columns thinner than this are switched off, so a lump on the bare floor touches only
# the floor plate (two coplanar surfaces would double its contact stiffness).
ACTIVE_HEIGHT_M = 0.05


def _disc_stencil() -> np.ndarray:
    """16 points spread over the unit disc (centre, a ring of 6, a ring of 9)."""
    rings = [(0.5, 6), (0.9, 9)]
    pts = [(0.0, 0.0)] + [
        (r * np.cos(a), r * np.sin(a)) for r, n in rings for a in np.linspace(0, 2 * np.pi, n, endpoint=False)
    ]
    return np.array(pts)


# Points of the footprint disc over which a lump's volume is spread.
_STENCIL = _disc_stencil()


class Pile:
    """Heights (m above the floor) of the pile columns of one scene."""

    def __init__(self, scene: LoadingScene):
        self.scene = scene
        self.max_slope = float(np.tan(np.radians(scene.material.angle_of_repose_deg)))
        self.grid = scene.pile_grid
        self.heights_m = np.zeros(self.grid.shape)
        self.pending_m3 = np.zeros(self.grid.shape)  # volume waiting for room above its column
        m = scene.model
        self._x0, self._y0 = float(self.grid.x_edges_m[0]), float(self.grid.y_edges_m[0])
        self._dx = float(self.grid.x_edges_m[1] - self.grid.x_edges_m[0])
        self._dy = float(self.grid.y_edges_m[1] - self.grid.y_edges_m[0])
        self._geoms = scene.pile_geom.reshape(self.grid.shape)
        self._half_z = m.geom_size[self._geoms, 2].copy()
        self._base_z = m.geom_pos[self._geoms, 2] - self._half_z  # floor level in the body frame

    def reset(self) -> None:
        self.heights_m[:] = 0.0
        self.pending_m3[:] = 0.0
        self._write(np.ones(self.grid.shape, dtype=bool))

    def fill(self, heights_m: np.ndarray) -> None:
        """Start from a settled heap of these column heights (material already in the truck)."""
        self.heights_m[:] = heights_m
        self.pending_m3[:] = 0.0
        self._write(np.ones(self.grid.shape, dtype=bool))

    def cone(self, volume_m3: float, centre_x_m: float) -> np.ndarray:
        """Column heights of a heap of ``volume_m3`` at rest: a cone at the angle of repose
        centred at (``centre_x_m``, 0) on the floor, cut by the walls (the columns hold
        exactly the volume)."""
        cx, cy = self.grid.centers()
        rho = np.hypot(cx[:, None] - centre_x_m, cy[None, :])
        area = self.grid.cell_area_m2

        def heights(apex: float) -> np.ndarray:
            return np.clip(apex - self.max_slope * rho, 0.0, self.grid.max_height_m)

        lo, hi = 0.0, self.grid.max_height_m + self.max_slope * float(rho.max())
        if heights(hi).sum() * area < volume_m3:
            raise ValueError(f"a heap of {volume_m3:.4g} m^3 does not fit in the body")
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if heights(mid).sum() * area < volume_m3 else (lo, mid)
        h = heights(hi)
        return h * (volume_m3 / (h.sum() * area)) if volume_m3 > 0 else h

    def cell_of(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Column indices of truck-frame points, and whether each point is over the floor."""
        ix = np.floor((np.asarray(x_m) - self._x0) / self._dx).astype(int)
        iy = np.floor((np.asarray(y_m) - self._y0) / self._dy).astype(int)
        nx, ny = self.grid.shape
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        return np.minimum(np.maximum(ix, 0), nx - 1), np.minimum(np.maximum(iy, 0), ny - 1), inside

    def _column_x(self, x_m: float) -> int:
        """Index of the column row over truck-frame x (clamped to the floor)."""
        return min(max(int((x_m - self._x0) // self._dx), 0), self.grid.shape[0] - 1)

    def _column_y(self, y_m: float) -> int:
        return min(max(int((y_m - self._y0) // self._dy), 0), self.grid.shape[1] - 1)

    def _cell_range(self, x_m: float, y_m: float, half_x_m: float, half_y_m: float) -> tuple[slice, slice]:
        """Columns under an axis-aligned rectangle (clamped to the floor)."""
        return (
            slice(self._column_x(x_m - half_x_m), self._column_x(x_m + half_x_m) + 1),
            slice(self._column_y(y_m - half_y_m), self._column_y(y_m + half_y_m) + 1),
        )

    def add(self, x_m: float, y_m: float, radius_m: float, bulk_volume_m3: float) -> float:
        """Queue ``bulk_volume_m3`` for the columns under a disc of ``radius_m`` at
        (x, y) in the truck frame. Returns the volume that found no column (outside the
        floor). The columns grow in `grow`."""
        px = x_m + radius_m * _STENCIL[:, 0]
        py = y_m + radius_m * _STENCIL[:, 1]
        ix, iy, inside = self.cell_of(px, py)
        if not np.any(inside):
            return bulk_volume_m3
        np.add.at(self.pending_m3, (ix[inside], iy[inside]), bulk_volume_m3 / len(_STENCIL))
        return bulk_volume_m3 * float(np.mean(~inside))

    def grow(self, lump_local_m: np.ndarray, lump_radius_m: np.ndarray) -> None:
        """Raise the columns by their queued volume, slumped to the angle of repose, but
        never into a lump that is still moving: a column stops just under any active lump
        above it (the rest of its volume waits for the next call). A column rising
        through a free body would eject it."""
        if not np.any(self.pending_m3 > 0):
            return
        ceiling = self._ceiling(lump_local_m, lump_radius_m)
        area = self.grid.cell_area_m2
        target = self._slumped(self.heights_m + self.pending_m3 / area)
        # Columns may sink freely (the heap spreads) but rise only up to the ceiling;
        # what the ceiling holds back stays queued in its cell.
        new = np.where(
            target < self.heights_m, target, np.minimum(target, np.maximum(ceiling, self.heights_m))
        )
        changed = new != self.heights_m
        self.pending_m3 = np.maximum(target - new, 0.0) * area
        if np.any(changed):
            self.heights_m = new
            self._write(changed)

    def _ceiling(self, lump_local_m: np.ndarray, lump_radius_m: np.ndarray) -> np.ndarray:
        """How high each column may rise (m above the floor): the body's height, and under
        each lump (truck-frame centres, radii) the height just below it. Compiled
        (`_kernels.ceiling` over the columns `_kernels.column_indices` finds under each
        lump's square, the same floats) when numba is there; else `_ceiling_numpy`."""
        if _kernels.ceiling is None:
            return self._ceiling_numpy(lump_local_m, lump_radius_m)
        local = np.ascontiguousarray(lump_local_m, dtype=float).reshape(-1, 3)
        radii = np.ascontiguousarray(lump_radius_m, dtype=float).ravel()
        x, y = local[:, 0], local[:, 1]
        nx, ny = self.grid.shape
        columns = [
            _kernels.column_indices(np.ascontiguousarray(edge), origin, spacing, n)
            for edge, origin, spacing, n in (
                (x - radii, self._x0, self._dx, nx),
                (x + radii, self._x0, self._dx, nx),
                (y - radii, self._y0, self._dy, ny),
                (y + radii, self._y0, self._dy, ny),
            )
        ]
        return _kernels.ceiling(
            np.full(self.grid.shape, self.grid.max_height_m),
            np.ascontiguousarray(local[:, 2]),
            radii,
            *columns,
            self.grid.floor_z_m,
            LUMP_GAP_M,
        )

    def _ceiling_numpy(self, lump_local_m: np.ndarray, lump_radius_m: np.ndarray) -> np.ndarray:
        """`_ceiling` in numpy (the reference of the compiled form)."""
        ceiling = np.full(self.grid.shape, self.grid.max_height_m)
        for (x, y, z), r in zip(lump_local_m.tolist(), lump_radius_m.tolist(), strict=True):
            sl = self._cell_range(x, y, r, r)
            ceiling[sl] = np.minimum(ceiling[sl], max(z - r - self.grid.floor_z_m - LUMP_GAP_M, 0.0))
        return ceiling

    def _slumped(self, h: np.ndarray, iterations: int = 200) -> np.ndarray:
        """Let a heap steeper than the angle of repose slide down: wherever two
        neighbouring columns differ by more than the slope allows, material moves from
        the higher to the lower until it does not (volume conserved; the walls of the
        body hold the heap at the edges). Compiled (`_kernels.slump`, the same floats)
        when numba is there; else `_slumped_numpy`."""
        if _kernels.slump is None:
            return self._slumped_numpy(h, iterations)
        return _kernels.slump(
            np.array(h, dtype=float), self.max_slope * self._dx, self.max_slope * self._dy, iterations
        )

    def _slumped_numpy(self, h: np.ndarray, iterations: int = 200) -> np.ndarray:
        """`_slumped` in numpy (the reference of the compiled form)."""
        h = h.copy()
        # The neighbour pairs along each axis as views of h (updated in place), each with
        # the largest height difference the slope allows between them.
        pairs = [
            (lo, hi, self.max_slope * spacing)
            for lo, hi, spacing in (
                (h[:-1, :], h[1:, :], self._dx),
                (h[:, :-1], h[:, 1:], self._dy),
            )
            if lo.size
        ]
        for _ in range(iterations):
            moved = False
            for lo, hi, limit in pairs:
                diff = hi - lo
                excess = np.abs(diff) - limit
                if excess.max() > 1e-9:
                    moved = True
                    # Move a quarter of the excess each pass: stable with up to four neighbours.
                    flow = np.copysign(0.25 * np.maximum(excess, 0.0, out=excess), diff)
                    lo += flow
                    hi -= flow
            if not moved:
                break
        return h

    def height_under(self, x_m: float, y_m: float, half_x_m: float, half_y_m: float) -> float:
        """Highest column under an axis-aligned rectangle (m above the floor)."""
        return float(self.heights_m[self._cell_range(x_m, y_m, half_x_m, half_y_m)].max())

    def heights_at(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """Height of the column under each truck-frame point (m above the floor):
        `height_under` of zero-size rectangles, for many points at once."""
        # (contiguous: one compiled form of the kernel for columns of arrays and arrays alike)
        x_m, y_m = (
            np.ascontiguousarray(x_m, dtype=float).ravel(),
            np.ascontiguousarray(y_m, dtype=float).ravel(),
        )
        if _kernels.column_indices is None:
            ix = [self._column_x(x) for x in x_m.tolist()]
            iy = [self._column_y(y) for y in y_m.tolist()]
        else:  # the same indices in one compiled call each
            nx, ny = self.grid.shape
            ix = _kernels.column_indices(x_m, self._x0, self._dx, nx)
            iy = _kernels.column_indices(y_m, self._y0, self._dy, ny)
        return self.heights_m[ix, iy]

    def _write(self, changed: np.ndarray) -> None:
        m = self.scene.model
        geoms = self._geoms[changed]
        h = np.maximum(self.heights_m[changed], 1e-3)
        size = m.geom_size[geoms].copy()
        pos = m.geom_pos[geoms].copy()
        size[:, 2] = h / 2
        pos[:, 2] = self._base_z[changed] + h / 2
        on = self.heights_m[changed] >= ACTIVE_HEIGHT_M
        contype = np.where(on, SURFACE_CONTYPE, 0)
        # (the collision bits first: set_boxes then refits the tree once, around the
        # columns that can now collide)
        self.scene.runtime.set_collision(geoms, contype, m.geom_conaffinity[geoms], refit=False)
        self.scene.runtime.set_boxes(geoms, size, pos)
        m.geom_rgba[geoms, 3] = np.where(on, 1.0, 0.0)
