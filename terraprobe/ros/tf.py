"""A small tf buffer: transforms from ``/tf`` and ``/tf_static`` looked up at a stamp.

Each (parent, child) edge keeps its transforms in stamp order; a lookup takes, on every edge of
the chain, the latest transform at or before the stamp (the earliest when the stamp is older than
all of them: a bag may start mid-stream), static edges at any stamp. No interpolation: a mapper
fed at the camera's stamps finds the poses published at those stamps.
"""

from __future__ import annotations

import bisect
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["TfBuffer", "TfError", "transform_matrix"]


class TfError(LookupError):
    """No chain of transforms joins the two frames."""


def transform_matrix(tf: Any) -> np.ndarray:
    """4x4 homogeneous matrix of a ``geometry_msgs/Transform`` (parent <- child)."""
    q, p = tf.rotation, tf.translation
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    out[:3, 3] = (p.x, p.y, p.z)
    return out


class TfBuffer:
    """Every transform of a bag, by edge; ``lookup(target, source, t)`` -> target <- source."""

    def __init__(self) -> None:
        self._parent: dict[str, str] = {}  # child -> parent (a tf tree: one parent per frame)
        self._stamps: dict[str, list[float]] = {}
        self._mats: dict[str, list[np.ndarray]] = {}
        self._static: dict[str, np.ndarray] = {}

    def add_message(self, msg: Any, static: bool = False) -> None:
        """Add every ``TransformStamped`` of a ``tf2_msgs/TFMessage``."""
        for ts in msg.transforms:
            st = ts.header.stamp
            self.add(ts.header.frame_id, ts.child_frame_id, st.sec + st.nanosec * 1e-9,
                     transform_matrix(ts.transform), static)

    def add(self, parent: str, child: str, t: float, matrix: np.ndarray, static: bool = False) -> None:
        parent, child = parent.lstrip("/"), child.lstrip("/")
        self._parent[child] = parent
        if static:
            self._static[child] = matrix
            return
        stamps = self._stamps.setdefault(child, [])
        mats = self._mats.setdefault(child, [])
        k = bisect.bisect_right(stamps, t)
        stamps.insert(k, t)
        mats.insert(k, matrix)

    def frames(self) -> set[str]:
        return set(self._parent) | set(self._parent.values())

    def _edge(self, child: str, t: float) -> np.ndarray:
        if child in self._static:
            return self._static[child]
        stamps = self._stamps[child]
        k = bisect.bisect_right(stamps, t + 1e-9) - 1
        return self._mats[child][max(k, 0)]

    def _to_root(self, frame: str, t: float) -> tuple[list[str], np.ndarray]:
        chain, mat, seen = [frame], np.eye(4), {frame}
        while frame in self._parent:
            mat = self._edge(frame, t) @ mat
            frame = self._parent[frame]
            if frame in seen:
                raise TfError(f"the tf tree has a loop through {frame!r}")
            seen.add(frame)
            chain.append(frame)
        return chain, mat

    def lookup(self, target: str, source: str, t: float) -> np.ndarray:
        """Transform target <- source (4x4) at stamp ``t`` (s)."""
        target, source = target.lstrip("/"), source.lstrip("/")
        chain_s, root_s = self._to_root(source, t)
        chain_t, root_t = self._to_root(target, t)
        if chain_s[-1] != chain_t[-1]:
            raise TfError(f"no transform from {source!r} to {target!r}: their trees end at "
                          f"{chain_s[-1]!r} and {chain_t[-1]!r} (frames known: {sorted(self.frames())})")
        return np.linalg.solve(root_t, root_s)
