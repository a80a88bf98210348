"""The ``nearest`` probe planner (paper 5.3).

1. Down-sample the region's cells on a grid of ``spacing`` m anchored at the map origin (PCL-style
   voxel down-sampling); each occupied voxel keeps the region cell nearest its centroid, so every
   candidate lies inside the region even when the region is concave.
2. A candidate point is probe-able from a *stand*: a base position whose footprint (a disk of
   ``footprint_radius`` m: by default the rig's footprint radius plus ``stand_clearance``) covers
   no lethal, unknown or questionable cell, no cell of the region itself and nothing outside the
   map, with the point at a horizontal distance inside the arm's ``reach`` band. Stands are sampled on the ray from the point toward the robot and on rays
   turned from it by ``stand_angles_deg`` (all round by default, so a blocked near side leaves the
   far sides), at ``stand_samples`` distances across the band less ``stand_margin`` at each end,
   each moved to the centre of its map cell (where a path to it ends), plus the robot's own
   position when the point already lies in reach of it.
3. The paper chooses the point nearest to the robot: ``metric: euclidean`` (default) ranks points
   by straight-line distance from the robot to the point and stands the robot at the valid stand
   nearest to it. ``metric: path`` ranks every (point, stand) pair by the planner cost of reaching
   the stand from the robot over the costmap (one Dijkstra from the robot), so a point behind a
   wall is not "near".

``ProbeTarget.distance`` is always the straight-line distance (m) from the robot to the stand.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage

from terraprobe.errors import NoProbePointError
from terraprobe.plugins.planners import grid_graph as gg
from terraprobe.plugins_api import PluginContext, ProbePlanner, ProbeTarget, as_params
from terraprobe.terrain.costmap import Costmap


class NearestParams(BaseModel):
    """``with:`` parameters of the ``nearest`` probe planner."""

    model_config = ConfigDict(extra="forbid")

    spacing: float = Field(default=0.2, gt=0, le=5.0)
    """Down-sampling grid spacing (m)."""
    footprint_radius: float | None = Field(default=None, ge=0, le=3.0)
    """Radius of the disk a stand must keep clear (m); None: the rig's footprint radius plus
    ``stand_clearance``."""
    stand_clearance: float = Field(default=0.05, ge=0, le=1.0)
    """Kept clear beyond the rig's footprint radius (m): the robot stops a few cm from its stand."""
    stand_samples: int = Field(default=5, ge=1, le=50)
    """Stand positions tried per ray, evenly across the reach band less ``stand_margin``."""
    stand_margin: float = Field(default=0.03, ge=0, le=0.5)
    """Kept clear of each end of the reach band (m): a stand is a map cell centre (where a path
    to it ends) at least this far inside the band, so the robot, which stops within a few cm of
    where it was sent, stops in reach."""
    stand_angles_deg: list[float] = Field(
        default_factory=lambda: [0.0, -30.0, 30.0, -60.0, 60.0, -90.0, 90.0, -120.0, 120.0, -150.0, 150.0, 180.0],
        min_length=1,
        max_length=72,
    )
    """Directions of the stand rays (deg), relative to the ray from the point toward the robot
    (0 first: the cheap, natural choice; the others find a stand when that side is blocked)."""
    inset: float = Field(default=0.0, ge=0, le=2.0)
    """Probe at least this far inside the cells given (m; sets too thin for it are probed
    anywhere). 0 by default: the ``select-probe-point`` behaviour already passes only the cells
    worth pressing, ``probing.inset`` (0.15 m) deep inside the region, or ``probing.confirm_depth``
    deep for a follow-up press; an inset here would stack on that."""
    metric: Literal["euclidean", "path"] = "euclidean"
    """``euclidean``: the point nearest the robot (paper); ``path``: the stand cheapest to reach."""


def downsample(points: np.ndarray, spacing: float, origin: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Voxel-grid down-sampling of (N, 2) points (m): one point per occupied ``spacing`` cell,
    the input point nearest that cell's centroid. Output order follows the cells' keys."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) == 0:
        return pts.reshape(0, 2)
    keys = np.floor((pts - np.asarray(origin, dtype=np.float64)) / spacing).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    m = len(counts)
    cx = np.bincount(inverse, weights=pts[:, 0], minlength=m) / counts
    cy = np.bincount(inverse, weights=pts[:, 1], minlength=m) / counts
    d2 = (pts[:, 0] - cx[inverse]) ** 2 + (pts[:, 1] - cy[inverse]) ** 2
    order = np.lexsort((d2, inverse))  # by group, then by distance to the centroid
    first = np.ones(len(order), dtype=bool)
    first[1:] = inverse[order][1:] != inverse[order][:-1]
    return pts[order[first]]


def inset_cells(cells: np.ndarray, inset: float, resolution: float) -> np.ndarray:
    """The (N, 2) cell centres (m) at least ``inset`` m inside the region they form; all of them
    when none is that deep."""
    if inset <= 0 or len(cells) == 0:
        return cells
    ij = np.round((cells - cells.min(axis=0)) / resolution).astype(np.int64)
    pad = int(math.ceil(inset / resolution)) + 1
    mask = np.zeros(tuple(ij.max(axis=0) + 2 * pad + 1), dtype=bool)
    mask[ij[:, 0] + pad, ij[:, 1] + pad] = True
    depth = ndimage.distance_transform_edt(mask) * resolution  # m to the nearest outside cell
    deep = depth[ij[:, 0] + pad, ij[:, 1] + pad] > inset
    return cells[deep] if deep.any() else cells


def standable_mask(
    costmap: Costmap, box: tuple[int, int, int, int], radius: float, region_cells: np.ndarray | None = None
) -> np.ndarray:
    """Whether a robot of footprint ``radius`` (m) may stand at each cell of the index box
    ``(i0, i1, j0, j1)`` (may reach outside the map; cells there are never standable).

    The disk of ``radius`` about the cell must hold no unknown or questionable cell, no cell of
    ``region_cells`` and no cell off the map. Lethal cells are tested once: ``costmap.lethal``
    is already grown by ``costmap.inflation`` m, so a centre outside it lies that far from
    untraversable ground, and the disk needs only the ``radius - inflation`` m still missing
    (none on the costmaps the planner plans on, grown by the footprint plus a margin). Growing
    the grown cells again kept a stand 0.75 m from lethal ground instead of 0.4 m: beside an
    intermediate reading (lethal until confirmed) no stand was left from which a press 0.25 m
    deep could confirm it."""
    geo = costmap.geometry
    nx, ny = geo.shape
    i0, i1, j0, j1 = box
    bad = np.ones((i1 - i0, j1 - j0), dtype=bool)  # outside the map: bad
    lethal = np.zeros_like(bad)
    a0, a1, b0, b1 = max(0, i0), min(nx, i1), max(0, j0), min(ny, j1)
    if a0 < a1 and b0 < b1:
        sl = (slice(a0, a1), slice(b0, b1))
        inside = np.zeros((a1 - a0, b1 - b0), dtype=bool)
        for mask in (costmap.unknown, costmap.questionable):
            if mask is not None:
                inside |= np.asarray(mask, dtype=bool)[sl]
        bad[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = inside
        here = ~np.isfinite(np.asarray(costmap.cost)[sl])
        if costmap.lethal is not None:
            here |= np.asarray(costmap.lethal, dtype=bool)[sl]
        lethal[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = here
    if region_cells is not None and len(region_cells):
        ij = geo.world_to_cell(region_cells) - np.array([i0, j0])
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < bad.shape[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < bad.shape[1])
        bad[ij[ok, 0], ij[ok, 1]] = True
    standable = ~lethal & ~bad
    if bad.any():
        # distance (m) from each cell centre to the nearest bad cell centre; the disk must hold none
        clearance = ndimage.distance_transform_edt(~bad) * geo.resolution
        standable &= clearance > radius + 1e-9  # a bad cell centre on the disk's rim counts as inside
    rest = radius - float(getattr(costmap, "inflation", 0.0))
    if rest > 0 and lethal.any():
        standable &= ndimage.distance_transform_edt(~lethal) * geo.resolution > rest + 1e-9
    return standable


class NearestProbePlanner(ProbePlanner):
    """Paper 5.3: the down-sampled region point nearest to the robot that the arm can reach."""

    Params: ClassVar[type[BaseModel]] = NearestParams

    def __init__(self, params: NearestParams | dict | None = None, context: PluginContext | None = None):
        self.params = as_params(NearestParams, params)
        rig = context.rig if context is not None else None
        if self.params.footprint_radius is not None:
            self.radius = float(self.params.footprint_radius)
        elif rig is not None:
            self.radius = float(rig.footprint.radius) + self.params.stand_clearance
        else:
            raise ValueError("nearest: no rig to take the footprint from: pass footprint_radius (m)")

    def plan(self, region_cells, robot, reach, costmap: Costmap) -> ProbeTarget:
        p = self.params
        cells = np.asarray(region_cells, dtype=np.float64).reshape(-1, 2)
        cells = cells[np.all(np.isfinite(cells), axis=1)]
        if len(cells) == 0:
            raise NoProbePointError("nearest: the region has no cells to probe")
        rmin, rmax = (float(v) for v in reach)
        if not (0.0 <= rmin <= rmax and math.isfinite(rmax)):
            raise ValueError(f"nearest: reach must be [min, max] with 0 <= min <= max (m); found {list(reach)}")
        robot_xy = np.asarray(robot, dtype=np.float64).reshape(-1)[:2]
        geo = costmap.geometry
        res = geo.resolution

        candidates = downsample(inset_cells(cells, p.inset, geo.resolution), p.spacing, geo.origin)
        lo_r, hi_r = rmin + p.stand_margin, rmax - p.stand_margin
        if lo_r > hi_r:  # a band narrower than the margins: its middle
            lo_r = hi_r = 0.5 * (rmin + rmax)
        stands, owner = self._stands(candidates, robot_xy, lo_r, hi_r, geo)

        # standability on a box around the candidates, grown by reach + footprint
        grow = rmax + self.radius + 2 * res
        lo = geo.world_to_cell((candidates.min(axis=0) - grow)[None, :])[0]
        hi = geo.world_to_cell((candidates.max(axis=0) + grow)[None, :])[0] + 1
        box = (int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1]))
        ok_mask = standable_mask(costmap, box, self.radius, cells)
        sij = geo.world_to_cell(stands) - np.array([box[0], box[2]])
        in_box = (sij[:, 0] >= 0) & (sij[:, 0] < ok_mask.shape[0]) & (sij[:, 1] >= 0) & (sij[:, 1] < ok_mask.shape[1])
        valid = np.zeros(len(stands), dtype=bool)
        valid[in_box] = ok_mask[sij[in_box, 0], sij[in_box, 1]]
        # the stand's own distance to the point must be in the band, the margins kept
        sep = np.linalg.norm(stands - candidates[owner], axis=1)
        valid &= (sep >= lo_r - 1e-9) & (sep <= hi_r + 1e-9)
        if not valid.any():
            raise NoProbePointError(
                f"nearest: none of the region's {len(candidates)} probe candidates (spacing {p.spacing} m) "
                f"can be reached from a standable pose (reach {rmin}-{rmax} m, footprint radius "
                f"{self.radius:g} m clear of lethal, unknown and questionable cells)"
            )
        stand_dist = np.linalg.norm(stands - robot_xy, axis=1)
        if p.metric == "path":
            score = self._path_scores(costmap, robot_xy, stands)
            valid &= np.isfinite(score)
            if not valid.any():
                raise NoProbePointError(
                    "nearest: no standable pose in reach of the region can be reached from the robot "
                    f"{tuple(np.round(robot_xy, 3))} without crossing a lethal cell"
                )
            idx = np.flatnonzero(valid)
            best = idx[np.lexsort((stand_dist[idx], score[idx]))[0]]
        else:
            point_dist = np.linalg.norm(candidates - robot_xy, axis=1)[owner]
            idx = np.flatnonzero(valid)
            best = idx[np.lexsort((stand_dist[idx], point_dist[idx]))[0]]
        point = candidates[owner[best]]
        stand = stands[best]
        return ProbeTarget(
            point=(float(point[0]), float(point[1])),
            stand=(float(stand[0]), float(stand[1])),
            distance=float(stand_dist[best]),
        )

    def _stands(self, candidates: np.ndarray, robot: np.ndarray, rmin: float, rmax: float,
                geo) -> tuple[np.ndarray, np.ndarray]:
        """Candidate stand positions (K, 2) and the index of the point each one serves: the
        sampled ones at the centres of their map cells, and the robot's own position."""
        p = self.params
        m = len(candidates)
        to_robot = robot - candidates
        dist = np.linalg.norm(to_robot, axis=1)
        safe = dist > 1e-9
        u = np.zeros_like(to_robot)
        u[safe] = to_robot[safe] / dist[safe, None]
        u[~safe] = (1.0, 0.0)
        dists = np.linspace(rmin, rmax, p.stand_samples) if p.stand_samples > 1 else np.array([rmax])
        ang = np.deg2rad(np.asarray(p.stand_angles_deg, dtype=np.float64))
        ca, sa = np.cos(ang), np.sin(ang)
        # rotated unit rays: (m, A, 2)
        rays = np.stack([u[:, None, 0] * ca - u[:, None, 1] * sa, u[:, None, 0] * sa + u[:, None, 1] * ca], axis=-1)
        stands = candidates[:, None, None, :] + rays[:, :, None, :] * dists[None, None, :, None]
        owner = np.broadcast_to(np.arange(m)[:, None, None], stands.shape[:3]).reshape(-1)
        stands = geo.cell_to_world(geo.world_to_cell(stands.reshape(-1, 2)))
        # the robot's own position, for points it can already reach
        here = np.flatnonzero((dist >= rmin) & (dist <= rmax))
        if len(here):
            stands = np.concatenate([np.repeat(robot[None, :], len(here), axis=0), stands])
            owner = np.concatenate([here, owner])
        return stands, owner

    def _path_scores(self, costmap: Costmap, robot: np.ndarray, stands: np.ndarray) -> np.ndarray:
        """Planner cost from the robot to each stand (inf when unreachable)."""
        geo = costmap.geometry
        cost = np.asarray(costmap.cost)
        rij = geo.world_to_cell(robot[None, :])[0]
        out = np.full(len(stands), np.inf)
        if not geo.inside(rij[None, :])[0] or not np.isfinite(cost[rij[0], rij[1]]):
            # the robot's own cell is lethal (e.g. freshly inflated): rank by straight line instead
            return np.linalg.norm(stands - robot, axis=1)
        ny = geo.shape[1]
        w = gg.edge_weights(cost, geo.resolution)
        result = gg.search(w, geo.shape, int(rij[0]) * ny + int(rij[1]))
        sij = geo.world_to_cell(stands)
        ok = geo.inside(sij)
        out[ok] = result.dist[sij[ok, 0] * ny + sij[ok, 1]]
        return out
