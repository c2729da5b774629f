"""Regenerate the bundled demo content: ``maps/`` and ``recordings/``, with fixed seeds.

    python -m pdr.simulate.demo            # rewrite maps/ and recordings/, print the table
    python -m pdr.simulate.demo --table    # only score the existing recordings
    python -m pdr.simulate.demo --disturbance-free   # the experiments without the zones

What is made (``recordings/README.md`` lists it with sizes):

- the campus map (:mod:`.campus`): ``maps/ascom-campus.json`` and its SVG image;
- five walks mirroring the thesis's indoor experiments 1-5 (Table 4.2's distances,
  walkers and placements), each with its ground truth;
- a compass-calibration recording (the board turned through 360°, :mod:`.turn`);
- a 40 m straight walk per walker and placement, of known length, to fit Weinberg's k as
  the thesis did (section 3.1.2);
- per walker and placement a settings profile made by the pipeline's own calibrations
  from those two recordings (compass hard/soft iron, k), as ``pdr calibrate`` makes them;
- a long walk (two laps of the campus, over 10 minutes) for replay.

The table scores each experiment with its walker's profile, the site facts and the
known start (``score``): what ``pdr analyze --settings recordings/profiles/<p>.json``
reports against the ground truth.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import repository
from .. import settings as settings_mod
from ..calibration import calibrate_compass, calibrate_step_length
from ..formats import read_recording
from ..maps import Map, to_json
from ..pipeline.analyze import analyze
from .campus import NAME as CAMPUS
from .campus import campus_map
from .mapdraw import render_svg
from .person import PERSONS
from .score import Rates, Score, score, site_settings, start_of
from .sensors import DEMO_BOARD, make_board
from .simulator import simulate
from .truth import load_truth, save_calibration_truth, truth_path
from .turn import simulate_turn
from .writer import SUFFIXES, default_format, write_recording, write_walk

REPO = repository.ROOT
#: Length of the straight calibration walk (m), the "known distance" of section 3.1.2.
CALIBRATION_DISTANCE_M = 40.0
CALIBRATION_SEED = 2011


@dataclass(frozen=True)
class WalkSpec:
    """One bundled walk."""

    name: str
    route: str
    person: str
    placement: str
    seed: int
    about: str

    @property
    def profile(self) -> str:
        return f"{self.person}-{self.placement}"


EXPERIMENTS = (
    WalkSpec("exp1-building-b", "exp1-building-b", "man", "waist", 1,
             "experiment 1: building B, man, board on the waist"),
    WalkSpec("exp2-building-a", "exp2-building-a", "woman", "front-pocket", 2,
             "experiment 2: building A, woman, centre of the left front pocket"),
    WalkSpec("exp3-building-c", "exp3-building-c", "woman", "side-pocket", 3,
             "experiment 3: building C, woman, left side of the left pocket"),
    WalkSpec("exp4-a-and-passage", "exp4-a-and-passage", "woman", "waist", 4,
             "experiment 4: building A and the passage to B, woman, waist"),
    WalkSpec("exp5-a-and-b", "exp5-a-and-b", "man", "waist", 5,
             "experiment 5: buildings A and B, man, waist"),
)
LONG_WALK = WalkSpec("long-tour", "tour", "man", "waist", 7,
                     "two laps of buildings A, B and C, over 10 minutes, for replay")


def _calibration_walks() -> list[WalkSpec]:
    profiles = sorted({(w.person, w.placement) for w in (*EXPERIMENTS, LONG_WALK)})
    return [WalkSpec(f"k-{person}-{placement}", "straight-40m", person, placement, 100 + i,
                     f"40 m straight for Weinberg's k: {person}, {placement}")
            for i, (person, placement) in enumerate(profiles)]


def _command(spec: WalkSpec, out: str, fmt: str) -> str:
    return (f"pdr simulate --map maps/{CAMPUS}.json --route {spec.route} --out {out} "
            f"--placement {spec.placement} --person {spec.person} --seed {spec.seed} "
            f"--format {fmt} --board {DEMO_BOARD}")


def write_maps(repo: Path) -> Path:
    """Write ``maps/ascom-campus.json`` and its SVG; returns the JSON's path."""
    folder = repo / "maps"
    folder.mkdir(exist_ok=True)
    map_ = campus_map()
    (folder / map_.image).write_text(render_svg(map_), encoding="utf-8")
    path = folder / f"{CAMPUS}.json"
    path.write_text(to_json(map_), encoding="utf-8")
    return path


def _walk(spec: WalkSpec, folder: Path, fmt: str, *, site: Map | None = None,
          bundled_in: str | None = None) -> Path:
    """Walk ``spec`` on ``site`` (default: the campus) and write it and its truth; a walk
    bundled under ``recordings/<bundled_in>`` notes in its truth how it was made."""
    out = folder / f"{spec.name}{SUFFIXES[fmt]}"
    note = {} if bundled_in is None else {
        "map_file": f"maps/{CAMPUS}.json",
        "made_by": _command(spec, f"recordings/{bundled_in}{out.name}", fmt)}
    sim = simulate(site or campus_map(), spec.route, PERSONS[spec.person], spec.placement,
                   spec.seed, board=make_board(DEMO_BOARD), name=spec.name, **note)
    write_walk(sim.recording, sim.truth, out, fmt)
    return out


def _turn(folder: Path, fmt: str) -> Path:
    out = folder / f"compass-calibration{SUFFIXES[fmt]}"
    run = simulate_turn(campus_map(), CALIBRATION_SEED, board=make_board(DEMO_BOARD),
                        map_file=f"maps/{CAMPUS}.json",
                        made_by=f"pdr.simulate.turn.simulate_turn(campus, seed="
                        f"{CALIBRATION_SEED}) via python -m pdr.simulate.demo")
    write_recording(run.recording, out, fmt)
    truth = run.truth.model_copy(update={"recording": out.name, "recording_format": fmt})
    save_calibration_truth(truth, truth_path(out))
    return out


def make_profile(turn: Path, straight: Path, path: Path) -> dict[str, Any]:
    """A partial settings profile for one walker, placement and site.

    The compass's hard and soft iron and Weinberg's k come from the pipeline's own
    calibrations (what ``pdr calibrate --compass`` and ``--distance`` fit); the mounting,
    north and declination are what the walk's truth declares (:func:`site_settings`).
    Nothing else is written, so the profile stays valid when the pipeline's defaults change.
    """
    truth = load_truth(truth_path(straight))
    site = site_settings(truth)
    base = settings_mod.with_changes(settings_mod.preset("default"), site)
    with_compass, _ = calibrate_compass(turn, "ellipsoid", base)
    fitted, _ = calibrate_step_length(straight, CALIBRATION_DISTANCE_M, with_compass)
    compass = with_compass.compass
    profile = {"mounting": site["mounting"],
               "compass": {"declination_deg": compass.declination_deg,
                           "hard_iron_uT": list(compass.hard_iron_uT),
                           "soft_iron": [list(r) for r in compass.soft_iron]},
               "step_length": {"k": fitted.step_length.k},
               "tracking": site["tracking"]}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(profile_json(profile), encoding="utf-8")
    return profile


def profile_json(profile: dict[str, Any]) -> str:
    """A profile as JSON with one line per settings group (numbers to 6 decimals)."""
    def rounded(value: Any) -> Any:
        if isinstance(value, float):
            return round(value, 6)
        if isinstance(value, list):
            return [rounded(v) for v in value]
        if isinstance(value, dict):
            return {k: rounded(v) for k, v in value.items()}
        return value

    groups = [f' "{key}": {json.dumps(rounded(value))}' for key, value in profile.items()]
    return "{\n" + ",\n".join(groups) + "\n}\n"


def score_walk(recording: Path, profile: Path | None) -> Score:
    """Analyse a bundled walk as documented and score it against its truth."""
    truth = load_truth(truth_path(recording))
    base = settings_mod.load(profile) if profile else settings_mod.preset("default")
    used = settings_mod.with_changes(base, site_settings(truth))
    start, heading = start_of(truth)
    result = analyze(read_recording(recording), used, start=start, heading_deg=heading)
    return score(result, truth)


def write_recordings(repo: Path, fmt: str) -> list[tuple[Path, str]]:
    """Write every bundled recording, truth and profile; returns (path, about) pairs."""
    folder = repo / "recordings"
    (folder / "calibration").mkdir(parents=True, exist_ok=True)
    made: list[tuple[Path, str]] = []
    turn = _turn(folder, fmt)
    made.append((turn, "compass calibration: the board turned through 360° level, on its "
                 "side and on its end (fit with `pdr calibrate --compass`)"))
    for spec in _calibration_walks():
        straight = _walk(spec, folder / "calibration", fmt, bundled_in="calibration/")
        make_profile(turn, straight, folder / "profiles" / f"{spec.profile}.json")
        made.append((straight, spec.about))
    for spec in (*EXPERIMENTS, LONG_WALK):
        made.append((_walk(spec, folder, fmt, bundled_in=""), spec.about))
    return made


def _size(path: Path) -> int:
    """Bytes of a recording (a file, or a folder's files) and its truth."""
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) + (
        truth_path(path).stat().st_size if truth_path(path).exists() else 0)


def manifest(repo: Path, made: list[tuple[Path, str]], fmt: str) -> str:
    """The text of ``recordings/README.md``."""
    lines = ["# Demo recordings", "",
             "Simulated with the project's walk simulator (`backend/pdr/simulate`) on the "
             f"bundled map `maps/{CAMPUS}.json`, board `{DEMO_BOARD}`, fixed seeds. "
             "Regenerate all of them, byte for byte, with `python -m pdr.simulate.demo` "
             "(from the repository, in the venv).", "",
             f"Format: `{fmt}`. Each walk `<name>` has its ground truth beside it in "
             "`<name>.truth.json` (true positions, headings, step times and lengths, the "
             "magnetic anomaly per step and which steps were disturbed). `profiles/` holds "
             "the settings the pipeline's own calibrations fitted: hard/soft iron from "
             "`compass-calibration`, Weinberg's k from each walker's 40 m straight walk.", "",
             "| file | what | how it was made | size (with its truth) |", "|---|---|---|---|"]
    for path, about in made:
        rel = path.relative_to(repo / "recordings")
        if truth_path(path).exists() and path.stem != "compass-calibration":
            how = f"`{load_truth(truth_path(path)).made_by}`"
        else:
            how = "`pdr.simulate.turn.simulate_turn` via the demo command"
        lines.append(f"| `{rel}` | {about} | {how} | {_size(path) / 1e6:.2f} MB |")
    lines += ["", "`demo-synthetic-walk.csv` is not made by this command: a 90 s synthetic "
              "walk in the project's CSV (`pdr-csv`) without ground truth, from "
              "`pdr.synthetic.walk` (its `# made_by:` line has the call), which the tests "
              "and the server's bundled data use."]
    first = recording_file(repo / "recordings", EXPERIMENTS[0].name).name
    truth = load_truth(truth_path(repo / "recordings" / first))
    lines += ["", "Analyse a walk as the thesis did (known start and heading, calibrated "
              "compass, k fitted per walker and placement; the start is in the truth's "
              "`start`):", "", "```sh",
              f"pdr analyze recordings/{first} --settings recordings/profiles/"
              f"{EXPERIMENTS[0].profile}.json --start {truth.start.x:g},{truth.start.y:g} "
              f"--heading {truth.start.heading_deg:g}", "```", ""]
    return "\n".join(lines)


def table(repo: Path) -> list[str]:
    """Markdown rows: Table 4.2's columns and the detectors' rates for each experiment."""
    folder = repo / "recordings"
    rows = ["| exp. | walk | distance | estimated | distance error | max position error | "
            "max error rate | disturbed steps | rate detector: found / false alarms | "
            "m2 detector: found / false alarms |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, spec in enumerate(EXPERIMENTS, start=1):
        recording = recording_file(folder, spec.name)
        result = score_walk(recording, folder / "profiles" / f"{spec.profile}.json")
        t = result.table
        rows.append(
            f"| {i} | {spec.name} ({spec.person}, {spec.placement}) | {t['distance_m']:.1f} m | "
            f"{t['estimated_distance_m']:.1f} m | {100 * t['distance_error_rate']:.1f} % | "
            f"{t['max_position_error_m']:.1f} m | {100 * t['max_position_error_rate']:.1f} % | "
            f"{result.rate.disturbed} | {_rates(result.rate)} | {_rates(result.m2)} |")
    return rows


def disturbance_free_table(repo: Path, specs: Sequence[WalkSpec] = EXPERIMENTS) -> list[str]:
    """Markdown rows: the five experiments walked again (same walkers, seeds, board and
    route) on the campus without its disturbance zones, written to a temporary folder and
    scored as the bundled ones are: how the pipeline does in disturbance-free areas."""
    import tempfile

    clean = campus_map().model_copy(update={"disturbance_zones": ()})
    rows = ["| exp. | walk | distance error | max position error | max error rate | "
            "rate detector false alarms |", "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as folder:
        for spec in specs:
            out = _walk(spec, Path(folder), default_format(), site=clean)
            result = score_walk(out, repo / "recordings" / "profiles" / f"{spec.profile}.json")
            t = result.table
            rows.append(f"| {EXPERIMENTS.index(spec) + 1} | {spec.name} ({spec.person}, "
                        f"{spec.placement}) | "
                        f"{100 * t['distance_error_rate']:.1f} % | "
                        f"{t['max_position_error_m']:.1f} m | "
                        f"{100 * t['max_position_error_rate']:.1f} % | "
                        f"{_false_alarms(result.rate)} |")
    return rows


def recording_file(folder: Path, name: str) -> Path:
    """The bundled recording ``name`` in whichever format it was written."""
    for suffix in SUFFIXES.values():
        candidate = folder / f"{name}{suffix}"
        if candidate.is_file() if suffix else candidate.is_dir():  # no suffix: a folder
            return candidate
    raise FileNotFoundError(f"no recording {name!r} in {folder}")


def _rates(rates: Rates) -> str:
    found = "–" if not rates.disturbed else f"{100 * rates.detection_rate:.0f} %"
    return f"{found} / {_false_alarms(rates)}"


def _false_alarms(rates: Rates) -> str:
    return "–" if not rates.clean else f"{100 * rates.false_alarm_rate:.1f} %"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdr.simulate.demo",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repo", type=Path, default=REPO, help="repository to write into")
    parser.add_argument("--format", default=None, help="recording format (default: the "
                        "iNEMO log)")
    parser.add_argument("--table", action="store_true", help="only score the recordings")
    parser.add_argument("--disturbance-free", action="store_true",
                        help="score the experiments walked again without the campus's "
                        "disturbance zones (nothing is written)")
    args = parser.parse_args(argv)
    if args.disturbance_free:
        print("\n".join(disturbance_free_table(args.repo)))
        return 0
    if not args.table:
        fmt = args.format or default_format()
        write_maps(args.repo)
        made = write_recordings(args.repo, fmt)
        (args.repo / "recordings" / "README.md").write_text(manifest(args.repo, made, fmt),
                                                             encoding="utf-8")
        total = sum(_size(p) for p, _ in made)
        print(f"wrote {len(made)} recordings ({fmt}), {total / 1e6:.1f} MB with their truths")
    print("\n".join(table(args.repo)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
