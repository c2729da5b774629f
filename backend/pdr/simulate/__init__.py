"""The walk simulator: a person walking a map's route with an iNEMO board, as the board logs it.

One module per concept, in the order data flows through them:

- :mod:`.person` walkers (cadence, step length, the pendulum that makes Weinberg's k);
- :mod:`.route` the path a walker takes along a route (rounded corners, U-turns, wander);
- :mod:`.schedule` when each step happens and how long it is;
- :mod:`.gait` pelvis and thigh motion per step, heel-strike shocks;
- :mod:`.placement` waist and pocket placements, the device's tilt and wobble;
- :mod:`.kinematics` the device's specific force and angular rate;
- :mod:`.magnetic` the Earth's field and the local fields of the map's steel;
- :mod:`.sensors` the iNEMO V2: rates, ranges, noise, bias drift, iron, quantisation;
- :mod:`.simulator` all of the above for one walk; :mod:`.turn` a compass-calibration turn;
- :mod:`.truth` the ground-truth JSON; :mod:`.writer` recording and truth files;
- :mod:`.score` an analysis scored against the truth (Table 4.2, detector rates);
- :mod:`.campus`, :mod:`.mapdraw`, :mod:`.demo` the bundled map and recordings;
  :mod:`.cli` the ``pdr simulate`` command.
"""

from __future__ import annotations

from .person import PERSONS, Person, load_person
from .placement import PLACEMENTS, Placement
from .score import Score, score, site_settings, start_of
from .sensors import Board, make_board
from .simulator import Simulation, simulate
from .truth import GroundTruth, load_truth, truth_path
from .turn import simulate_turn
from .writer import available_formats, write_walk

__all__ = ["PERSONS", "PLACEMENTS", "Board", "GroundTruth", "Person", "Placement", "Score",
           "Simulation", "available_formats", "load_person", "load_truth", "make_board",
           "score", "simulate", "simulate_turn", "site_settings", "start_of", "truth_path",
           "write_walk"]
