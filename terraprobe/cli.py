"""The ``terraprobe`` command line (DESIGN section 5, a contract).

Exit status: 0 success (goal reached), 1 the mission ended otherwise, 2 the mission file or the
command line is invalid.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

from terraprobe import __version__
from terraprobe.errors import MissionError

EXIT_OK, EXIT_MISSION, EXIT_INVALID = 0, 1, 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="terraprobe",
        description="Safe legged-robot navigation with terrain probing (Haddeler et al. 2022).",
    )
    parser.add_argument("--version", action="version", version=f"terraprobe {__version__}")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")

    run = sub.add_parser("run", help="run a mission", description="Run a mission against its rig; writes report.json, map.png and map.yaml + map.pgm (Nav2), and mission.rrd with --record, mission.mcap with --bag.")
    run.add_argument("mission", metavar="MISSION", help="a mission file or the name of a bundled mission")
    run.add_argument("--out", default=None, help="output folder (default: out/<mission name>)")
    run.add_argument("--record", action="store_true", help="also write a rerun recording, DIR/mission.rrd")
    run.add_argument("--bag", action="store_true", help="also write a ROS 2 bag, DIR/mission.mcap (needs the ros extra; docs/ros.md)")
    run.add_argument("--tree", default=None, help="use this registered tree instead of the mission's")
    run.add_argument("--seed", type=int, default=None, help="override the mission's seed")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one mission key, e.g. terrain.resolution=0.1 (repeatable)")
    run.add_argument("--quiet", action="store_true", help="no live progress")

    val = sub.add_parser("validate", help="validate mission files", description="Validate mission files: prints 'ok' per good file, every problem as FILE:LINE: key.path: message; exit 2 if any is bad.")
    val.add_argument("missions", nargs="+", metavar="MISSION")
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one key before validating (repeatable)")
    val.add_argument("--tree", default=None, help="validate with this registered tree instead of the mission's")

    plug = sub.add_parser("plugins", help="list registered components", description="List every registered component: kind, name, providing distribution; and plugins that failed to load.")
    plug.add_argument("--json", action="store_true", help="print JSON instead of a table")

    tree = sub.add_parser("tree", help="show a mission's behaviour tree", description="Show the mission's behaviour tree as text, or as Graphviz dot with --dot.")
    tree.add_argument("mission", metavar="MISSION")
    tree.add_argument("--dot", action="store_true", help="print Graphviz dot")
    tree.add_argument("--tree", default=None, help="show this registered tree instead of the mission's")

    bench = sub.add_parser("bench", help="benchmarks", description="Benchmarks: 'perf' (speed figures), 'missions' (success, falls, probes; bundled or generated), 'faults' (the force-fault matrix), 'generate' (scenarios alone).")
    bsub = bench.add_subparsers(dest="bench_verb", required=True, metavar="SUITE")
    perf = bsub.add_parser("perf", help="performance figures, one JSON object", description="Performance figures (medians over repeated runs) as one JSON object.")
    perf.add_argument("--json", action="store_true", help="print only the JSON object (default prints it too)")
    perf.add_argument("--only", default=None, help="comma-separated suites: terrain,plan,segment,sim,mission,batch")
    perf.add_argument("--repeats", type=int, default=None, help="repeats per figure (default: each suite's own)")
    bm = bsub.add_parser(
        "missions", help="run missions and tabulate outcomes",
        description="Run missions (default: every bundled one) against their expect: sections; or, with --generate N, "
                    "generate N scenarios and run each under every policy (docs/benchmark.md), writing results.json, "
                    "runs.csv and results.png to --out.")
    bm.add_argument("missions", nargs="*", metavar="MISSION")
    bm.add_argument("--tree", default=None, help="run every mission with this registered tree")
    bm.add_argument("--json", action="store_true", help="print JSON")
    bm.add_argument("--out", default=None, help="output folder (default: out/bench-missions, or out/bench-<family>-<seed> with --generate)")
    bm.add_argument("--segmenters", default=None, metavar="A,B",
                    help="run every mission under each of these segmenters (plugins.segmenter.use) and each of --seeds, "
                         "as a batch (--workers, --resume), against its expect: section; writes runs.jsonl and matrix.json")
    bm.add_argument("--seeds", default=None, metavar="0,1,2", help="mission seeds for --segmenters (default 0)")
    gen_opts = bm.add_argument_group("generated batches")
    gen_opts.add_argument("--generate", type=int, default=None, metavar="N", help="generate N scenarios and run them under the policies")
    gen_opts.add_argument("--policies", default=None, help="comma-separated policies (default: default,vision-only,geometry-only,periodic,oracle)")
    gen_opts.add_argument("--workers", type=int, default=None, help="local worker processes (default: every core)")
    gen_opts.add_argument("--scheduler", default=None, metavar="ADDR", help="run on the Dask cluster at ADDR (tcp://host:8786) instead of locally")
    gen_opts.add_argument("--resume", action="store_true", help="go on with the batch in --out, redoing no finished run")
    gen_opts.add_argument("--report-only", action="store_true", help="run nothing: tabulate the runs in --out so far, over the scenarios every policy has finished")
    gen_opts.add_argument("--wall-limit", type=float, default=900.0, metavar="S", help="wall-clock seconds one run may take before it is recorded as error (default 900)")
    _scenario_options(gen_opts)
    flt = bsub.add_parser(
        "faults", help="the force-fault matrix: every injected sensor fault x ground x seed",
        description="Run the force-fault matrix (docs/reliability.md): each fault of the faulty force sensor, over hard, soft "
                    "and collapsible ground, at each seed, as missions; writes runs.jsonl, faults.json and faults.md (a table) to --out.")
    flt.add_argument("--out", default="out/bench-faults", help="output folder (default out/bench-faults)")
    flt.add_argument("--faults", default=None, help="comma-separated faults (default: all; 'none', the baseline, is always run)")
    flt.add_argument("--grounds", default="hard,soft,collapsible", help="comma-separated grounds (default hard,soft,collapsible)")
    flt.add_argument("--seeds", type=int, default=5, metavar="N", help="seeds 0..N-1 (default 5)")
    flt.add_argument("--workers", type=int, default=None, help="local worker processes (default: every core)")
    flt.add_argument("--resume", action="store_true", help="go on with the matrix in --out, redoing no finished run")
    gen = bsub.add_parser("generate", help="write generated scenarios as mission files",
                          description="Write N seeded scenarios as mission files (plus scenarios.json with their ground truth).")
    gen.add_argument("n", type=int, metavar="N")
    gen.add_argument("--out", required=True, help="folder for the mission files")
    _scenario_options(gen)

    mp = sub.add_parser(
        "map", help="map a recorded ROS 2 bag offline",
        description="Run the terrain pipeline over a rosbag2 file (MCAP or sqlite3): RGB-D images, camera_info and tf, "
                    "plus the probes and the mission a terraprobe bag carries. Writes map.png, map.yaml + map.pgm (Nav2), "
                    "terrain.mcap (grid_map_msgs/GridMap and OccupancyGrid) and report.json. Needs the ros extra; docs/ros.md.")
    mp.add_argument("bag", metavar="BAG", help="a .mcap or .db3 file, or a rosbag2 folder")
    mp.add_argument("--out", default=None, help="output folder (default: out/map-<bag name>)")
    mp.add_argument("--mission", default=None, help="take terrain, probing and segmenter settings from this mission file (default: the bag's own, else the paper's defaults)")
    mp.add_argument("--segmenter", default=None, help="segmenter plugin to label the images (default: the mission's; a bag without one: hsv)")
    mp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one mission key, e.g. terrain.resolution=0.1 (repeatable)")
    topics = mp.add_argument_group("topics and frames")
    topics.add_argument("--rgb-topic", default="/camera/color/image_raw", metavar="TOPIC", help="colour images (default %(default)s)")
    topics.add_argument("--depth-topic", default="/camera/depth/image_rect_raw", metavar="TOPIC", help="depth registered to the colour image, 32FC1 m or 16UC1 mm (default %(default)s)")
    topics.add_argument("--camera-info-topic", default="/camera/color/camera_info", metavar="TOPIC", help="the colour camera's intrinsics (default %(default)s)")
    topics.add_argument("--tf-topic", default="/tf", metavar="TOPIC", help="transforms; /tf_static is read too (default %(default)s)")
    topics.add_argument("--events-topic", default="/terraprobe/events", metavar="TOPIC", help="probe results, terraprobe's JSON events (default %(default)s)")
    topics.add_argument("--map-frame", default="map", metavar="FRAME", help="the frame the map is built in (default %(default)s)")
    topics.add_argument("--base-frame", default="base_link", metavar="FRAME", help="the robot's frame, for the walked path (default %(default)s)")

    train = sub.add_parser("train-segmenter", help="train the learned segmenter on rendered frames", description="Render frames with the pybullet rig and train the learned segmenter; writes its weights.")
    train.add_argument("--out", required=True, help="weights file to write (.pt)")
    train.add_argument("--frames", type=int, default=1800, help="rendered training frames")
    train.add_argument("--epochs", type=int, default=36, help="training epochs")
    train.add_argument("--seed", type=int, default=0, help="seed for scenes, views and the network")
    return parser


def _scenario_options(group) -> None:
    group.add_argument("--seed", type=int, default=0, help="batch seed: the same seed writes the same files (default 0)")
    group.add_argument("--family", default="paper", choices=("paper", "corridors", "unsolvable"), help="scenario family (default paper)")
    group.add_argument("--sizes", default="10,60", metavar="MIN,MAX", help="course lengths in m, drawn uniformly (default 10,60)")
    group.add_argument("--segmenter", default="hsv", help="the scenarios' segmenter (default hsv)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = {
        "run": _cmd_run,
        "validate": _cmd_validate,
        "plugins": _cmd_plugins,
        "tree": _cmd_tree,
        "bench": _cmd_bench,
        "train-segmenter": _cmd_train,
        "map": _cmd_map,
    }[args.verb]
    try:
        return handler(args)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_MISSION
    except BrokenPipeError:  # `terraprobe plugins --json | head`: the reader left, nothing is wrong
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's advice: no second error at exit
        return EXIT_OK


def _registry():
    from terraprobe.plugin_manager import load_registry

    registry = load_registry()
    for problem in registry.problems:
        print(f"warning: {problem}", file=sys.stderr)
    return registry


def _cmd_validate(args: argparse.Namespace) -> int:
    from terraprobe.loader import load_mission

    registry = _registry()
    status = EXIT_OK
    overrides = [*args.overrides, *([f"tree={args.tree}"] if args.tree else [])]
    for name in args.missions:
        try:
            load_mission(name, overrides, registry)
        except MissionError as exc:
            status = EXIT_INVALID
            for problem in exc.problems:
                print(problem)
            continue
        print(f"{name}: ok")
    return status


def _cmd_plugins(args: argparse.Namespace) -> int:
    from terraprobe.plugin_manager import load_registry

    registry = load_registry()
    rows = [(c.kind, c.name, c.distribution, c.plugin) for c in registry.all()]
    if args.json:
        print(json.dumps({
            "components": [dict(zip(("kind", "name", "distribution", "plugin"), r)) for r in rows],
            "problems": [str(p) for p in registry.problems],
        }, indent=2))
    else:
        widths = [max(len(str(r[i])) for r in rows + [("kind", "name", "distribution", "plugin")]) for i in range(4)]
        for row in [("kind", "name", "distribution", "plugin")] + rows:
            print("  ".join(str(v).ljust(w) for v, w in zip(row, widths)).rstrip())
        for problem in registry.problems:
            print(f"failed: {problem}")
    return EXIT_OK


def _cmd_tree(args: argparse.Namespace) -> int:
    from terraprobe.loader import load_mission
    from terraprobe.plugins_api import PluginContext
    from terraprobe.trees import build_tree
    import py_trees

    registry = _registry()
    overrides = [f"tree={args.tree}"] if args.tree else []
    loaded = load_mission(args.mission, overrides, registry)
    root = build_tree(loaded.mission.tree, registry, PluginContext(mission=loaded.mission, seed=loaded.mission.seed))
    if args.dot:
        print(py_trees.display.dot_tree(root).to_string())
    else:
        print(py_trees.display.ascii_tree(root))
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.bench_verb == "perf":
        from terraprobe.benchmarks.perf import perf

        only = [s.strip() for s in args.only.split(",")] if args.only else None
        progress = None if args.json else (lambda msg: print(msg, file=sys.stderr))
        figures = perf(only, args.repeats, progress)
        print(json.dumps(figures, indent=None if args.json else 2, sort_keys=False))
        return EXIT_OK
    if args.bench_verb == "faults":
        from terraprobe.benchmarks.fault_bench import format_table, run_matrix

        split = lambda v: [x.strip() for x in v.split(",") if x.strip()] if v else None  # noqa: E731
        try:
            table = run_matrix(args.out, faults=split(args.faults), grounds=split(args.grounds), seeds=range(args.seeds),
                               workers=args.workers, resume=args.resume)
        except (ValueError, FileExistsError) as exc:
            print(f"terraprobe bench faults: {exc}", file=sys.stderr)
            return EXIT_INVALID
        print(format_table(table))
        return EXIT_OK
    if args.bench_verb == "generate":
        from terraprobe.benchmarks.mission_bench import cmd_generate

        return cmd_generate(args)
    if args.generate is not None:
        from terraprobe.benchmarks.mission_bench import cmd_missions_generated

        if args.missions or args.tree:
            print("terraprobe bench missions: --generate takes no MISSION and no --tree (use --policies)", file=sys.stderr)
            return EXIT_INVALID
        args.out = args.out or f"out/bench-{args.family}-{args.seed}"
        try:
            return cmd_missions_generated(args)
        except (ValueError, FileExistsError) as exc:
            print(f"terraprobe bench missions: {exc}", file=sys.stderr)
            return EXIT_INVALID
    from terraprobe.benchmarks.bundled import run_missions

    args.out = args.out or "out/bench-missions"
    if args.segmenters and args.tree:
        print("terraprobe bench missions: --segmenters takes no --tree", file=sys.stderr)
        return EXIT_INVALID
    try:
        return run_missions(args)
    except (ValueError, FileExistsError, MissionError) as exc:
        print(f"terraprobe bench missions: {exc}", file=sys.stderr)
        return EXIT_INVALID


def _cmd_run(args: argparse.Namespace) -> int:
    from terraprobe.runner import run_from_cli

    return run_from_cli(args)


def _cmd_map(args: argparse.Namespace) -> int:
    from pathlib import Path

    try:
        from terraprobe.ros.offline import BagTopics, OfflineMapError, map_bag
    except ImportError as exc:
        print(f"terraprobe map needs rosbags: pip install 'terraprobe[ros]' ({exc})", file=sys.stderr)
        return EXIT_INVALID
    topics = BagTopics(rgb=args.rgb_topic, depth=args.depth_topic, camera_info=args.camera_info_topic,
                       tf=args.tf_topic, events=args.events_topic, map_frame=args.map_frame, base_frame=args.base_frame)
    out = Path(args.out) if args.out else Path("out") / f"map-{Path(args.bag).stem}"
    try:
        result = map_bag(args.bag, out, topics=topics, mission=args.mission, segmenter=args.segmenter,
                         overrides=args.overrides, registry=_registry())
    except OfflineMapError as exc:
        print(f"terraprobe map: {exc}", file=sys.stderr)
        return EXIT_INVALID
    r = result.report
    print(f"{r['frames']} frames, {len(r['regions'])} questionable regions, {len(r['probes'])} probes "
          f"(segmenter {r['segmenter']}) -> {out}")
    return EXIT_OK


def _cmd_train(args: argparse.Namespace) -> int:
    # the trainer belongs to the segmenter it trains, reached by name like every plugin
    component = _registry().components["segmenter"].get("learned")
    train = getattr(component.factory, "train", None) if component is not None else None
    if train is None:
        print("terraprobe train-segmenter: no installed 'learned' segmenter offers train()", file=sys.stderr)
        return EXIT_INVALID
    metrics = train(args.out, n_frames=args.frames, epochs=args.epochs, seed=args.seed, progress=lambda msg: print(msg, flush=True))
    print(json.dumps(metrics, indent=2))
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
