"""Real cflib against `flatquat sim-server` (a server process on a free loopback port, faster than real time):
connect, both TOCs and cflib's TOC cache, a parameter set and read back, the figure-eight uploaded and flown
onboard (RMS within 10 % of `flatquat simulate` on the same vehicle and seed), the paper scenario flown offboard
with 10 ms of link latency, a trajectory that does not fit refused, and the client disappearing mid-flight
(motors off within the watchdog's time)."""
from __future__ import annotations

import logging
import math
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import cflib.crtp
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

from simserver_process import free_port as _free_port, server

from flatquat import cli
from flatquat.crazyflie import groundstation as cfly

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def figure8_csv(tmp_path_factory):
    """The figure-eight T = 4 s as the Crazyflie's 31 degree-7 pieces (flatquat simulate --write-trajectory)."""
    from flatquat.cli import simulate_main
    path = tmp_path_factory.mktemp("traj") / "figure8.csv"
    assert simulate_main(["--scenario", "figure8", "--period", "4", "--profile", "crazyflie",
                          "--write-trajectory", str(path)]) == 0
    return path


def test_connect_both_tocs_cache_and_a_parameter_read_back(tmp_path, caplog):
    cache = tmp_path / "cache"
    cache.mkdir()
    cflib.crtp.init_drivers()
    with server("--speed", "2") as srv:
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(cache))) as scf:
            cf = scf.cf
            ptoc, ltoc = cf.param.toc.toc, cf.log.toc.toc
            assert {"KpXi_x", "dobBw", "mass"} <= set(ptoc["ctrlFq"])
            assert {"controller"} <= set(ptoc["stabilizer"]) and "enHighLevel" in ptoc["commander"]
            assert {"x", "y", "z", "qw"} <= set(ltoc["stateEstimate"]) and "vbat" in ltoc["pm"]
            assert {"errX", "thrust", "status", "qr0"} <= set(ltoc["ctrlFq"])
            n_par, n_log = (sum(len(g) for g in t.values()) for t in (ptoc, ltoc))
            assert cf.platform.get_protocol_version() == 12
            cf.param.set_value("ctrlFq.dobBw", 12.5)
            time.sleep(0.2)
            got = threading.Event()
            vals = []
            cf.param.add_update_callback(group="ctrlFq", name="dobBw",
                                         cb=lambda name, value: (vals.append(float(value)), got.set()))
            cf.param.request_param_update("ctrlFq.dobBw")                # read from the vehicle again
            assert got.wait(2.0) and vals[-1] == 12.5
        assert len(list(cache.glob("*.json"))) == 2                       # one per TOC, named by its CRC
        caplog.set_level(logging.INFO, logger="cflib.crazyflie.toc")
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(cache))) as scf:
            cf = scf.cf
            assert sum("found in cache" in r.getMessage() for r in caplog.records) == 2
            assert sum(len(g) for g in cf.param.toc.toc.values()) == n_par
            assert sum(len(g) for g in cf.log.toc.toc.values()) == n_log
            assert float(cf.param.get_value("ctrlFq.dobBw")) == 12.5           # still set on the vehicle


def test_fly_onboard_figure_eight_within_10_percent_of_simulate(tmp_path, figure8_csv):
    """Two flights on one vehicle (the emergency-stop watchdog left alone, so it does not lock between them; the
    second also shows the high-level commander taking over again after the zero setpoint cflib's close_link
    sends): each starts at another tick of the vehicle's noise, which moves a flight's RMS by about 5 %; their
    mean is held within 10 % of `flatquat simulate` of the same file on the same vehicle and seed."""
    from flatquat.sim.simulation import SimOptions, simulate
    _, m = simulate(SimOptions(trajectory=str(figure8_csv), profile="crazyflie", vehicle="crazyflie21", seed=0,
                               log_every=None))
    ref = m["rms_pos_err_norm_m"]
    flights = []
    with server("--speed", "4", "--seed", "0") as srv:
        for i in range(2):
            o = cfly.FlyOptions(uri=srv.uri, trajectory=str(figure8_csv), cache=str(tmp_path), deadman=False,
                                state_timeout=2.0, csv_path=str(tmp_path / f"on{i}.csv"))
            r = cfly.fly(o, out=lambda s: None)
            assert r.source == "simulator truth" and r.window_ms[1] - r.window_ms[0] == 16000
            flights.append(r.rms_pos_err_norm_m)
        srv.wait_line(r"motors off \(ok")                                  # landed, then the null setpoint
    mean = sum(flights) / 2
    print(f"onboard figure-eight: {', '.join(f'{1e3 * x:.2f}' for x in flights)} mm (mean {1e3 * mean:.2f}), "
          f"flatquat simulate {1e3 * ref:.2f} mm")
    assert abs(mean - ref) <= 0.10 * ref
    assert all(abs(x - ref) <= 0.2 * ref for x in flights)
    rows = (tmp_path / "on0.csv").read_text().splitlines()
    assert rows[0].startswith("t_ms,") and len(rows) > 1500                  # 100 Hz over the ~22 s flight


def test_fly_offboard_paper_scenario_with_10_ms_latency_beside_onboard(tmp_path):
    """The paper's Section 4.3 set-up on the simulated vehicle: the paper scenario (no pushes) flown offboard at
    100 Hz with 10 ms of link latency each way, and the same scenario's pieces flown onboard; both errors
    reported side by side."""
    from flatquat.cli import simulate_main
    pieces = tmp_path / "paper.csv"
    assert simulate_main(["--scenario", "paper", "--profile", "crazyflie", "--pushes", "off", "--write-trajectory",
                          str(pieces)]) == 0
    with server("--speed", "3", "--start", "1.8", "2.27", "--latency-ms", "10") as srv:
        off = cfly.fly(cfly.FlyOptions(uri=srv.uri, onboard=False, scenario="paper", cache=str(tmp_path),
                                       state_timeout=2.0, csv_path=str(tmp_path / "off.csv")), out=lambda s: None)
        srv.wait_line(r"motors off")
    with server("--speed", "3", "--start", "1.8", "2.27") as srv:
        on = cfly.fly(cfly.FlyOptions(uri=srv.uri, trajectory=str(pieces), cache=str(tmp_path), state_timeout=2.0),
                      out=lambda s: None)
    print(f"paper scenario: onboard {1e3 * on.rms_pos_err_norm_m:.2f} mm; offboard, 100 Hz, 10 ms latency each "
          f"way, {1e3 * off.rms_pos_err_norm_m:.2f} mm")
    for r in (on, off):
        assert r.source == "simulator truth" and r.window_ms[1] - r.window_ms[0] == 20000
        assert r.rms_pos_err_norm_m < 0.02 and max(r.max_pos_err_m) < 0.05
    z = [row.get("sim.z") for row in off.rows if row.get("sim.z") is not None]
    assert max(z) > 1.1 and z[-1] < 0.02                                     # flew the 1.2 m hover, landed


def test_the_papers_experiment_on_loco_positioning_offboard_beside_onboard(tmp_path):
    """The paper's experiment as it was flown (Section 4.3): Loco Positioning two-way ranging (the sim-server's
    vehicle with the filter's fitted Loco TWR error, --set estimate=lps-twr), the position law offboard at the
    state's 100 Hz, beside the app flying the same pieces onboard: both stable and landed, the offboard error
    within 1.5 times the onboard one (measured 231 and 234 mm, seed 0; the estimate's own error is about that
    size)."""
    from flatquat.cli import simulate_main
    pieces = tmp_path / "paper.csv"
    assert simulate_main(["--scenario", "paper", "--profile", "crazyflie", "--pushes", "off", "--write-trajectory",
                          str(pieces)]) == 0
    lps = ("--speed", "3", "--start", "1.8", "2.27", "--set", "estimate=lps-twr")
    with server(*lps) as srv:
        off = cfly.fly(cfly.FlyOptions(uri=srv.uri, onboard=False, scenario="paper", cache=str(tmp_path),
                                       state_timeout=2.0), out=lambda s: None)
        srv.wait_line(r"motors off")
    with server(*lps) as srv:
        on = cfly.fly(cfly.FlyOptions(uri=srv.uri, trajectory=str(pieces), cache=str(tmp_path), state_timeout=2.0),
                      out=lambda s: None)
        srv.wait_line(r"motors off")
    print(f"paper scenario on Loco TWR: onboard {1e3 * on.rms_pos_err_norm_m:.1f} mm; offboard "
          f"{1e3 * off.rms_pos_err_norm_m:.1f} mm")
    for r in (on, off):
        assert r.source == "simulator truth" and r.rms_pos_err_norm_m < 0.5
        assert max(row.get("sim.z") or 0.0 for row in r.rows) > 0.8                 # flew the 1.2 m hover
    # the offboard descent stops its motors where the estimate says the ground is: 0.15 m above it in truth, Loco's
    # vertical error (the fitted model's z bias is 0.19 m), then the motors-off line above
    z = [row.get("sim.z") for row in off.rows if row.get("sim.z") is not None]
    assert z[-1] < 0.3
    assert off.rms_pos_err_norm_m < 1.5 * on.rms_pos_err_norm_m


@pytest.mark.firmware
def test_the_papers_experiment_offboard_with_the_firmwares_filter_on_the_papers_anchors(bindings, tmp_path):
    """`flatquat sim-server --positioning lps-twr:paper6 --bindings DIR`: the firmware's own filter fed by Loco TWR on
    the paper's 6 anchors makes the state the app and the log read; the position law offboard through cflib flies
    the paper's scenario within 1.5 times the app's onboard flight of the same case (studies/paper_experiment.py;
    measured 280-310 mm in four flights and 261 mm, seed 0), and kalman.varPX is the filter's own covariance. In real
    time (--speed 1): at 3 times it the ground station's 100 Hz loop in Python needs 300 Hz of the wall clock, and
    its late setpoints spread the offboard error over 272-686 mm in eight flights, which is the link's timing, not
    the law."""
    from cflib.crazyflie.log import LogConfig
    from cflib.crazyflie.syncLogger import SyncLogger
    from flatquat.studies import paper_experiment
    onboard = paper_experiment.experiment(str(bindings), pushes=False)[1][1]["rms_pos_err_norm_m"]
    args = ("--speed", "1", "--start", "1.8", "2.27", "--positioning", "lps-twr:paper6", "--bindings", str(bindings))
    with server(*args) as srv:
        cflib.crtp.init_drivers()
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(tmp_path))) as scf:
            lc = LogConfig("v", 100)
            lc.add_variable("kalman.varPX", "float")
            with SyncLogger(scf, lc) as logger:       # a second of the vehicle's clock: the filter's first
                first = None                            # covariance is kalman_core.c's initial 100 m std
                for ts, data, _ in logger:
                    first = ts if first is None else first
                    if ts - first >= 1000:
                        var = data["kalman.varPX"]
                        break
        off = cfly.fly(cfly.FlyOptions(uri=srv.uri, onboard=False, scenario="paper", cache=str(tmp_path),
                                       state_timeout=2.0), out=lambda s: None)
        srv.wait_line(r"motors off")
    print(f"paper scenario, the filter on Loco TWR, 6 anchors: offboard {1e3 * off.rms_pos_err_norm_m:.1f} mm, onboard "
          f"{1e3 * onboard:.1f} mm; kalman.varPX at rest {var:.3g} m^2")
    assert 0.0 < var < 1.0 and var != 0.001 ** 2
    assert off.source == "simulator truth" and off.rms_pos_err_norm_m < 1.5 * onboard


def test_the_console_as_cflib_reads_it(tmp_path):
    """cflib's Console (cf.console.receivedChar): the boot lines, then the supervisor's when the script disarms and
    arms, and the server's warning about a parameter the app rejects."""
    text = []
    cflib.crtp.init_drivers()
    with server() as srv:
        cf = Crazyflie(rw_cache=str(tmp_path))
        cf.console.receivedChar.add_callback(text.append)
        with SyncCrazyflie(srv.uri, cf=cf) as scf:
            scf.cf.supervisor.send_arming_request(False)
            scf.cf.supervisor.send_arming_request(True)
            scf.cf.param.set_value("ctrlFq.mass", -1.0)
            t0 = time.monotonic()
            while "rejects" not in "".join(text) and time.monotonic() - t0 < 10:
                time.sleep(0.05)
    out = "".join(text)
    assert out.startswith("SYS: ----------------------------\nSYS: Crazyflie 2.1 is up and running!\n"), out
    assert out.index("SUP: Disarming\n") < out.index("SUP: Ready to fly\n") < out.index(
        "SIM: ctrlFq.mass: the app rejects the parameter set"), out


def test_a_trajectory_that_does_not_fit_is_refused(tmp_path, figure8_csv):
    lines = figure8_csv.read_text().splitlines()
    big = tmp_path / "big.csv"
    big.write_text("\n".join(lines + lines[-1:]) + "\n")                   # 32 pieces: 4224 bytes > 4096
    with server("--speed", "2") as srv:
        with pytest.raises(cfly.FlyError, match=r"32 pieces \(4224 bytes\).*4096 bytes \(31 pieces\)"):
            cfly.fly(cfly.FlyOptions(uri=srv.uri, trajectory=str(big), cache=str(tmp_path), force=True),
                     out=lambda s: None)          # (the repeated piece jumps: forced past the checks to the memory)
        assert not any("motors on" in line for line in srv.lines)           # nothing flown
        # the vehicle itself refuses the write past its memory (cflib's write-failed callback)
        from cflib.crazyflie.mem import Poly4D
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(tmp_path))) as scf:
            mem = scf.cf.mem.get_mems(cfly.MEM_TYPE_TRAJ)[0]
            mem.trajectory = [Poly4D(1.0, *(Poly4D.Poly([0.0] * 8) for _ in range(4))) for _ in range(32)]
            done, result = threading.Event(), []
            mem.write_data(lambda *a: (result.append("ok"), done.set()),
                           write_failed_cb=lambda *a: (result.append("failed"), done.set()))
            assert done.wait(10.0) and result == ["failed"]


@pytest.mark.parametrize("mode,watchdog_s,reason", [("onboard", 1.0, "locked"),
                                                     ("offboard", 2.0, "watchdog-shutdown")])
def test_client_disappears_mid_flight_motors_off_within_the_watchdog(tmp_path, figure8_csv, mode, watchdog_s,
                                                                     reason):
    """The flying client is killed (SIGKILL) in the air: onboard the supervisor's emergency-stop watchdog (1000
    ms since its last notification), offboard the commander watchdog (level after 500 ms, motors off after 2000
    ms since the last setpoint) stop the motors."""
    args = ["--onboard", "--trajectory", str(figure8_csv)] if mode == "onboard" else ["--offboard", "--scenario",
                                                                                    "figure8"]
    with server("--speed", "2") as srv:
        child = subprocess.Popen([sys.executable, "-m", "flatquat.cli", "fly", "--uri", srv.uri, "--cache",
                                  str(tmp_path), "--state-timeout", "2", *args],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            m = srv.wait_line(r"t=([0-9.]+) s: motors on", timeout=60)
            t_on = float(m.group(1))
            time.sleep(3.0)                                                 # ~6 s of the vehicle: in the air
            assert child.poll() is None
            child.send_signal(signal.SIGKILL)
            child.wait(5)
        finally:
            if child.poll() is None:
                child.kill()
        m = srv.wait_line(r"t=([0-9.]+) s: motors off \(([a-z-]+), z=([-0-9.]+) m[^;]*; last packet from the client at "
                          r"t=([0-9.]+) s\)", timeout=30)
        t_off, why, z, t_last = float(m.group(1)), m.group(2), float(m.group(3)), float(m.group(4))
    print(f"{mode}: client gone at t={t_last:.3f} s, motors off at t={t_off:.3f} s ({why}, z {z:.2f} m)")
    assert t_last > t_on + 3.0 and z > 0.3                                  # killed in the air
    assert why == reason
    assert 0.0 < t_off - t_last <= watchdog_s + 0.0205     # within the watchdog (+ the 10 ms steps it is seen on)


def _fly_cli(capsys, *argv):
    """flatquat fly in this process; a 2 s state timeout (the default 0.5 s is for a radio link, not for a test
    process sharing a loaded CPU with the server)."""
    rc = cli.main(["fly", *argv, "--state-timeout", "2"])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_fly_refusals_are_one_line_and_fly_nothing(tmp_path, capsys, figure8_csv):
    rc, _, err = _fly_cli(capsys, "--onboard")
    assert rc == 2 and err.strip() == "flatquat: error: --onboard needs --trajectory FILE.csv (the pieces to upload)"
    rc, _, err = _fly_cli(capsys, "--offboard", "--scenario", "hover", "--rate", "2")   # the commander's watchdog
    assert rc == 2 and err.startswith("flatquat: error: --rate: offboard") and "more than 2 Hz" in err, err
    rc, _, err = _fly_cli(capsys, "--trajectory", str(tmp_path / "none.csv"))
    assert rc == 2 and err.startswith("flatquat: error: ") and "none.csv" in err and err.count("\n") == 1
    rc, _, err = _fly_cli(capsys, "--geofence", "0", "0", "0", "0", "1", "1", "--trajectory", str(figure8_csv))
    assert rc == 2 and "--geofence" in err
    port = _free_port()
    rc, _, err = _fly_cli(capsys, "--uri", f"udp://127.0.0.1:{port}", "--trajectory", str(figure8_csv),
                          "--connect-timeout", "1", "--cache", str(tmp_path))
    assert rc == 2 and err.startswith(f"flatquat: error: udp://127.0.0.1:{port}: cannot connect")
    with server("--speed", "2", "--vbat", "3.3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path))
        assert rc == 2 and "battery 3.30 V is below --min-vbat 3.6 V: not taking off" in err
    assert not any("motors on" in line for line in srv.lines)
    with server("--speed", "3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path), "--geofence", "-0.5", "-0.5", "0", "0.5", "0.5", "2")
        assert rc == 2 and "leaves the --geofence" in err
        assert not any("motors on" in line for line in srv.lines)
        # fly once (the emergency-stop watchdog locks the vehicle after it), then the next flight is refused
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path), "--time-scale", "0.8", "--csv", str(tmp_path / "f.csv"))
        assert rc == 0 and "onboard: RMS position error" in out
        assert re.search(r"onboard: stages at the motors: the yaw gave way [0-9.]+ % of the logged samples", out), out
        # what the app learnt, logged from the vehicle (ctrlFq.mass, eta1..eta4): the simulated crazyflie21's mass
        est = re.search(r"onboard: the app's estimates at the end: mass ([0-9.]+) g, motor effectiveness M1..M4 "
                        r"([0-9.]+)/([0-9.]+)/([0-9.]+)/([0-9.]+)", out)
        assert est, out
        assert 25.0 < float(est.group(1)) < 33.0 and all(0.7 < float(est.group(i)) < 1.3 for i in range(2, 6))
        srv.wait_line(r"emergency stop \(emergency-stop watchdog expired\)")
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path))
        assert rc == 2 and "the vehicle is locked" in err


@pytest.mark.parametrize("mode", ["onboard", "offboard"])
def test_keyboard_stop_lands_then_cuts_the_motors(tmp_path, figure8_csv, mode):
    args = ["--onboard", "--trajectory", str(figure8_csv)] if mode == "onboard" else ["--offboard", "--scenario",
                                                                                    "figure8"]
    with server("--speed", "2") as srv:
        child = subprocess.Popen([sys.executable, "-m", "flatquat.cli", "fly", "--uri", srv.uri, "--cache",
                                  str(tmp_path), "--state-timeout", "2", *args],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 text=True)
        try:
            srv.wait_line(r"t=([0-9.]+) s: motors on", timeout=60)
            time.sleep(3.0)                                                 # in the air
            child.send_signal(signal.SIGINT)
            out, _ = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
        m = srv.wait_line(r"t=([0-9.]+) s: motors off \(([a-z-]+), z=([-0-9.]+) m", timeout=30)
    assert child.returncode == 2 and "flight aborted (keyboard stop): landed" in out
    assert m.group(2) == "ok" and float(m.group(3)) < 0.03, m.group(0)     # on the ground when they stop


def test_leaving_the_geofence_in_flight_lands(tmp_path, capsys, figure8_csv):
    """The plan fits the box with 2 mm to spare in height (the resting place's estimate is off by ~1 mm, which the
    relative start carries into the plan); the flight leaves it by its height error, which is above 2 mm often
    (2.6 mm RMS over the figure-eight on crazyflie21; a run by hand left at [0.0, 0.002, 1.002] m, as the
    figure-eight began), so the fly client's sampled estimate sees it. The x extreme's overshoot (4.7-6.4 mm)
    lasts a few tens of ms: with 2 mm to spare there, runs under load stayed inside."""
    with server("--speed", "3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path), "--geofence", "-1.05", "-0.55", "0", "1.05", "0.55", "1.002")
        m = srv.wait_line(r"t=([0-9.]+) s: motors off \(([a-z-]+), z=([-0-9.]+) m", timeout=30)
    assert rc == 2 and re.search(r"flight aborted \(the estimate \[.*\] left the geofence\): landed", err), err
    assert m.group(2) == "ok" and float(m.group(3)) < 0.03


def test_offboard_the_geofence_holds_the_plan_in_the_air(tmp_path, capsys):
    """Offboard, the plan is checked against the --geofence where the fence is watched in flight, from the
    take-off's end to the landing's start: a box with its floor at z = 0 takes the figure-eight (the resting
    estimate's z, its noise about 0, made the whole plan leave it before), and a box that cuts the figure refuses it
    before the take-off, naming the first point outside."""
    with server("--speed", "3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--offboard", "--scenario", "figure8", "--period", "4",
                                "--cache", str(tmp_path), "--geofence", "-2", "-2", "0", "2", "2", "3")
        assert rc == 0 and "offboard: RMS position error" in out, err
    with server("--speed", "3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--offboard", "--scenario", "figure8", "--period", "4",
                                "--cache", str(tmp_path), "--geofence", "-2", "-2", "0", "0.5", "2", "3")
        assert rc == 2 and re.search(r"the flight plan leaves the --geofence at \[0\.5[0-9]*, ", err), err
        assert not any("motors on" in line for line in srv.lines)


def test_scan_interfaces_finds_two_vehicles_on_consecutive_ports():
    """cflib's UDP scan probes 127.0.0.1:19850-19859 with the null packet; --count 2 serves two vehicles."""
    free = []
    for p in range(19850, 19859):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", p))
            s2 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                s2.bind(("127.0.0.1", p + 1))
                free.append(p)
            except OSError:
                pass
            finally:
                s2.close()
        except OSError:
            pass
        finally:
            s.close()
        if free:
            break
    if not free:
        pytest.fail("no two consecutive free ports in 19850-19859 for cflib's scan")
    port = free[0]
    proc = subprocess.Popen([sys.executable, "-m", "flatquat.cli", "sim-server", "--port", str(port), "--count",
                             "2", "--speed", "2"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        cflib.crtp.init_drivers()
        found = []
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:
            found = [u for u, _ in cflib.crtp.scan_interfaces() if u.startswith("udp://")]
            if {f"udp://127.0.0.1:{port}", f"udp://127.0.0.1:{port + 1}"} <= set(found):
                break
            time.sleep(0.5)
        assert {f"udp://127.0.0.1:{port}", f"udp://127.0.0.1:{port + 1}"} <= set(found), found
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
    assert out.count("s flown") == 2                                         # both vehicles stopped cleanly


@pytest.mark.parametrize("mode", ["--onboard", "--offboard"])
def test_a_vehicle_that_does_not_take_off_is_landed_and_reported(tmp_path, capsys, figure8_csv, mode):
    """Disarmed (and fly told not to arm): the take-off does not happen, fly says so and lands (stops)."""
    with server("--speed", "3") as srv:
        cflib.crtp.init_drivers()
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(tmp_path))) as scf:
            scf.cf.supervisor.send_arming_request(False)
            time.sleep(0.2)
            assert not scf.cf.supervisor.is_armed
        rc, out, err = _fly_cli(capsys, mode, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache",
                                str(tmp_path), "--no-arm")
    assert rc == 2 and "the vehicle did not take off (estimate z" in err
    assert not any("motors on" in line for line in srv.lines)


def test_app_params_set_before_the_flight(tmp_path, capsys, figure8_csv):
    """--app-param dobBw=0: written and read back; the flight then flies without the acceleration feedback (its
    disturbance estimate stays 0 in the log)."""
    rc, _, err = _fly_cli(capsys, "--app-param", "dobBw", "--trajectory", str(figure8_csv))
    assert rc == 2 and err.startswith("flatquat: error: --app-param: 'dobBw'")
    with server("--speed", "3") as srv:
        rc, _, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache", str(tmp_path),
                              "--app-param", "noSuch=1")
        assert rc == 2 and "--app-param noSuch: the vehicle's ctrlFq group has no such parameter" in err
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache", str(tmp_path),
                                "--app-param", "dobBw=0", "--csv", str(tmp_path / "f.csv"), "--plot",
                                str(tmp_path / "plots"))
        assert rc == 0, err
    names = sorted(p.name for p in (tmp_path / "plots").glob("*.png"))      # simulate's figures, and against it
    assert names == [f"fly_onboard_{n}.png" for n in ("3d", "attitude", "commands", "error", "position", "quaternion",
                                                      "vs_simulate")]
    import csv
    rows = list(csv.DictReader(open(tmp_path / "f.csv")))
    dist = [float(r["ctrlFq.distX"]) for r in rows if r["ctrlFq.distX"]]
    assert len(dist) > 500 and all(d == 0.0 for d in dist)


# -- fly checks what simulate checks -------------------------------------------------------------------------------

def _jump_csv(path):
    """Two hover pieces 0.3 m apart in x: a jump between pieces, as a badly joined file has."""
    rows = []
    for x0 in (0.0, 0.3):
        rows.append([1.5] + [x0] + [0.0] * 7 + [0.0] * 8 + [1.0] + [0.0] * 7 + [0.0] * 8)
    np.savetxt(path, np.array(rows), delimiter=",")
    return path


@pytest.mark.parametrize("argv,what", [
    (["--offboard", "--scenario", "figure8", "--period", "4", "--time-scale", "0.25"], "infeasible"),
    (["--onboard", "--trajectory", "JUMP"], "discontinuous"),
])
def test_fly_refuses_what_simulate_warns_about_before_connecting(tmp_path, capsys, argv, what):
    """A figure-eight at a quarter of its time (484 mm, 53 deg tilt in flight) and a file with a 0.3 m jump
    (320 mm): the warnings simulate prints, then refused before any link (the URI answers nothing: the refusal
    comes first), exit 2; --force goes on to connect."""
    argv = [str(_jump_csv(tmp_path / "jump.csv")) if a == "JUMP" else a for a in argv]
    base = ["--uri", "udp://127.0.0.1:9", "--connect-timeout", "1", "--cache", str(tmp_path)]
    rc, out, err = _fly_cli(capsys, *base, *argv)
    assert rc == 2 and f"flatquat: warning: {what}" in err and "not flown; --force flies it anyway" in err, err
    assert "cannot connect" not in err
    rc, out, err = _fly_cli(capsys, *base, *argv, "--force")
    assert rc == 2 and "cannot connect" in err, err


def test_fly_checks_the_connected_vehicles_mass(tmp_path, capsys, figure8_csv):
    """The vehicle says it weighs 39 g (ctrlFq.mass): the figure-eight T = 4 s needs 0.435 N of thrust there, more
    than the app's cap: refused after connecting, before the take-off (the motors never start)."""
    with server("--speed", "3") as srv:
        rc, out, err = _fly_cli(capsys, "--uri", srv.uri, "--trajectory", str(figure8_csv), "--cache", str(tmp_path),
                                "--app-param", "mass=0.039")
        assert rc == 2 and "infeasible for the app" in err and "39.0 g" in err and "not flown" in err, err
        time.sleep(0.5)
        assert not any("motors on" in line for line in list(srv.lines)), "".join(srv.lines)


@pytest.mark.parametrize("uri", ["udp://127.0.0.1:9", "radio://0/80/2M/E7E7E7E7E7", "udp://no-such-host.invalid:1"])
def test_no_vehicle_is_one_line_without_cflibs_traceback(tmp_path, uri):
    """No server on the port, no Crazyradio dongle, a host that does not resolve: one error line naming the URI
    (cflib's first line of why), exit 2, none of cflib's logged tracebacks."""
    r = subprocess.run([sys.executable, "-m", "flatquat.cli", "fly", "--offboard", "--uri", uri, "--connect-timeout",
                        "2", "--cache", str(tmp_path)], capture_output=True, text=True, timeout=60)
    err = r.stderr.strip()
    assert r.returncode == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(f"flatquat: error: {uri}: cannot connect: ") and "Traceback" not in err


def test_the_flight_is_drawn_in_its_references_frame():
    """A relative flight that took off at (0.5, -0.2) to 1.3 m, against the simulation's reference that starts at
    (0, 0, 1): drawn shifted so that the two references start together, the flight keeps its own error (5.6 mm
    here) instead of sitting a metre from the reference."""
    from types import SimpleNamespace
    from flatquat.crazyflie.flightlog import reference_frame_shift
    t = np.linspace(0.0, 2.0, 50)
    ref = np.c_[0.5 + 0.1 * t, -0.2 + 0 * t, 1.3 + 0 * t]
    run = SimpleNamespace(t=t, pos=ref + [0.0056, 0.0, 0.0], ref=SimpleNamespace(pos=ref))
    sim_ref = np.c_[0.1 * t, 0 * t, 1.0 + 0 * t]
    sim = SimpleNamespace(t=t, ref=SimpleNamespace(pos=sim_ref))
    drawn = run.pos + reference_frame_shift(run, sim)
    assert np.allclose(drawn - sim_ref, [0.0056, 0.0, 0.0])


# -- what a lab streams ----------------------------------------------------------------------------------------------

def test_quaternion_compression_is_cflibs_inverse():
    """quatcompress.h's decompression (the sim-server's full-state decoder) undoes cflib's compress_quaternion to its
    9-bit resolution (1/511 of 1/sqrt(2) per component)."""
    from cflib.crazyflie.commander import compress_quaternion
    from flatquat.crazyflie.simserver.commander_service import quat_decompress
    rng = np.random.default_rng(1)
    for q in rng.normal(size=(200, 4)):
        q /= np.linalg.norm(q)
        got = np.array(quat_decompress(compress_quaternion(list(q))))
        assert min(np.abs(got - q).max(), np.abs(got + q).max()) < 2e-3, (q, got)


def test_full_state_setpoints_as_crazyswarm_streams_them(tmp_path):
    """cflib's send_full_state_setpoint (crazyswarm's cmdFullState) at 50 Hz after a high-level take-off: the
    vehicle goes to the streamed position with the streamed heading (a quaternion of 90 deg yaw), through the app's
    full-state path (x, y, z modeAbs, mode.quat)."""
    from cflib.crazyflie.log import LogConfig
    cflib.crtp.init_drivers()
    yaw = math.pi / 2
    orient = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]           # x, y, z, w as cflib takes it
    with server("--speed", "2") as srv:
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(tmp_path))) as scf:
            cf = scf.cf
            cf.supervisor.send_arming_request(True)
            cf.high_level_commander.takeoff(1.0, 2.0)
            time.sleep(2.5 / 2)
            est = {}
            lc = LogConfig("est", 50)
            for v in ("stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.yaw"):
                lc.add_variable(v, "float")
            cf.log.add_config(lc)
            lc.data_received_cb.add_callback(lambda ts, data, conf: est.update(data))
            lc.start()
            target = (0.3, -0.2, 1.2)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 4.0 / 2:                     # 4 s of the vehicle's time
                cf.commander.send_full_state_setpoint(target, (0, 0, 0), (0, 0, 0), orient, 0, 0, 0)
                time.sleep(0.02)
            lc.stop()
            cf.commander.send_stop_setpoint()
    got = [est[f"stateEstimate.{c}"] for c in "xyz"]
    assert np.allclose(got, target, atol=0.02), got
    assert abs(est["stateEstimate.yaw"] - 90.0) < 3.0, est                # deg


def test_fly_offboard_full_state_as_crazyswarm(tmp_path, capsys):
    """`fly --offboard --setpoint full-state`: the reference streamed at 100 Hz as cmdFullState (position,
    velocity, acceleration, the heading's quaternion), the app onboard flying it on the white-noise estimate
    (crazyflie21-white: the setpoint's path, not the estimate's error; crazyflie21's own fitted motion-capture
    estimate adds its own error): the figure-eight T = 4 s tracked
    (measured 18.4 mm RMS against the simulator's truth: a full-state setpoint carries no jerk, so the app has no
    jerk or snap feed-forward, and the stream is the PC's 100 Hz; the bound is a quarter of a failed flight's), landed
    at the end. Without --offboard the option is refused."""
    rc, _, err = _fly_cli(capsys, "--setpoint", "full-state", "--trajectory", "x.csv")
    assert rc == 2 and err.startswith("flatquat: error: --setpoint:"), err
    with server("--speed", "3", "--vehicle", "crazyflie21-white") as srv:
        r = cfly.fly(cfly.FlyOptions(uri=srv.uri, onboard=False, scenario="figure8", period=4.0, setpoint="full-state",
                                     cache=str(tmp_path), state_timeout=2.0), out=lambda s: None)
        srv.wait_line(r"motors off")
    print(f"offboard full-state figure-eight T = 4 s: {1e3 * r.rms_pos_err_norm_m:.2f} mm RMS")
    assert r.source == "simulator truth" and r.rms_pos_err_norm_m < 0.05
    z = [row.get("sim.z") for row in r.rows if row.get("sim.z") is not None]
    assert max(z) > 0.9 and z[-1] < 0.02


def test_external_position_as_a_motion_capture_system_streams_it(tmp_path):
    """cflib's extpos.send_extpos at 100 Hz after a high-level take-off, a motion-capture system whose frame is
    0.2 m off in x (it streams the simulator's true position + 0.2 m): the estimate takes it, so the vehicle holds
    its setpoint in the motion-capture frame, 0.2 m off in truth; the stream stops and the modelled estimate returns
    (the vehicle goes back)."""
    from cflib.crazyflie.log import LogConfig
    cflib.crtp.init_drivers()
    truth, est = {}, {}
    with server("--speed", "2") as srv:
        with SyncCrazyflie(srv.uri, cf=Crazyflie(rw_cache=str(tmp_path))) as scf:
            cf = scf.cf
            lc = LogConfig("t", 10)
            for v in ("sim.x", "sim.y", "sim.z", "stateEstimate.x"):
                lc.add_variable(v, "float")
            cf.log.add_config(lc)
            lc.data_received_cb.add_callback(lambda ts, data, conf: (truth.update(data)))
            lc.start()
            cf.supervisor.send_arming_request(True)
            cf.high_level_commander.takeoff(1.0, 2.0)
            time.sleep(2.5 / 2)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 4.0 / 2:
                if "sim.x" in truth:
                    cf.extpos.send_extpos(truth["sim.x"] + 0.2, truth["sim.y"], truth["sim.z"])
                time.sleep(0.01)
            held = dict(truth)
            time.sleep(3.0 / 2)                                             # no stream: the model again
            est = dict(truth)
            lc.stop()
    assert abs(held["sim.x"] + 0.2) < 0.02 and abs(held["stateEstimate.x"]) < 0.02, held
    assert abs(est["sim.x"]) < 0.03, est
