"""Walkers: the body and gait parameters of one person, and the two walkers of the thesis.

A person walks at a nominal cadence and step length. Both scale together with the pace
(Grieve's relation: step length grows with cadence), so a step at pace ``s`` is
``s·step_length_m`` long and lasts ``1/(s·cadence_hz)`` seconds.

The pelvis rises and falls once per step. The inverted-pendulum (compass) gait gives a
vertical excursion of ``L²/(8 l)`` for a step of length ``L`` on legs of length ``l``;
knee flexion and pelvic tilt flatten it, which ``bounce`` (0-1) expresses, so the
excursion is ``h = bounce·L²/(8 l)`` and the vertical acceleration's fundamental has
amplitude ``(h/2)(2π f)²``. With ``L`` and ``f`` both proportional to the pace, the
acceleration swing grows as ``L⁴``: Weinberg's rule ``L = k (A_max − A_min)^(1/4)``
(eq. 2.1) holds for each person, with a ``k`` of their own (:func:`weinberg_k`).
"""

from __future__ import annotations

import math
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import PdrError
from ..jsonfile import JsonFileError, read_json


class PersonError(PdrError):
    """A person that is unknown or whose parameters are invalid."""


class Person(BaseModel):
    """One walker (SI units; angles in degrees)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(min_length=1, max_length=40)
    description: str = Field(default="", max_length=200)
    height_m: float = Field(ge=1.2, le=2.2, description="Body height (m).")
    leg_length_m: float = Field(ge=0.6, le=1.2, description="Hip joint above the floor (m).")
    cadence_hz: float = Field(ge=1.2, le=2.6, description="Nominal steps per second.")
    step_length_m: float = Field(ge=0.35, le=1.1, description="Nominal step length (m).")
    bounce: float = Field(ge=0.2, le=1.0, description="Pelvis excursion / compass-gait one.")
    step_time_cv: float = Field(default=0.02, ge=0.0, le=0.1,
                                description="Step-to-step variation of duration.")
    step_length_cv: float = Field(default=0.025, ge=0.0, le=0.1,
                                  description="Step-to-step variation of length.")
    pace_drift: float = Field(default=0.025, ge=0.0, le=0.15,
                              description="Slow variation of the pace (standard deviation).")
    asymmetry: float = Field(default=0.03, ge=0.0, le=0.2,
                             description="Left/right difference of step length and swing.")
    turn_radius_m: float = Field(default=0.7, ge=0.2, le=3.0,
                                 description="Radius of a 90° corner; sharper turns are tighter.")
    turn_slowdown: float = Field(default=0.15, ge=0.0, le=0.5,
                                 description="Pace lost in a 90° turn (fraction).")
    pelvis_yaw_deg: float = Field(default=4.5, ge=0.0, le=15.0,
                                  description="Pelvic rotation amplitude, once per stride.")
    pelvis_roll_deg: float = Field(default=2.5, ge=0.0, le=15.0,
                                   description="Pelvic obliquity amplitude, once per stride.")
    pelvis_pitch_deg: float = Field(default=1.5, ge=0.0, le=10.0,
                                    description="Pelvic tilt amplitude, once per step.")
    impact_g: float = Field(default=0.3, ge=0.0, le=3.0,
                            description="Heel-strike shock at the pelvis (g).")
    wander_m: float = Field(default=0.06, ge=0.0, le=0.5,
                            description="Sideways wander about the route (standard deviation).")

    @property
    def speed_mps(self) -> float:
        """Nominal walking speed (m/s)."""
        return self.cadence_hz * self.step_length_m

    def excursion_m(self, step_length_m: float) -> float:
        """Vertical excursion of the pelvis over a step of the given length (m)."""
        return self.bounce * step_length_m**2 / (8.0 * self.leg_length_m)

    def vertical_amplitude(self, step_length_m: float, step_hz: float) -> float:
        """Amplitude of the vertical acceleration's fundamental (m/s²): (h/2)(2πf)²."""
        return 0.5 * self.excursion_m(step_length_m) * (2.0 * math.pi * step_hz) ** 2


def weinberg_k(person: Person, swing_per_amplitude: float = 2.0) -> float:
    """The ``k`` of eq. 2.1 that this person's gait implies.

    ``swing_per_amplitude`` is ``(A_max − A_min)`` over the fundamental's amplitude: 2 for
    a pure sinusoid; a smoothed signal with harmonics gives somewhat more.
    """
    swing = swing_per_amplitude * person.vertical_amplitude(person.step_length_m,
                                                           person.cadence_hz)
    return float(person.step_length_m / swing**0.25)


#: The thesis's two walkers (section 4.3.2: "Man", "Woman"), with typical adult values.
PERSONS: dict[str, Person] = {
    "man": Person(name="man", description="experiments 1 and 5: 1.82 m, brisk",
                  height_m=1.82, leg_length_m=0.95, cadence_hz=1.85, step_length_m=0.76,
                  bounce=0.6, pelvis_yaw_deg=4.5, impact_g=0.35),
    "woman": Person(name="woman", description="experiments 2-4: 1.66 m, quicker steps",
                    height_m=1.66, leg_length_m=0.86, cadence_hz=1.95, step_length_m=0.66,
                    bounce=0.62, pelvis_yaw_deg=5.0, pelvis_roll_deg=3.0, impact_g=0.3,
                    turn_radius_m=0.6),
}


def load_person(spec: str) -> Person:
    """A person by preset name, or from a JSON file of :class:`Person` fields (all of them,
    or ``"base": NAME`` and the fields that differ from that preset person)."""
    if spec in PERSONS:
        return PERSONS[spec]
    path = Path(spec)
    if not path.suffix == ".json":
        raise PersonError(f"unknown person {spec!r}; choose one of {sorted(PERSONS)} or "
                          "give a JSON file of person parameters")
    try:
        data = read_json(path, "the person")
    except JsonFileError as error:
        raise PersonError(f"{spec}: {error}") from None
    if isinstance(data, dict) and "base" in data:  # some fields over a preset person
        base = data.pop("base")
        if base not in PERSONS:
            raise PersonError(f"{spec}: base {base!r} is no person; choose one of "
                              f"{sorted(PERSONS)}")
        data = {**PERSONS[base].model_dump(), **data}
    try:
        return Person.model_validate(data)
    except ValidationError as error:
        where = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in error.errors())
        raise PersonError(f"{spec}: invalid person: {where}") from None
