"""The project's own site: an office campus like ASCOM's in Göteborg (thesis, figure 4.5).

Three buildings on one floor, metres, map x to the east-north-east (true north lies 20°
clockwise from the map's +y):

- **A** (64 × 16 m): a long central corridor with offices on both sides, a lobby with a
  steel staircase, and the opening to the passage. Little steel near the corridor: the
  compass is trustworthy here, as the thesis found in its building A.
- **passage**: a 14 m glass bridge from A to B, with a steel fire door at B's end.
- **B** (40 × 16 m): a ring corridor around a core of lift shafts, a server room and
  steel floor plates by it.
- **C** (26 × 30 m), reached from B by a short passage: a ring corridor around an open
  hall whose steel columns stand by the corridor, every 6 m (the thesis's building C,
  where the compass-only track "gets out of the map just after a few meters").

The routes mirror the thesis's indoor experiments 1-5 (Table 4.2) with their distances,
plus a 40 m straight walk for fitting Weinberg's k and a long tour for replay.
Checkpoints stand where the existing system's short-range beacons would.
"""

from __future__ import annotations

from ..maps import (
    Building,
    Checkpoint,
    CircleZone,
    EarthField,
    Map,
    PolygonZone,
    Route,
    Wall,
    polyline_length,
)

Point = tuple[float, float]

NAME = "ascom-campus"
#: Image scale and the pixel of the map's origin.
METRES_PER_PIXEL = 0.1
ORIGIN_PX = (40.0, 600.0)
IMAGE_SIZE_PX = (1120, 640)

#: Table 4.2's distances (m) of experiments 1-5.
EXPERIMENT_DISTANCES_M = (91.0, 92.3, 105.6, 166.4, 193.0)


def _rectangle(x0: float, y0: float, x1: float, y1: float) -> tuple[Point, ...]:
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0))


def _line_with_doors(a: Point, b: Point, doors: list[tuple[float, float]]) -> list[Wall]:
    """A straight wall from a to b, broken by doors given as (from, to) distances along it."""
    length = ((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5
    ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
    cuts = [0.0] + [v for door in sorted(doors) for v in door] + [length]
    walls = []
    for start, stop in zip(cuts[::2], cuts[1::2], strict=True):
        if stop - start > 0.05:
            walls.append(Wall(points=((a[0] + ux * start, a[1] + uy * start),
                                      (a[0] + ux * stop, a[1] + uy * stop))))
    return walls


def _office_doors(start: float, stop: float, pitch: float = 4.0) -> list[tuple[float, float]]:
    """Doors (1 m) in the middle of every office of a row."""
    doors = []
    x = start
    while x + pitch <= stop + 1e-9:
        doors.append((x + pitch / 2 - 0.5 - start, x + pitch / 2 + 0.5 - start))
        x += pitch
    return doors


def _partitions(x_from: float, x_to: float, y0: float, y1: float,
                skip: list[tuple[float, float]]) -> list[Wall]:
    """Office partitions every 4 m between ``x_from`` and ``x_to``, except in ``skip``."""
    walls = []
    x = x_from
    while x <= x_to + 1e-9:
        if not any(lo <= x <= hi for lo, hi in skip):
            walls.append(Wall(points=((x, y0), (x, y1))))
        x += 4.0
    return walls


def _building_a() -> list[Wall]:
    walls = [Wall(kind="outer", points=((44.0, 16.0), (0.0, 16.0), (0.0, 0.0), (64.0, 0.0),
                                        (64.0, 16.0), (47.0, 16.0)))]
    walls += _line_with_doors((1.5, 6.8), (62.5, 6.8), _office_doors(1.5, 62.5))
    for x0, x1 in ((1.5, 30.0), (34.0, 44.0), (47.0, 62.5)):
        walls += _line_with_doors((x0, 9.2), (x1, 9.2), _office_doors(x0, x1))
    walls += [Wall(points=((1.5, 6.8), (1.5, 9.2))), Wall(points=((62.5, 6.8), (62.5, 9.2)))]
    walls += [Wall(points=((30.0, 9.2), (30.0, 16.0))), Wall(points=((34.0, 9.2), (34.0, 16.0))),
              Wall(points=((44.0, 9.2), (44.0, 16.0))), Wall(points=((47.0, 9.2), (47.0, 16.0)))]
    walls += _partitions(5.5, 61.5, 0.0, 6.8, [])
    walls += _partitions(5.5, 61.5, 9.2, 16.0, [(29.0, 35.0), (43.0, 48.0)])
    return walls


def _passages() -> list[Wall]:
    return [Wall(kind="glass", points=((44.0, 16.0), (44.0, 30.0))),
            Wall(kind="glass", points=((47.0, 16.0), (47.0, 30.0))),
            Wall(kind="glass", points=((70.0, 37.0), (78.0, 37.0))),
            Wall(kind="glass", points=((70.0, 39.0), (78.0, 39.0)))]


def _building_b() -> list[Wall]:
    walls = [Wall(kind="outer", points=((44.0, 30.0), (30.0, 30.0), (30.0, 46.0), (70.0, 46.0),
                                        (70.0, 39.0))),
             Wall(kind="outer", points=((70.0, 37.0), (70.0, 30.0), (47.0, 30.0)))]
    # the ring corridor's outer edge, open to the passage (south) and towards C (east)
    walls.append(Wall(points=((44.0, 33.0), (33.0, 33.0), (33.0, 43.0), (67.0, 43.0),
                              (67.0, 39.0))))
    walls.append(Wall(points=((67.0, 37.0), (67.0, 33.0), (47.0, 33.0))))
    walls += [Wall(points=((44.0, 30.0), (44.0, 33.0))), Wall(points=((47.0, 30.0), (47.0, 33.0))),
              Wall(points=((67.0, 37.0), (70.0, 37.0))), Wall(points=((67.0, 39.0), (70.0, 39.0)))]
    walls.append(Wall(points=_rectangle(35.0, 35.0, 65.0, 41.0)))  # the core
    walls += [Wall(points=((40.0, 35.0), (40.0, 41.0))), Wall(points=((45.0, 35.0), (45.0, 41.0))),
              Wall(points=((52.0, 35.0), (52.0, 41.0))), Wall(points=((58.0, 35.0), (58.0, 41.0)))]
    walls += _partitions(37.0, 65.0, 30.0, 33.0, [(43.0, 48.0)])
    walls += _partitions(37.0, 65.0, 43.0, 46.0, [])
    return walls


def _building_c() -> list[Wall]:
    walls = [Wall(kind="outer", points=((78.0, 39.0), (78.0, 56.0), (104.0, 56.0), (104.0, 26.0),
                                        (78.0, 26.0), (78.0, 37.0)))]
    walls.append(Wall(points=((80.0, 39.0), (80.0, 54.0), (102.0, 54.0), (102.0, 28.0),
                              (80.0, 28.0), (80.0, 37.0))))
    walls += [Wall(points=((78.0, 37.0), (80.0, 37.0))), Wall(points=((78.0, 39.0), (80.0, 39.0)))]
    walls += _partitions(84.0, 100.0, 26.0, 28.0, [])
    walls += _partitions(84.0, 100.0, 54.0, 56.0, [])
    return walls


def _zones() -> list[CircleZone | PolygonZone]:
    zones: list[CircleZone | PolygonZone] = [
        CircleZone(shape="circle", id="A-staircase", source="steel staircase in A's lobby",
                   center=(32.0, 13.0), radius_m=2.5, strength_uT=5.0),
        PolygonZone(shape="polygon", id="B-fire-door", source="steel fire door and its frame "
                    "at B's entrance", points=((44.0, 31.0), (47.0, 31.0), (47.0, 32.5),
                                               (44.0, 32.5)), strength_uT=8.0),
        CircleZone(shape="circle", id="B-lifts", source="lift shafts and machinery",
                   center=(42.5, 40.0), radius_m=2.2, strength_uT=12.0),
        PolygonZone(shape="polygon", id="B-server-floor",
                    source="steel floor plates and cable trays by the server room",
                    points=((51.0, 33.0), (59.0, 33.0), (59.0, 35.0), (51.0, 35.0)),
                    strength_uT=10.0),
    ]
    columns = [(82.6, y) for y in (35.0, 41.0, 47.0)] + \
        [(99.4, y) for y in (35.0, 41.0, 47.0)] + \
        [(x, 51.4) for x in (86.0, 91.0, 96.0)] + [(x, 30.6) for x in (86.0, 91.0, 96.0)]
    for i, center in enumerate(columns):
        zones.append(CircleZone(shape="circle", id=f"C-column-{i + 1}",
                                source="steel column of C's hall", center=center,
                                radius_m=1.6, strength_uT=9.0 + 3.0 * (i % 3)))
    return zones


def _checkpoints() -> list[Checkpoint]:
    points = {"A-west": (4.0, 8.0), "A-lobby": (32.0, 8.0), "A-passage": (45.5, 8.0),
              "A-east": (60.0, 8.0), "passage": (45.5, 23.0), "B-south": (45.5, 34.0),
              "B-southwest": (34.0, 34.0), "B-northwest": (34.0, 42.0),
              "B-northeast": (66.0, 42.0), "B-southeast": (66.0, 34.0),
              "B-east": (68.5, 38.0), "C-west": (81.0, 38.0), "C-northwest": (81.0, 53.0),
              "C-northeast": (101.0, 53.0), "C-southeast": (101.0, 29.0),
              "C-southwest": (81.0, 29.0), "calibration-spot": (25.0, 8.0)}
    return [Checkpoint(name=n, x=x, y=y) for n, (x, y) in points.items()]


def _with_length(points: list[Point], length_m: float) -> tuple[Point, ...]:
    """The polyline with its last segment stretched or cut so the whole is ``length_m`` long."""
    head = polyline_length(points[:-1])
    (ax, ay), (bx, by) = points[-2], points[-1]
    last = ((bx - ax) ** 2 + (by - ay) ** 2) ** 0.5
    scale = (length_m - head) / last
    end = (round(ax + (bx - ax) * scale, 6), round(ay + (by - ay) * scale, 6))
    return (*points[:-1], end)


_LAP = [(4.0, 8.0), (45.5, 8.0), (45.5, 34.0), (66.0, 34.0), (66.0, 38.0), (81.0, 38.0),
        (81.0, 53.0), (101.0, 53.0), (101.0, 29.0), (81.0, 29.0), (81.0, 38.0), (66.0, 38.0),
        (66.0, 42.0), (34.0, 42.0), (34.0, 34.0), (45.5, 34.0), (45.5, 8.0), (60.0, 8.0),
        (4.0, 8.0)]


def _routes() -> list[Route]:
    d1, d2, d3, d4, d5 = EXPERIMENT_DISTANCES_M
    exp = [
        ("exp1-building-b", "experiment 1: building B's ring corridor (man, waist)",
         [(45.5, 34.0), (66.0, 34.0), (66.0, 42.0), (34.0, 42.0), (34.0, 34.0), (56.5, 34.0)],
         d1),
        ("exp2-building-a", "experiment 2: building A's corridor and back (woman, pocket)",
         [(4.0, 8.0), (60.0, 8.0), (23.7, 8.0)], d2),
        ("exp3-building-c", "experiment 3: building C's ring corridor by the steel columns "
         "(woman, pocket)",
         [(81.0, 38.0), (81.0, 53.0), (101.0, 53.0), (101.0, 29.0), (81.0, 29.0), (81.0, 53.0),
          (83.6, 53.0)], d3),
        ("exp4-a-and-passage", "experiment 4: building A and the connecting passage of B "
         "(woman, waist)",
         [(4.0, 8.0), (45.5, 8.0), (45.5, 34.0), (56.0, 34.0), (45.5, 34.0), (45.5, 8.0),
          (60.0, 8.0), (22.6, 8.0)], d4),
        ("exp5-a-and-b", "experiment 5: buildings A and B (man, waist)",
         [(4.0, 8.0), (45.5, 8.0), (45.5, 34.0), (34.0, 34.0), (34.0, 42.0), (66.0, 42.0),
          (66.0, 34.0), (45.5, 34.0), (45.5, 8.0), (60.0, 8.0), (55.0, 8.0)], d5),
    ]
    routes = [Route(name=n, description=d, waypoints=_with_length(w, length))
              for n, d, w, length in exp]
    routes.append(Route(name="straight-40m", description="40 m straight along A's corridor, "
                        "for fitting Weinberg's k (thesis 3.1.2)",
                        waypoints=((10.0, 8.0), (50.0, 8.0))))
    tour = [*_LAP, *_LAP[1:], (60.0, 8.0), (4.0, 8.0), (30.0, 8.0)]
    routes.append(Route(name="tour", description="two laps of A, B and C, then A's corridor "
                        "again (about 860 m, over 10 minutes)", waypoints=tuple(tour)))
    return routes


def campus_map() -> Map:
    """The campus as a :class:`~pdr.maps.Map` (its image is drawn by :mod:`.mapdraw`)."""
    outlines = {"A": _rectangle(0.0, 0.0, 64.0, 16.0), "B": _rectangle(30.0, 30.0, 70.0, 46.0),
                "C": _rectangle(78.0, 26.0, 104.0, 56.0)}
    return Map(
        name=NAME, title="Office campus with buildings A, B and C (after the thesis's ASCOM "
        "site in Göteborg)", floor="2", image=f"{NAME}.svg", image_size_px=IMAGE_SIZE_PX,
        metres_per_pixel=METRES_PER_PIXEL, origin_px=ORIGIN_PX, north_deg=20.0,
        declination_deg=2.6, earth_field=EarthField(intensity_uT=50.8, inclination_deg=72.0),
        buildings=tuple(Building(name=n, outline=o[:-1]) for n, o in outlines.items()),
        walls=tuple(_building_a() + _passages() + _building_b() + _building_c()),
        disturbance_zones=tuple(_zones()), checkpoints=tuple(_checkpoints()),
        routes=tuple(_routes()))

