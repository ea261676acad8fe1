"""The vehicles and their control design: one module per vehicle with every physical number and its source
(vehicles/model.py says what a vehicle holds; profiles.py derives the controller's gains and limits from it by
the rules of design.py, with the loop analysis of loops.py).

A new vehicle is its module (vehicles/<name>.py defining VEHICLE) and its name in MODULES. vehicles/paper.py is the
paper's own profile (Section 4.1, Table 1), not a vehicle of the firmware.
"""
from __future__ import annotations

import importlib

from flatquat.vehicles.model import Vehicle

MODULES = ("crazyflie21", "cf21bl")   # the vehicle files, in the order of generated_c/fq_vehicles.h
DEFAULT = "crazyflie21"

REGISTRY: dict[str, Vehicle] = {}
for _name in MODULES:
    _v = importlib.import_module(f"flatquat.vehicles.{_name}").VEHICLE
    if _v.name != _name:
        raise ValueError(f"vehicles/{_name}.py defines the vehicle {_v.name!r}: the file is named after it")
    REGISTRY[_name] = _v


def get(name: str) -> Vehicle:
    """The vehicle `name` of REGISTRY (ValueError naming the known ones otherwise)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown vehicle {name!r}: one of {', '.join(REGISTRY)}") from None
