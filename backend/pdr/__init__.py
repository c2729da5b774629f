"""Pedestrian dead reckoning after Quiroga Garcia & Li (Chalmers, 2011).

The package is laid out the way data flows: ``formats`` read recordings into
``samples.Recording`` objects in SI units, ``pipeline`` turns samples into steps,
headings and positions, ``evaluate`` scores them against ground truth, and
``cli`` is the ``pdr`` command.
"""

__version__ = "0.1.0"
