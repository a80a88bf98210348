"""Small builders shared by the plugin tests."""

from __future__ import annotations

import numpy as np

from terraprobe.terrain import Costmap, GridGeometry


def make_costmap(cost, resolution: float = 0.1, origin=(0.0, 0.0), unknown=None, questionable=None) -> Costmap:
    cost = np.asarray(cost, dtype=np.float32)
    z = np.zeros(cost.shape, dtype=bool)
    return Costmap(
        GridGeometry(tuple(origin), resolution, cost.shape),
        cost,
        ~np.isfinite(cost),
        z.copy() if unknown is None else np.asarray(unknown, bool),
        z.copy() if questionable is None else np.asarray(questionable, bool),
    )


def centre(costmap: Costmap, i: int, j: int) -> tuple[float, float]:
    x, y = costmap.geometry.cell_to_world(np.array([[i, j]]))[0]
    return float(x), float(y)
