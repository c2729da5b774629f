"""The ``pdr`` command: analyse, calibrate, evaluate and benchmark.

Every error a user can cause ends as one line on stderr and exit status 2, never a
traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import __version__, argtypes
from . import settings as settings_mod
from .errors import PdrError
from .formats import FORMAT_NAMES
from .settings import Settings


def _load_settings(args: argparse.Namespace) -> Settings:
    """The ``--settings`` file over its own preset or ``--preset`` (not both, differing),
    else the preset."""
    if getattr(args, "settings", None):
        return settings_mod.load(args.settings, preset=args.preset)
    return settings_mod.preset(args.preset or "default")


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis_inputs import analysis_json, check_fixes, resolve
    from .formats import read_recording

    recording = read_recording(args.path, args.format)
    floor = None
    if args.map:
        from .maps import find_map, load_map

        floor = load_map(find_map(args.map))
    truth = _simulated_truth(args)
    fixes = list(args.fix or [])
    check_fixes(recording, fixes)
    if args.beacons is not None:
        if floor is None or truth is None:
            raise PdrError("--beacons needs --map (its checkpoints are the beacons) and a "
                           "simulated walk's ground truth (where the walker passed them)")
        from .simulate.beacons import beacon_fixes

        fixes += beacon_fixes(truth, floor, args.beacons)
    inputs = resolve(_load_settings(args), recording, start=args.start,
                     heading_deg=args.heading, floor=floor, truth=truth, fixes=fixes)
    data = analysis_json(recording, inputs)
    if args.json:
        json.dump(data, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        _print_summary(data)
    return 0


def _simulated_truth(args: argparse.Namespace) -> Any:
    """The ground truth of a simulated walk: ``--truth FILE``, or ``<stem>.truth.json``."""
    if args.no_truth:
        return None
    from .simulate.truth import TruthError, load_truth, truth_path

    path = Path(args.truth) if args.truth else truth_path(args.path)
    if not path.is_file():
        if args.truth:
            raise PdrError(f"{path}: no such ground-truth file")
        return None
    if args.truth:
        truth = load_truth(path)
    else:  # found beside the recording: used only if it is a walk's truth, for this file
        try:
            truth = load_truth(path)
        except TruthError:
            return None
    recording = Path(args.path).name
    if truth.recording != recording:
        if not args.truth:
            print(f"pdr: note: {path} is the truth of {truth.recording}, not of {recording}; "
                  "not used (pass it with --truth to use it)", file=sys.stderr)
            return None
        print(f"pdr: note: {path} was made for {truth.recording}, not {recording}",
              file=sys.stderr)
    return truth


def _print_summary(data: dict[str, Any]) -> None:
    rec, summ = data["recording"], data["summary"]
    print(f"recording  {rec['source']} ({rec['format']}), {rec['duration_s']:.1f} s at "
          f"{rec['sample_rate_hz']:.1f} Hz, sensors: {', '.join(rec['sensors'])}")
    print(f"preset     {data['settings']['preset']}")
    print(f"steps      {summ['steps']}  ({summ['cadence_steps_per_min']:.0f} per minute)")
    print(f"distance   {summ['distance_m']:.1f} m  (mean step {summ['mean_step_length_m']:.2f} m)")
    print(f"end        x {summ['end'][0]:.1f} m, y {summ['end'][1]:.1f} m")
    levels = summ["levels"]
    if "magnetometer" in rec["sensors"]:
        print(f"disturbed  {summ['disturbed_steps']} steps gated; m2 levels low "
              f"{levels['low']}, medium {levels['medium']}, high {levels['high']}")
    else:  # every step is 'low' for want of a field, not measured so
        print("disturbed  no magnetometer: no disturbance detection")
    fixes = data.get("fixes") or []
    if fixes:
        moved = [f["moved_m"] for f in fixes]
        print(f"fixes      {len(fixes)} known positions taken; the track was "
              f"{sum(moved) / len(moved):.1f} m from them on average, {max(moved):.1f} m at most")
    for line in data.get("truth_lines", []):
        print(line)
    row = data.get("table_4_2")
    if row:
        print(f"truth      {row['waypoints']} waypoints: distance {row['distance_m']:.1f} m, "
              f"estimated {row['estimated_distance_m']:.1f} m "
              f"({100 * row['distance_error_rate']:.1f} %), max position error "
              f"{row['max_position_error_m']:.1f} m "
              f"({100 * row['max_position_error_rate']:.1f} %), mean {row['mean']:.1f} m")
    for note in summ["notes"]:
        print(f"note       {note}")


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .calibration import calibrate_compass, calibrate_step_length

    # an existing profile is updated where the calibration changes it, and stays partial
    tree = settings_mod.load_tree(args.profile) \
        if args.profile and Path(args.profile).exists() else None
    if tree is not None and args.preset and tree.get("preset", "default") != args.preset:
        raise PdrError(f"{args.profile} lies over preset {tree.get('preset', 'default')!r}, "
                       f"not {args.preset!r}; leave --preset out to update it")
    base = settings_mod.from_dict(tree) if tree is not None \
        else settings_mod.preset(args.preset or "default")
    if args.distance is not None:
        updated, message = calibrate_step_length(args.recording, args.distance, base,
                                                 args.format)
        change: dict[str, Any] = {"step_length": {"k": updated.step_length.k}}
    else:
        updated, message = calibrate_compass(args.recording, args.method, base, args.format)
        change = {"compass": updated.compass.model_dump(
            mode="json", include={"hard_iron_uT", "soft_iron"})}
    print(message)
    if args.profile:
        start = tree if tree is not None else {"preset": base.preset}
        settings_mod.save(settings_mod.merge(start, change), args.profile)
        print(f"saved to {args.profile}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from .evaluate.report import write_report
    from .evaluate.runner import evaluate, print_report, without_detail
    from .pipeline.analyze import json_safe

    if args.report and Path(args.report).exists() and not Path(args.report).is_dir():
        raise PdrError(f"{args.report}: a file, not a folder for the report")
    report = evaluate(Path(args.datasets), settings_mod.preset(args.preset))
    if args.report:
        page = write_report(report, Path(args.datasets), Path(args.report))
        print(f"report written to {page}", file=sys.stderr)
    if args.json:
        json.dump(json_safe(without_detail(report)), sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print_report(report)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import run_bench

    figures = run_bench(hours=args.hours, devices=args.devices, chunk_s=args.chunk_s)
    if args.json:
        json.dump({k: figures[k] for k in ("batch_samples_per_s", "stream_samples_per_s")},
                  sys.stdout)
        sys.stdout.write("\n")
    else:
        for key, value in figures.items():
            print(f"{key:28s} {value:,.3f}" if isinstance(value, float) and value < 100
                  else f"{key:28s} {value:,.0f}" if isinstance(value, float)
                  else f"{key:28s} {value}")
    return 0


def cmd_settings(args: argparse.Namespace) -> int:
    if args.markdown:
        print(settings_mod.markdown_table())
    else:
        print(json.dumps(settings_mod.preset(args.preset).model_dump(mode="json"), indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pdr", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"pdr {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("analyze", help="run the pipeline over a recording")
    p.add_argument("path", help="recording file, or folder for multi-file formats")
    p.add_argument("--format", default="auto", help=FORMAT_HELP)
    p.add_argument("--settings", help="settings JSON (a partial tree over its preset)")
    p.add_argument("--preset", choices=sorted(settings_mod.PRESETS), default=None,
                   help=PRESET_HELP + "; the tree of --settings is laid over it")
    p.add_argument("--start", type=argtypes.point, help="start position X,Y in metres")
    p.add_argument("--heading", type=argtypes.number(-360.0, 360.0),
                   help="initial heading, degrees clockwise from +y (-360 to 360)")
    p.add_argument("--map", help="map JSON (pdr-map), or a bundled map's name (e.g. "
                   "ascom-campus): its north and declination, and its walls for map matching")
    truth = p.add_mutually_exclusive_group()  # both at once silently dropped the named truth
    truth.add_argument("--truth", help="ground-truth JSON of a simulated walk (default: "
                       "<recording stem>.truth.json beside the recording, if there is one)")
    truth.add_argument("--no-truth", action="store_true", help="ignore any ground truth")
    p.add_argument("--fix", type=argtypes.fix, action="append", metavar="T,X,Y",
                   help="a known position: at T s the walker was at X,Y m (repeatable); the "
                   "first step ending after T starts there")
    p.add_argument("--beacons", type=argtypes.number(0.1, 50.0), metavar="RADIUS",
                   help="a simulated walk: a fix at the map's checkpoint each time the true "
                   "track passes within RADIUS m of it, as short-range beacons would give")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("calibrate", help="fit Weinberg's k or the compass, into a profile")
    p.add_argument("recording", help="with --distance, a walk of known length, start to end; "
                   "with --compass, the device turned through 360°")
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--distance", type=argtypes.number(0.5, 100_000.0),
                       help="known length of the walk (m)")
    group.add_argument("--compass", action="store_true", help="fit hard/soft iron from a "
                       "recording of the device turned through 360°")
    p.add_argument("--method", choices=COMPASS_FITS, default="ellipsoid",
                   help="with --compass: 'ellipsoid' needs the device turned through many "
                   "orientations; 'ellipse' (least squares) and 'caruso' (eqs. 2.11-2.14) "
                   "assume one level turn about its z axis")
    p.add_argument("--profile", help="settings JSON to update (created if missing)")
    p.add_argument("--preset", choices=sorted(settings_mod.PRESETS), default=None,
                   help=PRESET_HELP + " for the analysis (a --profile keeps its own)")
    p.add_argument("--format", default="auto", help=FORMAT_HELP)
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("evaluate", help="score the pipeline on the shared datasets")
    p.add_argument("datasets", help="folder holding the dataset folders")
    p.add_argument("--preset", choices=sorted(settings_mod.PRESETS), default="default",
                   help=PRESET_HELP)
    p.add_argument("--report", help="folder to write a self-contained HTML report into")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("settings", help="print a preset's full settings, or the settings table")
    p.add_argument("--preset", choices=sorted(settings_mod.PRESETS), default="default",
                   help="the preset to print")
    p.add_argument("--markdown", action="store_true", help="the table of every setting, with "
                   "both presets' values (--preset does not apply)")
    p.set_defaults(func=cmd_settings)

    from .inemo.cli import add_parser as add_emulate
    from .server.cli import add_parser as add_serve
    from .simulate.cli import add_parser as add_simulate

    add_simulate(sub)
    add_emulate(sub)
    add_serve(sub)

    p = sub.add_parser("bench", help="batch and streaming throughput on generated data")
    p.add_argument("--hours", type=argtypes.number(0.001, 100.0), default=1.0,
                   help="hours of 100 Hz data to generate (0.001 to 100)")
    p.add_argument("--devices", type=argtypes.whole_number(1, 1_000_000), default=200,
                   help="trackers streamed side by side")
    p.add_argument("--chunk-s", type=argtypes.number(0.01, 60.0), default=0.25,
                   help="seconds of samples per streamed chunk (0.01: one sample, as live)")
    p.add_argument("--json", action="store_true",
                   help="print the two throughputs as one JSON object")
    p.set_defaults(func=cmd_bench)
    for command in sub.choices.values():  # every option's help ends with its default
        command.formatter_class = DefaultsShown
    return parser


class DefaultsShown(argparse.HelpFormatter):
    """Help that ends each option's text with its default, when it has one to show (not
    None, not a switch's False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help
        shown = not (action.default is None or action.default is False
                     or action.default == argparse.SUPPRESS)
        if text and shown and "%(default)" not in text and action.option_strings:
            text += " (default: %(default)s)"
        return text


#: ``pdr calibrate --method`` (pdr.pipeline.compass.FITS, not imported for a fast start).
COMPASS_FITS = ("caruso", "ellipse", "ellipsoid")
#: The help of the ``--preset`` options.
PRESET_HELP = "settings preset: 'default' (beyond the thesis) or 'thesis' (its choices)"
#: The help of the ``--format`` options.
FORMAT_HELP = f"recording format: auto (found from the content) or one of " \
    f"{', '.join(FORMAT_NAMES)}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except PdrError as error:
        print(f"pdr: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
