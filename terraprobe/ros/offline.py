"""``terraprobe map BAG``: the terrain pipeline run offline over a recorded walk.

Reads a rosbag2 file (MCAP or sqlite3; a directory or one file) with ``rosbags``: colour and
depth images with their ``camera_info``, ``/tf`` (and ``/tf_static``) for the camera's pose in
the map frame, and, when present, the probe results on ``/terraprobe/events`` (a terraprobe bag)
and the mission the bag was recorded from (``/terraprobe/mission``: its terrain and probing
settings and its segmenter). Frames go through the segmenter plugin and
:meth:`TerrainMapper.integrate` in the order they were logged; probes are fused into the region
under their point, after the frames logged at the same time (as in a live tick). Writes
``map.png``, ``map.yaml`` + ``map.pgm`` (Nav2), ``terrain.mcap`` (the final ``/terrain``
GridMap and ``/map``) and ``report.json`` (frames used, questionable regions, probes).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from terraprobe.plugins_api import rate_slot
from terraprobe.ros import messages as m
from terraprobe.ros.tf import TfBuffer, TfError

__all__ = ["BagTopics", "OfflineMapError", "map_bag"]

#: Margin (m) around the walked positions of a bag without a mission: the camera's 6 m range.
BOUNDS_MARGIN_M = 7.0


class OfflineMapError(ValueError):
    """The bag cannot be mapped as asked (missing topics, an oracle segmenter, no tf chain)."""


@dataclass(frozen=True)
class BagTopics:
    """Topic and frame names ``terraprobe map`` reads (defaults: DESIGN section 9)."""

    rgb: str = "/camera/color/image_raw"
    depth: str = "/camera/depth/image_rect_raw"
    camera_info: str = "/camera/color/camera_info"
    tf: str = "/tf"
    tf_static: str = "/tf_static"
    events: str = "/terraprobe/events"
    mission: str = "/terraprobe/mission"
    map_frame: str = m.MAP_FRAME
    base_frame: str = m.BASE_FRAME


@dataclass
class _Pending:
    rgb: Any = None
    depth: Any = None
    info: Any = None


@dataclass
class OfflineResult:
    """What :func:`map_bag` built: the mapper, the loaded mission it used, and the report."""

    mapper: Any
    loaded: Any
    report: dict[str, Any] = field(default_factory=dict)


def _stamp(msg: Any) -> float:
    st = msg.header.stamp
    return st.sec + st.nanosec * 1e-9


def _ns(msg: Any) -> int:
    st = msg.header.stamp
    return int(st.sec) * 1_000_000_000 + int(st.nanosec)


def _default_mission_yaml(positions: np.ndarray) -> str:
    import yaml

    lo = positions.min(axis=0) - BOUNDS_MARGIN_M
    hi = positions.max(axis=0) + BOUNDS_MARGIN_M
    data = {
        "terraprobe": 1, "name": "offline-map",
        "description": "settings for a bag without a mission: the paper's defaults",
        "world": {"bounds": [round(float(v), 3) for v in (*lo, *hi)]},
        "robot": {"start": [round(float(positions[0, 0]), 3), round(float(positions[0, 1]), 3), 0.0]},
        "goal": {"position": [round(float(positions[-1, 0]), 3), round(float(positions[-1, 1]), 3)]},
        "plugins": {"segmenter": {"use": "hsv"}},
    }
    return yaml.safe_dump(data, sort_keys=False)


def _load(bag: Path, mission_text: str | None, mission_path: str | None, positions: np.ndarray,
          segmenter: str | None, overrides: Sequence[str], registry: Any):
    from terraprobe.loader import load_mission, load_mission_text

    extra = list(overrides)
    if segmenter is not None:
        extra.append(f"plugins.segmenter.use={segmenter}")
    if mission_path is not None:
        loaded = load_mission(mission_path, extra, registry)
    elif mission_text:
        loaded = load_mission_text(mission_text, f"{bag}:/terraprobe/mission", extra, registry)
    else:
        if len(positions) == 0:
            raise OfflineMapError(f"{bag}: no base_link poses on the tf topics and no mission: "
                                  "cannot size the map (pass --mission FILE)")
        loaded = load_mission_text(_default_mission_yaml(positions), f"{bag} (default settings)", extra, registry)
    use = loaded.mission.plugins.segmenter.use
    if use == "oracle":
        raise OfflineMapError(
            "the oracle segmenter reads the simulator's true labels, which a bag does not carry: "
            "choose a real one, e.g. --segmenter hsv or --segmenter learned")
    return loaded


def map_bag(bag: str | Path, out_dir: str | Path, *, topics: BagTopics = BagTopics(), mission: str | None = None,
            segmenter: str | None = None, overrides: Sequence[str] = (), registry: Any = None) -> OfflineResult:
    """Map ``bag`` into ``out_dir`` (see the module docstring); return the result.

    ``mission`` (a mission file) or, by default, the bag's own mission gives the terrain and
    probing settings and the segmenter; ``segmenter`` names another one; ``overrides`` are
    ``--set`` style. Raises :class:`OfflineMapError` or :class:`terraprobe.errors.MissionError`.
    """
    from rosbags.highlevel import AnyReader

    from terraprobe.components import create
    from terraprobe.mapping import mapper_for
    from terraprobe.plugin_manager import load_registry
    from terraprobe.plugins_api import PluginContext

    bag, out_dir = Path(bag), Path(out_dir)
    registry = registry or load_registry()
    if not bag.exists():
        raise OfflineMapError(f"{bag}: no such bag")
    with AnyReader([bag], default_typestore=m.typestore()) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        missing = [t for t in (topics.rgb, topics.depth, topics.camera_info) if t not in by_topic]
        if missing:
            raise OfflineMapError(f"{bag}: no topic {', '.join(missing)} (topics: {sorted(by_topic)}); "
                                  "name others with --rgb-topic, --depth-topic, --camera-info-topic")
        tf = TfBuffer()
        mission_text = None
        first = [c for c in reader.connections if c.topic in (topics.tf, topics.tf_static, topics.mission)]
        for conn, _, raw in reader.messages(connections=first):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == topics.mission:
                mission_text = mission_text or msg.data
            else:
                tf.add_message(msg, static=conn.topic == topics.tf_static)
        trajectory = _trajectory(tf, topics)
        loaded = _load(bag, mission_text, mission, trajectory, segmenter, overrides, registry)
        mission_obj = loaded.mission
        rng = np.random.default_rng(mission_obj.seed)
        from terraprobe.loader import mission_dir

        context = PluginContext(mission=mission_obj, seed=mission_obj.seed, rng=rng, base_dir=mission_dir(loaded.source))
        ref = mission_obj.plugins.segmenter
        seg_plugin = create(registry, "segmenter", ref.use, ref.with_, context)
        mapper = mapper_for(mission_obj)

        pending: dict[int, _Pending] = {}
        stats = {"frames": 0, "frames_without_pose": 0, "frames_left_out": 0, "last_t": 0.0, "last_slot": None}
        probes: list[dict[str, Any]] = []
        wanted = [by_topic[t] for t in (topics.rgb, topics.depth, topics.camera_info, topics.events) if t in by_topic]
        group_t, group_events = None, []

        def flush_events() -> None:
            for ev in group_events:
                _apply_probe(mapper, ev, probes)
            group_events.clear()

        for conn, t_ns, raw in reader.messages(connections=wanted):
            if t_ns != group_t:
                flush_events()
                group_t = t_ns
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == topics.events:
                ev = json.loads(msg.data)
                if ev.get("type") == "probe":
                    group_events.append(ev)
                continue
            slot = pending.setdefault(_ns(msg), _Pending())
            if conn.topic == topics.rgb:
                slot.rgb = msg
            elif conn.topic == topics.depth:
                slot.depth = msg
            else:
                slot.info = msg
            if slot.rgb is not None and slot.depth is not None and slot.info is not None:
                key = _ns(msg)
                pending.pop(key)
                _integrate(mapper, seg_plugin, tf, topics, slot, stats)
                for old in [k for k in pending if k < key - 5_000_000_000]:  # unmatched for 5 s
                    pending.pop(old)
        flush_events()

    out_dir.mkdir(parents=True, exist_ok=True)
    report = _report(bag, loaded, mapper, stats, probes)
    _write_outputs(out_dir, loaded, mapper, trajectory, probes, report)
    return OfflineResult(mapper=mapper, loaded=loaded, report=report)


def _trajectory(tf: TfBuffer, topics: BagTopics) -> np.ndarray:
    """(N, 2) base positions in the map frame at every stamp the base frame was published."""
    stamps = tf._stamps.get(topics.base_frame, [])
    out = []
    for t in stamps:
        try:
            out.append(tf.lookup(topics.map_frame, topics.base_frame, t)[:2, 3])
        except TfError:
            break
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _integrate(mapper: Any, segmenter: Any, tf: TfBuffer, topics: BagTopics, slot: _Pending, stats: dict) -> None:
    from terraprobe.types import Segmentation

    t = _stamp(slot.rgb)
    in_slot = rate_slot(segmenter, t)  # a segmenter with a rate gets the frames Perceive gives it
    if in_slot is not None and in_slot == stats["last_slot"]:
        stats["frames_left_out"] += 1
        return
    try:
        pose = tf.lookup(topics.map_frame, slot.rgb.header.frame_id, t)
    except (TfError, KeyError):
        stats["frames_without_pose"] += 1
        return
    frame = m.frame_from_messages(slot.rgb, slot.depth, slot.info, pose)
    seg = segmenter.segment(frame)
    if not isinstance(seg, Segmentation) or seg.labels.shape != frame.depth.shape:
        raise OfflineMapError(f"the segmenter returned {type(seg).__name__} (expected a Segmentation of shape {frame.depth.shape})")
    mapper.integrate(frame, seg)
    stats["last_slot"] = in_slot
    stats["frames"] += 1
    stats["last_t"] = max(stats["last_t"], t)


def _apply_probe(mapper: Any, event: dict, probes: list[dict]) -> None:
    xy = np.asarray(event["at"], dtype=np.float64)
    rid = int(mapper.regions.at(xy))
    c = float(event["collapsibility"])
    if rid:
        mapper.apply_probe(rid, c, (float(xy[0]), float(xy[1])))
    probes.append({"t": event.get("t"), "at": [float(v) for v in xy], "force_n": event.get("force_n"),
                   "collapsibility": c, "region": rid or None})


def _report(bag: Path, loaded: Any, mapper: Any, stats: dict, probes: list[dict]) -> dict[str, Any]:
    g = mapper.map.geometry
    regions = []
    for rid in mapper.regions.ids():
        info = mapper.regions.info(rid)
        centre = mapper.regions.cells(rid).mean(axis=0)
        regions.append({"id": rid, "class": info.cls, "cells": info.size,
                        "area_m2": round(info.size * g.resolution ** 2, 4),
                        "centroid": [round(float(v), 3) for v in centre],
                        "collapsibility": info.collapsibility})
    return {"bag": str(bag), "mission": loaded.mission.name, "settings_from": loaded.source,
            "segmenter": loaded.mission.plugins.segmenter.use, "frames": stats["frames"],
            "frames_without_pose": stats["frames_without_pose"], "frames_left_out": stats["frames_left_out"],
            "sim_time_s": round(stats["last_t"], 3),
            "regions": regions, "probes": probes}


def _write_outputs(out_dir: Path, loaded: Any, mapper: Any, trajectory: np.ndarray, probes: list[dict],
                   report: dict) -> None:
    from terraprobe.ros.bag import BagRecorder
    from terraprobe.ros.map_server import write_map_server
    from terraprobe.viz.png import save_map_png

    lethal = loaded.mission.terrain.lethal_below
    (out_dir / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    save_map_png(out_dir / "map.png", mapper.map, lethal_below=lethal, trajectory=trajectory if len(trajectory) else None,
                 probes=[p for p in probes], title=f"{report['mission']}: offline map of {Path(report['bag']).name}")
    write_map_server(out_dir, mapper.map, lethal)
    out = out_dir / "terrain.mcap"
    out.unlink(missing_ok=True)
    rec = BagRecorder(out)
    rec.set_time(report["sim_time_s"], 0)
    rec.log_maps(mapper.map, lethal, force=True)
    rec.close()
