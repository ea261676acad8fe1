"""The checks before a flight know what the app knows (trajectories/checks.py `check_flight`): on the firmware path
they hold the trajectory to the vehicle as it flies (its actual mass, its CG offset, a motor fault) and to the app's
own limits (its total-thrust cap and tilt limit, read from the app as it initialises on that vehicle), and they
warn before take-off with the margin; --strict refuses the flight."""
from __future__ import annotations

import re

from flatquat import cli
from flatquat.sim import firmware
from flatquat.sim.params import vehicle
from flatquat.sim.simulation import SimOptions
from flatquat.trajectories.checks import check_flight

FIG8 = ["--profile", "crazyflie", "--loop", "firmware", "--scenario", "figure8", "--period", "4"]


def _opts(**kw):
    base = dict(scenario="figure8", period=4.0, profile="crazyflie", vehicle="crazyflie21")
    base.update(kw)
    return SimOptions(**base)


def test_the_app_limits_are_the_apps_own():
    """The cap and tilt limit are those of the app's fqc_params_t on each vehicle (not a copy): crazyflie21 and
    cf21bl differ, as their THRUST_MAX and reserves do."""
    a, b = firmware.app_limits(vehicle("crazyflie21")), firmware.app_limits(vehicle("cf21bl"))
    p = firmware.app_params(vehicle("crazyflie21"))
    assert a.thrust_max_N == float(p.thrust_max) and a.tilt_max_rad == float(p.tilt_max)
    assert 0.3 < a.thrust_max_N < 4 * 0.12 and b.thrust_max_N > a.thrust_max_N
    assert abs(firmware.app_limits(vehicle("crazyflie21"), (("mass", 0.035),)).mass_kg - 0.035) < 1e-7   # PARAM


def test_a_payload_the_app_cannot_lift_on_the_path_is_warned_with_the_margin():
    """Figure-eight T = 4 s: at the nominal mass within the app's cap; with +35 % mass the thrust it needs is over
    the app's cap, and the warning gives both numbers."""
    assert not [w for w in check_flight(_opts()).warnings if "for the app" in w]
    w = [w for w in check_flight(_opts(mass_scale=1.35)).warnings if "for the app" in w]
    assert len(w) == 1, w
    need, cap = map(float, re.search(r"needs up to ([0-9.]+) N .* allows ([0-9.]+) N", w[0]).groups())
    assert need > cap and abs(cap - firmware.app_limits(vehicle("crazyflie21")).thrust_max_N) < 1e-3


def test_a_motor_too_weak_for_the_hover_is_warned_and_strict_refuses(capsys):
    """A motor at 50 % from take-off cannot hold its share of the hover (the command would need 0.14 N of a
    0.12 N motor): warned before the flight, and --strict does not fly it (exit 1). At 70 % it can: no warning."""
    base = ["simulate", "--profile", "crazyflie", "--loop", "firmware", "--vehicle", "crazyflie21", "--scenario",
            "hover", "--duration", "1"]
    assert cli.main(base + ["--motor-fault", "1", "0.5", "0", "1000", "--strict"]) == 1
    err = capsys.readouterr().err
    assert "motor outside [0, THRUST_MAX" in err and "m1 at 50 %" in err and "not flown" in err
    assert cli.main(base + ["--motor-fault", "1", "0.7", "0", "1000"]) == 0
    assert "infeasible" not in capsys.readouterr().err


def test_simulate_warns_before_the_flight(capsys):
    rc = cli.main(["simulate", *FIG8, "--vehicle", "crazyflie21", "--set", "mass_scale=1.35", "--duration", "0.5",
                   "--strict"])
    err = capsys.readouterr().err
    assert rc == 1 and "infeasible for the app" in err and "not flown" in err


def _short_csv(path, duration: float):
    import numpy as np
    row = [duration] + [0.0] * 16 + [1.0] + [0.0] * 15          # hold (0, 0, 1) m, yaw 0
    np.savetxt(path, np.array([row]), delimiter=",")
    return path


def test_montecarlo_refuses_a_trajectory_that_ends_before_the_score_window(tmp_path, capsys):
    """A 1.5 s trajectory and flights scored from 2 s: refused in one line naming the file (an empty window would
    read as 0.00 mm, all finite)."""
    f = _short_csv(tmp_path / "short.csv", 1.5)
    assert cli.main(["montecarlo", "-n", "2", "--trajectory", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(f) in err and "no flight would be scored" in err


def test_montecarlo_prints_the_trajectory_warnings_of_simulate(capsys):
    """The campaign's nominal flight is checked as simulate checks it: the figure-eight T = 2 s is beyond the app's
    thrust cap and tilt limit, and says so before the flights."""
    assert cli.main(["montecarlo", "-n", "2", "--scenario", "figure8", "--period", "2", "--vehicle",
                     "crazyflie21"]) == 0
    err = capsys.readouterr().err
    assert "infeasible for the app" in err and "beyond the app's tilt limit" in err
