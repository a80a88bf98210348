"""The simulated RGB-D camera: a RealSense D435-like pinhole, rendered by pybullet's TinyRenderer and a ground ray-caster.

Intrinsics come from the D435 colour field of view, 69 x 42 deg (``HFOV_DEG``, ``VFOV_DEG``):
``fx = W / 2 / tan(HFOV / 2)``, ``fy = H / 2 / tan(VFOV / 2)``, and the principal point where
TinyRenderer puts it, ``(cx, cy) = (W / 2, H / 2 - 1)`` in pixel-index coordinates (:func:`intrinsics`),
so pixel (u, v) (column, row, integer index) sees exactly the ray ``((u - cx) / fx, (v - cy) / fy, 1)``
in the optical frame (z forward, x right, y down). The OpenGL projection matrix is built from
the same numbers.

What the camera sees is rendered by :class:`FrameRenderer`: TinyRenderer rasterises the bodies
and the ground floors are ray-cast (:mod:`terraprobe.sim.ground_caster`), merged by depth.

Depth noise is the terrain mapper's own sensor model (its constants are imported from
:mod:`terraprobe.terrain.projection`, so simulation and mapping agree): the D435 RMS depth error
grows with the square of range, ``sigma_z = z^2 * SUBPIXEL / (FX_848 * BASELINE)`` with subpixel
accuracy 0.08 px, a 447 px focal length at the 848 px depth mode (87 degree field of view) and a
50 mm stereo baseline (about 3.6 mm at 1 m, 14 mm at 2 m). Depth outside ``[MIN_RANGE, MAX_RANGE]`` reads 0 ("no return", as the D435 reports it).
"""

from __future__ import annotations

import math

import numpy as np

from terraprobe.sim.ground_caster import DEFAULT_LIGHT, Floors
from terraprobe.terrain.projection import D435_BASELINE_M, D435_DEPTH_FOCAL_PX, D435_SUBPIXEL_PX
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame

HFOV_DEG = 69.0
VFOV_DEG = 42.0
MIN_RANGE = 0.2  # m
MAX_RANGE = 6.0  # m
SUBPIXEL = D435_SUBPIXEL_PX  # px, D435 subpixel disparity accuracy
FX_848 = D435_DEPTH_FOCAL_PX  # px, D435 depth focal length at 848 x 480
BASELINE = D435_BASELINE_M  # m, D435 stereo baseline
NEAR, FAR = 0.05, 12.0  # m, GL clip planes (outside the valid range)

#: Rotation base <- optical for a camera looking along base +x (columns: optical x, y, z).
BASE_R_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def depth_sigma(z: np.ndarray | float) -> np.ndarray | float:
    """D435 RMS depth noise (m) at depth ``z`` (m)."""
    return np.asarray(z) ** 2 * SUBPIXEL / (FX_848 * BASELINE)


def intrinsics(width: int, height: int) -> CameraIntrinsics:
    """The D435 field of view at ``width`` x ``height`` px, with the principal point where
    TinyRenderer puts it under a centred projection: it samples column ``u`` at NDC
    x = 2 u / W - 1 and row ``v`` (from the top of the returned image) at NDC y = 1 - 2 (v + 1) / H,
    so the optical axis passes through pixel (W / 2, H / 2 - 1), not the image centre (found, and
    checked in tests/sim/test_ground_caster.py, by comparing the rendered depth of a plane with
    the ray-cast one)."""
    fx = width / 2.0 / math.tan(math.radians(HFOV_DEG) / 2.0)
    fy = height / 2.0 / math.tan(math.radians(VFOV_DEG) / 2.0)
    return CameraIntrinsics(fx, fy, width / 2.0, height / 2.0 - 1.0, width, height, MIN_RANGE, MAX_RANGE)


def projection_matrix(k: CameraIntrinsics) -> list[float]:
    """Column-major OpenGL projection for intrinsics ``k`` (see :func:`intrinsics` for where
    TinyRenderer puts the principal point)."""
    n, f = NEAR, FAR
    P = np.array(
        [
            [2 * k.fx / k.width, 0, 0, 0],
            [0, 2 * k.fy / k.height, 0, 0],
            [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
            [0, 0, -1, 0],
        ]
    )
    return P.T.reshape(-1).tolist()


def view_matrix(map_T_optical: np.ndarray) -> list[float]:
    """Column-major OpenGL view matrix for the optical-frame pose (GL camera: y up, -z forward)."""
    gl = map_T_optical.copy()
    gl[:3, 1] *= -1.0
    gl[:3, 2] *= -1.0
    return np.linalg.inv(gl).T.reshape(-1).tolist()


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose map <- optical of a camera at ``eye`` looking at ``target`` (m)."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-6:  # looking straight up or down
        x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


class LinkCuller:
    """Leaves out of a render the links of one body that lie wholly outside the camera's view.

    TinyRenderer rasterises every triangle of every visual, on screen or not, and the triangles
    of links behind the camera cost it most (their projected bounding boxes reach across the
    screen): the AlienGo's ~8000 mesh triangles cost 3-8 ms a frame although the trunk camera
    never sees them while walking. Each link gets a bounding sphere (m) around its URDF frame,
    which holds all of its visual shapes; a link whose sphere lies beyond the near plane or a
    side plane of the view frustum is drawn with alpha 0 (TinyRenderer skips it) for that one
    render, so the picture is unchanged (tests/sim/test_camera.py compares)."""

    def __init__(self, p, cid: int, body: int) -> None:
        self._p, self._cid, self._body = p, cid, body
        shapes: dict[int, list] = {}
        radius: dict[int, float] = {}
        for vs in p.getVisualShapeData(body, physicsClientId=cid):
            link, geom, dims, mesh, pos = vs[1], vs[2], vs[3], vs[4], vs[5]
            r = _shape_radius(p, geom, dims, mesh) + float(np.linalg.norm(pos))
            if link == -1:  # the base pose is its centre of mass, off the URDF frame
                r += float(np.linalg.norm(p.getDynamicsInfo(body, -1, physicsClientId=cid)[3]))
            radius[link] = max(radius.get(link, 0.0), r)
            shapes.setdefault(link, []).append(list(vs[7]))
        self._shapes = shapes
        self._links = [link for link in sorted(radius) if link >= 0]
        self._radius = np.array([radius[link] for link in sorted(radius)])

    def centres(self) -> np.ndarray:
        """World positions (m) of the links' URDF frames, base first: (n, 3)."""
        p, c, b = self._p, self._cid, self._body
        base = p.getBasePositionAndOrientation(b, physicsClientId=c)[0]
        rows = [base] if -1 in self._shapes else []
        if self._links:
            rows += [s[4] for s in p.getLinkStates(b, self._links, computeForwardKinematics=1, physicsClientId=c)]
        return np.asarray(rows, dtype=float)

    def outside(self, k: CameraIntrinsics, map_T_optical: np.ndarray) -> list[int]:
        """The links (-1: the base) whose spheres lie wholly outside the view frustum."""
        R, t = map_T_optical[:3, :3], map_T_optical[:3, 3]
        pc = (self.centres() - t) @ R  # optical frame: x right, y down, z forward
        r = self._radius
        tx, ty = k.width / (2.0 * k.fx), k.height / (2.0 * k.fy)  # tan of the half angles
        cx, cy = 1.0 / math.sqrt(1.0 + tx * tx), 1.0 / math.sqrt(1.0 + ty * ty)
        out = (pc[:, 2] < NEAR - r) | (pc[:, 2] > FAR + r)
        out |= (np.abs(pc[:, 0]) - pc[:, 2] * tx) * cx > r  # signed distance beyond a side plane
        out |= (np.abs(pc[:, 1]) - pc[:, 2] * ty) * cy > r
        links = ([-1] if -1 in self._shapes else []) + self._links
        return [link for link, o in zip(links, out) if o]

    def hide(self, links: list[int]) -> None:
        self._recolour(links, hidden=True)

    def show(self, links: list[int]) -> None:
        self._recolour(links, hidden=False)

    def _recolour(self, links: list[int], hidden: bool) -> None:
        p, c, b = self._p, self._cid, self._body
        for link in links:
            for i, rgba in enumerate(self._shapes[link]):
                colour = [*rgba[:3], 0.0] if hidden else rgba
                p.changeVisualShape(b, link, shapeIndex=i, rgbaColor=colour, physicsClientId=c)


def _shape_radius(p, geom: int, dims, mesh: bytes) -> float:
    """Radius (m) of a sphere about a visual shape's own origin that holds it."""
    if geom == p.GEOM_SPHERE:
        return float(dims[0])
    if geom == p.GEOM_BOX:
        return float(np.linalg.norm(dims)) / 2.0
    if geom in (p.GEOM_CYLINDER, p.GEOM_CAPSULE):
        length, r = float(dims[0]), float(dims[1])
        return math.hypot(length / 2.0, r) + (r if geom == p.GEOM_CAPSULE else 0.0)
    if geom == p.GEOM_MESH and mesh:
        return _mesh_radius(mesh.decode()) * float(max(dims))
    return 1.0e3  # a shape this cannot bound is never culled


def _mesh_radius(path: str) -> float:
    """Largest vertex distance (m, unscaled) from a Wavefront OBJ mesh's origin."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        vs = [line.split()[1:4] for line in fh if line.startswith("v ")]
    return float(np.linalg.norm(np.asarray(vs, dtype=float), axis=1).max()) if vs else 1.0e3


class FrameRenderer:
    """RGB-D frames of one pybullet world: TinyRenderer rasterises the bodies, the ground floors
    are ray-cast (:mod:`terraprobe.sim.ground_caster`), and the two are merged by depth.

    ``class_lut[body + 1]`` is each body's class for the truth image; ``culler`` leaves out
    the links of its body outside the view; ``hide`` bodies (the GUI's mesh of the floors) are
    left out of every render."""

    def __init__(self, p, cid: int, k: CameraIntrinsics, class_lut: np.ndarray, culler: LinkCuller | None = None,
                 floors: Floors | None = None, hide: tuple[int, ...] = ()) -> None:
        self._p, self._cid, self.intrinsics = p, cid, k
        self._lut = np.append(class_lut, 0).astype(np.uint8)  # ids past the table (robot, terrain) -> 0
        self._culler, self._floors = culler, floors
        self._hide = [(b, [list(v[7]) for v in p.getVisualShapeData(b, physicsClientId=cid)]) for b in hide]

    def frame(self, map_T_optical: np.ndarray, stamp: float, rng: np.random.Generator | None,
              light_direction=None) -> RGBDFrame:
        """The frame seen from ``map_T_optical``, stamped ``stamp`` (s)."""
        rgb, depth, truth = self.arrays(map_T_optical, rng, light_direction)
        return RGBDFrame(rgb=rgb, depth=depth, intrinsics=self.intrinsics, camera_pose=map_T_optical, stamp=stamp,
                         truth=truth, classes=SEMANTIC_CLASSES)

    def arrays(self, map_T_optical: np.ndarray, rng: np.random.Generator | None,
               light_direction=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rgb uint8 (h, w, 3), depth float32 (h, w) in m with D435 noise from ``rng`` (None:
        noise-free) and 0 for no return, truth class uint8 (h, w)); ``light_direction`` None
        is pybullet's default light (passed explicitly: pybullet keeps a client's last one)."""
        k = self.intrinsics
        light = DEFAULT_LIGHT if light_direction is None else tuple(light_direction)
        self._recolour(hidden=True)
        try:
            out = raw_render(self._p, self._cid, k, map_T_optical, self._culler, light)
        finally:
            self._recolour(hidden=False)
        w, h = out[0], out[1]
        rgb = np.asarray(out[2], dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
        buf = np.asarray(out[3], dtype=np.float64).reshape(h, w)
        z = FAR * NEAR / (FAR - (FAR - NEAR) * buf)  # m; the background at FAR
        seg = np.asarray(out[4]).reshape(h, w)  # body id, -1 for the background
        if self._floors is not None:
            ground_z, ground_rgb = self._floors.cast(k, map_T_optical, (NEAR, FAR), light)
            ground = ground_z < z
            np.copyto(z, ground_z, where=ground)
            np.copyto(rgb, ground_rgb, where=ground[..., None])
            np.copyto(seg, -1, where=ground)
        if rng is not None:
            z += rng.standard_normal(z.shape) * depth_sigma(z)
        z[(z < MIN_RANGE) | (z > MAX_RANGE)] = 0.0
        truth = self._lut[np.minimum(seg + 1, len(self._lut) - 1)]
        return rgb, z.astype(np.float32), truth

    def _recolour(self, hidden: bool) -> None:
        p, c = self._p, self._cid
        for body, colours in self._hide:
            for i, rgba in enumerate(colours):
                p.changeVisualShape(body, -1, shapeIndex=i, rgbaColor=[*rgba[:3], 0.0] if hidden else rgba,
                                    physicsClientId=c)


def raw_render(p, cid: int, k: CameraIntrinsics, map_T_optical: np.ndarray,
               culler: LinkCuller | None = None, light_direction=None):
    """``getCameraImage`` at the optical-frame pose: (width, height, rgba, depth buffer,
    segmentation)."""
    kw = {}
    if light_direction is not None:
        kw["lightDirection"] = list(light_direction)
    hidden = culler.outside(k, map_T_optical) if culler is not None else []
    if hidden:
        culler.hide(hidden)
    try:
        return p.getCameraImage(
            k.width, k.height, view_matrix(map_T_optical), projection_matrix(k),
            renderer=p.ER_TINY_RENDERER, shadow=0, physicsClientId=cid, **kw,
        )
    finally:
        if hidden:
            culler.show(hidden)
