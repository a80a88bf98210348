"""Path following: pure pursuit over a planned path, plus footprint geometry (m, rad, s)."""

from __future__ import annotations

import functools
import math

import numpy as np

from terraprobe.terrain.grid import GridGeometry
from terraprobe.types import Pose2D


def wrap_angle(angle: float) -> float:
    """Angle wrapped to (-pi, pi] (rad)."""
    return math.atan2(math.sin(angle), math.cos(angle))


#: 1/s: a turn on the spot commands this many rad/s per rad of bearing still to turn.
TURN_GAIN = 1.5


def turn_rate(bearing: float, max_yaw_rate: float) -> float:
    """Yaw rate (rad/s) that turns the base on the spot through ``bearing`` (rad): proportional,
    at most ``max_yaw_rate`` (rad/s, the rig's limit) either way."""
    return float(min(max_yaw_rate, max(-max_yaw_rate, TURN_GAIN * bearing)))


def nearest_index(path: np.ndarray, xy: np.ndarray) -> int:
    """Index of the path point nearest to ``xy``."""
    d = path - xy
    return int(np.argmin(np.einsum("ij,ij->i", d, d)))


def pursuit_command(
    pose: Pose2D,
    path: np.ndarray,
    max_speed: float,
    lookahead: float = 0.5,
    max_yaw_rate: float = 0.8,
    turn_in_place: float = 0.6,
) -> tuple[float, float]:
    """(forward speed m/s, yaw rate rad/s) steering ``pose`` along ``path`` (N, 2).

    Pure pursuit: aim at the first path point at least ``lookahead`` m away beyond the nearest
    point. When the heading error exceeds ``turn_in_place`` rad the robot turns on the spot, so it
    never walks into ground its camera has not looked at.
    """
    if len(path) == 0:
        return 0.0, 0.0
    x, y = pose.x, pose.y
    d = path - (x, y)
    d2 = np.einsum("ij,ij->i", d, d)
    start = int(np.argmin(d2))
    beyond = np.flatnonzero(d2[start:] >= lookahead * lookahead)
    tx, ty = path[start + beyond[0]] if len(beyond) else path[-1]
    dx, dy = float(tx) - x, float(ty) - y
    if math.hypot(dx, dy) < 1e-6:
        return 0.0, 0.0
    alpha = wrap_angle(math.atan2(dy, dx) - pose.yaw)
    if abs(alpha) > 2.6:
        alpha = abs(alpha)  # target nearly behind: always turn left, so noise cannot flip the turn
    yaw_rate = min(max(2.0 * alpha, -max_yaw_rate), max_yaw_rate)
    if abs(alpha) > turn_in_place:
        return 0.0, yaw_rate
    remaining = math.sqrt(float(d2[-1]))
    speed = max_speed * math.cos(alpha) * min(1.0, remaining / max(lookahead, 1e-6) + 0.3)
    return min(max(speed, 0.0), max_speed), yaw_rate


@functools.lru_cache(maxsize=64)
def disk_offsets(radius: float, resolution: float) -> np.ndarray:
    """(K, 2) integer cell offsets of a disk of ``radius`` m on a grid of ``resolution`` m
    (cached and read-only: footprint checks ask for the same disk every tick)."""
    n = int(math.ceil(radius / resolution))
    di, dj = np.mgrid[-n : n + 1, -n : n + 1]
    keep = (di * resolution) ** 2 + (dj * resolution) ** 2 <= radius * radius
    offsets = np.stack([di[keep], dj[keep]], axis=1)
    offsets.flags.writeable = False
    return offsets


#: Headings a body box is tabulated at (per full turn): 2 pi / 128 rad, 2.5 cm at a corner 0.5 m out.
BOX_HEADINGS = 128


@functools.lru_cache(maxsize=512)
def _box_offsets(length: float, width: float, offset: float, heading_bin: int, resolution: float) -> np.ndarray:
    yaw = 2.0 * math.pi * heading_bin / BOX_HEADINGS
    half_l, half_w = length / 2.0 + resolution / 2.0, width / 2.0 + resolution / 2.0
    n = int(math.ceil((math.hypot(abs(offset) + length / 2.0, width / 2.0) + resolution) / resolution))
    di, dj = np.mgrid[-n : n + 1, -n : n + 1]
    x, y = di * resolution, dj * resolution
    along = x * math.cos(yaw) + y * math.sin(yaw) - offset
    across = -x * math.sin(yaw) + y * math.cos(yaw)
    keep = (np.abs(along) <= half_l) & (np.abs(across) <= half_w)
    offsets = np.stack([di[keep], dj[keep]], axis=1)
    offsets.flags.writeable = False
    return offsets


def box_offsets(length: float, width: float, offset: float, yaw: float, resolution: float) -> np.ndarray:
    """(K, 2) integer cell offsets (from the base's cell) of a ``length`` x ``width`` m box whose
    centre lies ``offset`` m ahead of the base along heading ``yaw`` (rad): the body seen from
    above. A cell is in when the box grown by half a cell holds its centre, so a box edge that
    crosses a cell takes it in. Headings are rounded to :data:`BOX_HEADINGS` per turn (cached and
    read-only: every step test asks for a handful of them)."""
    heading_bin = int(round(wrap_angle(yaw) / (2.0 * math.pi) * BOX_HEADINGS)) % BOX_HEADINGS
    return _box_offsets(float(length), float(width), float(offset), heading_bin, float(resolution))


def footprint_cells(geometry: GridGeometry, xy: np.ndarray, radius: float) -> np.ndarray:
    """(K, 2) cells of a disk footprint of ``radius`` m centred at ``xy`` (m), clipped to the map."""
    centre = geometry.world_to_cell(np.atleast_2d(xy))[0]
    cells = centre + disk_offsets(radius, geometry.resolution)
    return cells[geometry.inside(cells)]


def points_ahead(path: np.ndarray, xy: np.ndarray, distance: float, spacing: float) -> np.ndarray:
    """Points along ``path`` from its point nearest ``xy`` up to ``distance`` m ahead, every
    ``spacing`` m (the ground the robot is about to step on)."""
    if len(path) == 0:
        return np.zeros((0, 2))
    rest = path[nearest_index(path, xy):]
    if len(rest) < 2:
        return rest.copy()
    # only the stretch within ``distance``: a path is long, the look ahead short
    take = 16
    while True:
        part = rest[:take]
        d = np.diff(part, axis=0)
        s = np.concatenate([[0.0], np.cumsum(np.sqrt(np.einsum("ij,ij->i", d, d)))])
        if s[-1] >= distance or take >= len(rest):
            break
        take *= 4
    stops = np.arange(0.0, min(distance, s[-1]) + 1e-9, spacing)
    return np.stack([np.interp(stops, s, part[:, 0]), np.interp(stops, s, part[:, 1])], axis=1)


class ProgressChecker:
    """Nav2's simple progress checker: the robot must move ``radius`` m from where it last
    made progress within ``allowance`` s of mission time, or it has stalled.

    Time while ``busy`` (probing with the arm out, standing for lost perception) does not
    count: standing still then is the plan, not a stall.
    """

    def __init__(self, radius: float = 0.5, allowance: float = 15.0) -> None:
        self.radius = radius  # m
        self.allowance = allowance  # s
        self.reset()

    def reset(self) -> None:
        """Forget the anchor: the next :meth:`check` starts measuring afresh from where it is."""
        self._anchor: np.ndarray | None = None
        self._elapsed = 0.0  # s counted since the anchor
        self._last_t: float | None = None

    def check(self, xy: np.ndarray, t: float, busy: bool = False) -> bool:
        """Whether the robot at ``xy`` (m) at mission time ``t`` (s) is still making progress."""
        xy = np.asarray(xy, dtype=np.float64).reshape(2)
        if self._anchor is None or float(np.linalg.norm(xy - self._anchor)) >= self.radius:
            self._anchor, self._elapsed, self._last_t = xy.copy(), 0.0, t
            return True
        if not busy and self._last_t is not None:
            self._elapsed += max(t - self._last_t, 0.0)
        self._last_t = t
        return self._elapsed < self.allowance

    @property
    def stalled_for(self) -> float:
        """Seconds counted since the robot last made progress."""
        return self._elapsed


def trail_back(trail: np.ndarray, distance: float) -> np.ndarray:
    """The last ``distance`` m of ``trail`` (N, 2; oldest first), newest first: the way back
    along ground the robot has walked. Shorter when the trail is; empty with fewer than 2 points."""
    pts = np.asarray(trail, dtype=np.float64).reshape(-1, 2)[::-1]
    if len(pts) < 2:
        return np.empty((0, 2))
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    end = int(np.searchsorted(lengths, distance)) + 1
    return pts[:end]
