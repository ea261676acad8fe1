"""The vehicle files (vehicles/): every number has its source, the design holds its criteria for each vehicle, the
generated profiles are the design's, the app built for a vehicle holds that vehicle's numbers, and the vehicle
files agree with the firmware's platform_defaults_<platform>.h when a firmware tree is given."""
from __future__ import annotations

import dataclasses
import math
import subprocess

import numpy as np
import pytest

from flatquat import vehicles
from flatquat.codegen import bindings
from flatquat.codegen.types import PARAMS
from flatquat.sim import firmware
from flatquat.sim.params import VEHICLES, vehicle
from flatquat.vehicles import design, profiles
from flatquat.vehicles.model import Realism, Vehicle
from tooling import need, need_firmware_tree

PHYSICAL = ("mass", "J", "arm_length", "thrust_min", "thrust_max", "thrust2torque", "motor_lag", "motor_lag_worst",
            "drag")
ALL = list(vehicles.REGISTRY.values())
IDS = [v.name for v in ALL]


@pytest.mark.parametrize("v", ALL, ids=IDS)
def test_every_number_has_its_source(v):
    missing = [f for f in PHYSICAL if not v.sources.get(f)]
    if "realism" not in v.sources:
        missing += [f.name for f in dataclasses.fields(Realism) if not v.sources.get(f.name)]
    assert not missing, f"{v.name}: no source for {missing}"
    assert not set(v.sources) - set(PHYSICAL) - {f.name for f in dataclasses.fields(Realism)} - {"realism"}, \
        "a source for a field the vehicle does not have"


@pytest.mark.parametrize("v", ALL, ids=IDS)
def test_the_design_meets_its_criteria_for_each_vehicle(v):
    prof = profiles.profile(v)
    sp, sa = prof["pole_scales"]
    d = {**profiles.gains_at(sp, sa), "lead_tau": v.motor_lag}
    assert profiles.meets_criteria(d, v.motor_lag, v.motor_lag_worst)
    p = prof["params"]
    # the position loop may command what the motors give less the attitude loop's reserve, and that still carries
    # the vehicle at the tilt limit
    assert 0.0 < prof["thrust_reserve_frac"] < 0.5
    assert p["thrust_max"] == pytest.approx(4 * v.thrust_max * (1 - prof["thrust_reserve_frac"]))
    assert p["thrust_max"] * math.cos(p["tilt_max"]) == pytest.approx(v.mass * design.G)
    # the attitude integrator holds the worst steady torque at hover, within the torque limits
    auth = 2 * np.asarray(v.J) * np.asarray(p["ki_q"]) * np.asarray(p["int_q_max"])
    assert np.all(auth >= np.asarray(design.worst_torque(v=v))) and np.all(auth < np.asarray(p["torque_max"]))


def test_crazyflie21_is_the_crazyflie_profile_unchanged():
    """The rule for any vehicle gives crazyflie21 its gains of design() (bandwidth scales 1, 1)."""
    prof = profiles.profile(vehicles.get("crazyflie21"))
    assert prof["pole_scales"] == (1.0, 1.0)
    d = design.design()
    for k in ("kp_xi", "kd_xi", "ki_xi", "kp_q", "kd_q", "ki_q", "int_q_max", "int_xi_max", "thrust_max",
              "tilt_max", "dob_bw", "lead_tau"):
        assert prof["params"][k] == pytest.approx(d[k], rel=1e-12), k


def test_a_slower_vehicle_gets_slower_gains():
    """The bandwidth follows the motors: the same vehicle with 2.5 times slower motors gets lower gains that
    still meet the criteria (a test of the rule, not of one vehicle's numbers)."""
    cf = vehicles.get("crazyflie21")
    slow = cf.replace(name="slow", motor_lag=2.5 * cf.motor_lag, motor_lag_worst=2.5 * cf.motor_lag_worst)
    sp, sa = profiles.pole_scales(slow.motor_lag, slow.motor_lag_worst)
    assert sp * sa < 1.0
    assert profiles.profile(slow)["params"]["kp_xi"][0] < profiles.profile(cf)["params"]["kp_xi"][0]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_generated_profiles_are_the_designs(precision):
    ffi, lib = bindings.load(precision)
    dt = np.float64 if precision == "double" else np.float32
    assert lib.FQ_VEHICLE_COUNT == len(ALL)
    for i, v in enumerate(ALL):
        assert getattr(lib, f"FQ_VEHICLE_{v.name.upper()}") == i
        want = profiles.profile(v)["params"]
        got = lib.fq_vehicle_params[i]
        for f in PARAMS.fields:
            if not f.real:
                continue
            g = getattr(got, f.name)
            g = [g[k] for k in range(f.size)] if f.size > 1 else [g]
            w = want[f.name] if f.size > 1 else [want[f.name]]
            assert np.array_equal(np.asarray(g, dt), np.asarray(w, float).astype(dt)), (v.name, f.name)
        p = ffi.new("fqc_params_t *")
        lib.fqc_params_vehicle(p, lib.fq_vehicle_params[i])
        assert lib.fqc_params_valid(p) == 1
        assert p.rate_source == lib.FQC_RATES_ANALYTIC and p.int_q_frame == lib.FQC_INT_Q_BODY
    a, b = ffi.new("fqc_params_t *"), ffi.new("fqc_params_t *")
    lib.fqc_params_crazyflie(a)
    lib.fqc_params_vehicle(b, lib.fq_vehicle_params[lib.FQ_VEHICLE_CRAZYFLIE21])
    assert bytes(ffi.buffer(a)) == bytes(ffi.buffer(b))


@pytest.mark.parametrize("name", IDS)
def test_the_app_is_built_for_its_vehicle(name):
    """The app's parameters after its init on a vehicle: that vehicle's mass, gains and the limits its platform
    constants give (params_for_platform), as float."""
    v = vehicles.get(name)
    p = firmware.app_params(vehicle(name))
    f32 = np.float32
    assert p.mass == f32(v.mass)
    want = profiles.profile(v)
    assert p.kp_xi[0] == f32(want["params"]["kp_xi"][0]) and p.ki_q[2] == f32(want["params"]["ki_q"][2])
    tm = f32(4.0) * (f32(1.0) - f32(want["thrust_reserve_frac"])) * f32(v.thrust_max)
    assert p.thrust_max == tm
    assert p.torque_max[2] == f32(4.0) * f32(v.thrust2torque) * (f32(0.25) * f32(v.thrust_max))
    assert p.lead_tau == f32(v.motor_lag)
    firmware.app_params(vehicle("crazyflie21"))          # back to the default platform for the other tests


def test_the_registry_is_the_vehicle_files():
    """Each name of MODULES is a vehicle file of that name; every one is a --vehicle of the simulation."""
    from pathlib import Path
    files = {p.stem for p in Path(vehicles.__file__).parent.glob("*.py")} - {"__init__", "model", "design", "loops", "profiles",
                                                                        "paper"}
    assert list(vehicles.REGISTRY) == list(vehicles.MODULES) and set(vehicles.MODULES) == files
    assert vehicles.DEFAULT in vehicles.REGISTRY
    for n, v in vehicles.REGISTRY.items():
        assert isinstance(v, Vehicle) and v.name == n
        assert n in VEHICLES and VEHICLES[n].body == n
    with pytest.raises(ValueError, match="unknown vehicle 'no-such-vehicle': one of " + ", ".join(vehicles.MODULES)):
        vehicles.get("no-such-vehicle")


# -- against a firmware tree ---------------------------------------------------------------------------------------
PROBE = r"""
#include <stdio.h>
#include "platform_defaults.h"
int main(void) {
  printf("%.9g %.9g %.9g %.9g %.9g\n", (double)CF_MASS, (double)ARM_LENGTH, (double)THRUST_MIN, (double)THRUST_MAX,
         (double)THRUST2TORQUE);
  return 0;
}
"""


@pytest.mark.firmware
@pytest.mark.parametrize("v", ALL, ids=IDS)
def test_the_vehicle_file_is_the_firmwares_platform(v, tmp_path):
    """platform_defaults_<platform>.h of the tree (with the defconfig's battery compensation, as cf2_defconfig
    and cf21bl_defconfig build it) gives the vehicle file's CF_MASS, ARM_LENGTH, THRUST_MIN, THRUST_MAX and
    THRUST2TORQUE."""
    base = need_firmware_tree()
    cc = need("gcc")
    (tmp_path / "autoconf.h").write_text(f"#define CONFIG_PLATFORM_{v.platform} 1\n"
                                         "#define CONFIG_ENABLE_THRUST_BAT_COMPENSATED 1\n"
                                         "#define CONFIG_CRAZYFLIE_21_PLUS 1\n"
                                         "#define CONFIG_THRUST_BAT_COMPENSATION_MAX_THRUST 200\n")
    (tmp_path / "probe.c").write_text(PROBE)
    assert (base / "configs" / v.defconfig).is_file(), f"{v.defconfig} not in the tree"
    subprocess.run([cc, "-I", str(tmp_path), "-I", str(base / "src" / "platform" / "interface"), "-o",
                    str(tmp_path / "probe"), str(tmp_path / "probe.c")], check=True, capture_output=True)
    got = [float(x) for x in subprocess.run([str(tmp_path / "probe")], capture_output=True, text=True,
                                            check=True).stdout.split()]
    want = [v.mass, v.arm_length, v.thrust_min, v.thrust_max, v.thrust2torque]
    assert np.array_equal(np.float32(got), np.float32(want)), dict(zip(
        ("CF_MASS", "ARM_LENGTH", "THRUST_MIN", "THRUST_MAX", "THRUST2TORQUE"), zip(got, want)))


def test_every_flight_builds_the_app_for_its_own_vehicle():
    """The simulation's app build takes its platform per flight (a setting of the process): a flight on cf21bl
    leaves it on cf21bl, and the next flight of crazyflie21, here the sim-server's vehicle, builds it back."""
    from flatquat.crazyflie.simserver.vehicle import Vehicle as ServerVehicle
    cf21bl = firmware.app_params(vehicle("cf21bl"))
    assert cf21bl.mass == np.float32(vehicles.get("cf21bl").mass)
    ServerVehicle("ideal")
    assert firmware.app_params().mass == np.float32(vehicles.get("crazyflie21").mass)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_paper_profile_is_vehicles_paper(precision):
    """fqc_params_paper is the generated fq_profile_paper (vehicles/paper.py: Section 4.1, Table 1) with the paper's
    options; the simulation's paper plant has the same mass and inertia."""
    from flatquat.sim.params import paper_plant
    from flatquat.vehicles import paper
    ffi, lib = bindings.load(precision)
    dt = np.float64 if precision == "double" else np.float32
    p = ffi.new("fqc_params_t *")
    lib.fqc_params_paper(p)
    for f in PARAMS.fields:
        if f.real:
            g = getattr(p, f.name)
            g = [g[k] for k in range(f.size)] if f.size > 1 else [g]
            w = paper.PROFILE[f.name] if f.size > 1 else [paper.PROFILE[f.name]]
            assert np.array_equal(np.asarray(g, dt), np.asarray(w, float).astype(dt)), f.name
    assert (p.rate_source, p.q3_source, p.extrapolate, p.int_q_frame) == (
        lib.FQC_RATES_NUMERICAL, lib.FQC_Q3_DIRECT, 0, lib.FQC_INT_Q_CHART)
    pp = paper_plant()
    assert pp.mass == paper.MASS and pp.J == tuple(paper.J)


# The firmware's platforms that have no vehicle file (the app's build stops with #error there): not quadrotors
# with the Crazyflie's power distribution and motors, or without a published model to give one.
NO_VEHICLE = {"bolt": "the Crazyflie Bolt (platform_bolt.c): a flight controller for a frame of the user's, no "
                      "fixed mass, inertia or motors",
              "tag": "the Roadrunner (platform_tag.c): a positioning board, not a vehicle",
              "flapper": "a flapping-wing vehicle, not the X quadrotor the power distribution and design assume"}


@pytest.mark.firmware
def test_every_platform_of_the_firmware_has_a_vehicle_or_a_reason():
    base = need_firmware_tree()
    platforms = {p.stem.removeprefix("platform_defaults_")
                 for p in (base / "src" / "platform" / "interface").glob("platform_defaults_*.h")}
    covered = {v.platform.lower() for v in ALL}
    assert covered <= platforms, f"vehicle files for platforms the firmware lacks: {covered - platforms}"
    missing = platforms - covered - set(NO_VEHICLE)
    assert not missing, f"firmware platforms without a vehicle file and without a reason here: {missing}"
