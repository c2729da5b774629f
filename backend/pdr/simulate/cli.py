"""``pdr simulate``: a walk on a map's route written as a recording plus its ground truth.

The lead wires :func:`add_parser` into ``pdr.cli.build_parser``::

    from .simulate.cli import add_parser as add_simulate
    add_simulate(sub)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..maps import find_map, load_map
from .person import PERSONS, load_person
from .placement import PLACEMENTS
from .sensors import DEMO_BOARD, make_board
from .simulator import simulate
from .writer import available_formats, default_format, write_walk


def command(args: argparse.Namespace) -> int:
    """Run ``pdr simulate`` with parsed arguments; returns the exit status."""
    map_path = find_map(args.map)
    map_ = load_map(map_path)
    person = load_person(args.person)
    out = Path(args.out)
    made_by = (f"pdr simulate --map {args.map} --route {args.route} --out {args.out} "
               f"--placement {args.placement} --person {args.person} --seed {args.seed} "
               f"--format {args.format} --board {args.board}")
    sim = simulate(map_, args.route, person, args.placement, args.seed,
                   board=make_board(args.board), name=out.name.split(".")[0],
                   map_file=str(map_path), made_by=made_by)
    path, truth_file, truth = write_walk(sim.recording, sim.truth, out, args.format)
    print(f"wrote {path} ({args.format}, {sim.recording.duration_s:.1f} s, "
          f"{len(sim.recording)} samples at 50 Hz)")
    print(f"wrote {truth_file} ({len(truth.steps)} steps, {truth.walked_distance_m:.1f} m "
          f"walked of a {truth.route_length_m:.1f} m route, {truth.disturbed_steps} "
          "magnetically disturbed)")
    return 0


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser],
               ) -> argparse.ArgumentParser:
    """Register ``pdr simulate`` on the ``pdr`` command's subparsers."""
    p = subparsers.add_parser(
        "simulate", help="simulate a walk on a map's route (recording + ground truth)",
        description="Simulate a person walking a route of a map with an iNEMO board at a "
        "placement; writes the recording and, beside it, <stem>.truth.json.")
    p.add_argument("--map", required=True,
                   help="map JSON file, or the name of a bundled map (e.g. ascom-campus)")
    p.add_argument("--route", required=True, help="name of one of the map's routes")
    p.add_argument("--out", required=True, help="recording file (or a folder format's "
                   "folder) to write; a path ending in .zip gets it zipped")
    p.add_argument("--placement", choices=sorted(PLACEMENTS), default="waist",
                   help="where the board is worn")
    p.add_argument("--person", default="man",
                   help=f"{', '.join(sorted(PERSONS))}, or a JSON file of person parameters "
                   "(all, or \"base\": one of those and the ones that differ)")
    p.add_argument("--seed", type=int, default=0, help="random seed (same seed, same walk)")
    p.add_argument("--format", choices=available_formats(), default=default_format(),
                   help="recording format")
    p.add_argument("--board", default=DEMO_BOARD,
                   help="serial number of the simulated board, whose sensor errors follow "
                   "from it (the demo recordings' board by default)")
    p.set_defaults(func=command)
    return p
