"""What `flatquat fly` runs (its options: flatquat/cli.py): fly a Crazyflie (a real one over the Crazyradio, or
`flatquat sim-server`) with cflib.

Two set-ups:

* `--onboard` (default): the out-of-tree controller flies on the vehicle. Checked: the firmware has the app's
  parameter group ctrlFq; then stabilizer.controller = 6, the trajectory CSV uploaded to the trajectory memory (as
  cflib's high-level-commander example does; a file that does not fit is refused before anything is sent), take
  off, start it (relative by default, as the Crazyflie does), land, stop.
* `--offboard` (the paper's Section 4.3 set-up): the position law (20) and the flat map (16)-(17) run here, through
  the bindings (flatquat.codegen, float build), once per state sample as it arrives (a log block of the state
  estimate at `--rate` Hz); each step sends the legacy setpoint roll / pitch / yaw rate / thrust (`legacy_setpoint`:
  the Euler angles (11) of the reference attitude and the thrust, in the Crazyflie's units and signs, converted in
  that one function) to the vehicle, whose app flies its attitude layer on it (its manual mode).

Safety: the battery (pm.vbat) is checked before take-off (`--min-vbat`); the vehicle is armed (supervisor); a
Ctrl-C or any exception lands (onboard: the high-level commander's land; offboard: a descent by the same law) and
then cuts the motors; a state that stops arriving (`--state-timeout` s of wall clock: a lost link) stops all
sending: the firmware's commander watchdog then levels and stops the vehicle (offboard), and the onboard flight
feeds the supervisor's emergency-stop watchdog only while the state arrives, so the vehicle stops within its
1000 ms when the client disappears (the firmware's price: once fed, the vehicle locks when the feeding stops, so
after each onboard flight it must be restarted; `--no-deadman` leaves the watchdog alone); a locked vehicle is
refused before take-off; `--geofence` refuses a trajectory that leaves the box and lands when the
estimate does.

Times are the vehicle's: the waits count the log timestamps (ms) it sends, so the same flight runs against a
simulated vehicle faster than real time. The log is written as CSV (`--csv`), the tracking metrics printed: the
position error against the vehicle's own setpoint (ctrltarget) onboard, against the reference offboard, of the
simulator's true state (log group `sim`) when the vehicle has it, else of the vehicle's estimate.

The options, the log stream, the metrics and the figures: crazyflie/flightlog.py; the offboard position law and
its setpoints: crazyflie/offboard.py (their names are importable from here too).
"""
from __future__ import annotations

import logging
import math
import sys
import threading
import time
from dataclasses import replace

import numpy as np

from flatquat import vehicles
from flatquat.crazyflie.flightlog import (THRUST_MAX_PER_MOTOR, FenceBreach, FlyError, FlyOptions,  # noqa: F401
                                          FlyResult, Geofence, LinkLost, Recorder, _log_blocks, _log_config,
                                          _metrics, _rows_csv, _start_logs, fig_flight_vs_simulation, flight_run,
                                          interrupts_to, plot_flight, simulate_reference)
from flatquat.crazyflie.offboard import (G, LEGACY_THRUST_MAX, LEGACY_THRUST_MIN, YAW_GAIN,  # noqa: F401
                                         PositionLaw, _core, _offboard_descend, _offboard_reference,
                                         legacy_setpoint)

log = logging.getLogger("flatquat.fly")

CONTROLLER_OOT = 6
TRAJECTORY_ID = 1
POLY4D_BYTES = 132                      # pptraj.h struct poly4d
MEM_TYPE_TRAJ = 0x12


# ---------------------------------------------------------------------------------------------------------------
def _read_vbat(cf, timeout=2.0) -> float:
    got = []
    ev = threading.Event()
    lc = _log_config("vbat", 100, [("pm.vbat", "float")])
    cf.log.add_config(lc)
    lc.data_received_cb.add_callback(lambda ts, data, conf: (got.append(float(data["pm.vbat"])), ev.set()))
    lc.start()
    ok = ev.wait(timeout)
    lc.delete()
    if not ok:
        raise FlyError("no battery voltage (pm.vbat) from the vehicle")
    return got[0]


def _check_app(cf) -> None:
    toc = cf.param.toc.toc
    if "ctrlFq" not in toc:
        raise FlyError(f"{cf.link_uri}: the firmware has no parameter group ctrlFq: flash the out-of-tree "
                       "controller (make firmware; make -C firmware_shim/app cload)")


def _set_app_params(cf, values) -> None:
    """ctrlFq parameters written (as cfclient does) and read back from the vehicle."""
    group = cf.param.toc.toc["ctrlFq"]
    for name, value in values:
        if name not in group:
            raise FlyError(f"--app-param {name}: the vehicle's ctrlFq group has no such parameter (one of "
                           f"{', '.join(sorted(group))})")
        ev, vals = threading.Event(), []

        def cb(_name, v):
            vals.append(float(v))
            ev.set()
        cf.param.add_update_callback(group="ctrlFq", name=name, cb=cb)
        try:
            cf.param.set_value(f"ctrlFq.{name}", value)
            if not ev.wait(2.0):                                        # the write's answer
                raise FlyError(f"--app-param {name}: the vehicle did not answer the write")
            ev.clear()
            cf.param.request_param_update(f"ctrlFq.{name}")             # read back from the vehicle
            if not ev.wait(2.0):
                raise FlyError(f"--app-param {name}: the vehicle did not answer the read")
        finally:
            cf.param.remove_update_callback(group="ctrlFq", name=name, cb=cb)
        got = vals[-1]
        if not math.isclose(got, value, rel_tol=1e-6, abs_tol=1e-9):
            raise FlyError(f"--app-param {name}={value:g}: the vehicle holds {got:g}")


# The vehicle the checks hold a flight to before it connects: the Crazyflie 2.1 (the firmware's cf2 platform, the
# default build of `make firmware`); once connected, with the vehicle's own ctrlFq.mass.
CHECK_VEHICLE = "crazyflie21"
# Warnings that refuse a flight unless --force: the reference is beyond the vehicle or the app, or it jumps.
REFUSING = ("infeasible", "discontinuous")


def preflight(o: FlyOptions, mass_kg: float | None = None) -> list[str]:
    """The trajectory as `fly` will fly it (the scenario or file, relative, at its time scale), checked as
    `flatquat simulate` checks it (trajectories.checks.check_flight) on CHECK_VEHICLE with the app's limits there:
    its warning lines. mass_kg: the connected vehicle's mass parameter (the plant's mass and the app's)."""
    from flatquat.sim.simulation import SimOptions
    from flatquat.trajectories.checks import check_flight
    body = vehicles.get(CHECK_VEHICLE)
    values = tuple((n, v) for n, v in o.app_params if n != "mass") + ((("mass", mass_kg),) if mass_kg else ())
    so = SimOptions(scenario=o.scenario, period=o.period, trajectory=o.trajectory, profile="crazyflie",
                    vehicle=CHECK_VEHICLE, relative=o.relative, timescale=o.time_scale,
                    mass_scale=(mass_kg / body.mass) if mass_kg else 1.0, app_params=values)
    try:
        return check_flight(so).warnings
    except ValueError:                   # an --app-param this build's app does not take (the vehicle's TOC decides)
        return check_flight(replace(so, app_params=())).warnings


def refuse_unless_forced(o: FlyOptions, warnings: list[str]) -> None:
    """Each warning on stderr; FlyError when one of them refuses the flight and --force is not given."""
    for w in warnings:
        print(f"flatquat: warning: {w}", file=sys.stderr)
    bad = [w for w in warnings if w.startswith(REFUSING)]
    if bad and not o.force:
        raise FlyError(f"{len(bad)} problem{'s' if len(bad) > 1 else ''} of the trajectory above (infeasible or "
                       "discontinuous): not flown; --force flies it anyway")


def _arm(cf) -> None:
    sup = cf.supervisor
    if cf.platform.get_protocol_version() >= 12:
        if sup.is_locked:
            raise FlyError("the vehicle is locked (an emergency stop, e.g. its watchdog after the last flight): "
                           "restart it (or the sim-server)")
        sup.send_arming_request(True)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.0:
            if sup.is_armed:
                return
            time.sleep(0.05)
        raise FlyError("the vehicle did not arm (supervisor)")


def _trajectory_pieces(path: str):
    from flatquat.trajectories.trajectory import Poly7Trajectory
    from flatquat.validate import InputError
    try:
        return Poly7Trajectory.read_csv(path)
    except OSError as e:
        raise FlyError(f"{path}: {e.strerror}")
    except (InputError, ValueError) as e:
        raise FlyError(str(e))


def _upload(cf, traj) -> int:
    """The pieces into the trajectory memory (cflib TrajectoryMemory, as its high-level-commander example);
    refuses a trajectory that does not fit before sending anything."""
    from cflib.crazyflie.mem import Poly4D
    mems = cf.mem.get_mems(MEM_TYPE_TRAJ)
    if not mems:
        raise FlyError("the vehicle has no trajectory memory")
    mem = mems[0]
    n = len(traj.durations)
    if n * POLY4D_BYTES > mem.size:
        raise FlyError(f"the trajectory has {n} pieces ({n * POLY4D_BYTES} bytes): the vehicle's trajectory memory "
                       f"holds {mem.size} bytes ({mem.size // POLY4D_BYTES} pieces)")
    mem.trajectory = [Poly4D(float(d), *(Poly4D.Poly([float(x) for x in c[k]]) for k in range(4)))
                      for d, c in zip(traj.durations, traj.coef)]
    done = threading.Event()
    ok = []
    mem.write_data(lambda *a: (ok.append(True), done.set()), write_failed_cb=lambda *a: (ok.append(False),
                                                                                            done.set()))
    if not done.wait(10.0) or not ok[0]:
        raise FlyError("the upload to the trajectory memory failed")
    cf.high_level_commander.define_trajectory(TRAJECTORY_ID, 0, n)
    return n


class _Feeder(threading.Thread):
    """Feeds the supervisor's emergency-stop watchdog (1000 ms) while the state arrives: when this client stops
    (killed, hung, link lost), the vehicle stops its motors within the watchdog time."""

    def __init__(self, cf, rec: Recorder):
        super().__init__(daemon=True, name="flatquat-fly-watchdog")
        self.cf, self.rec, self.stop_ev = cf, rec, threading.Event()

    def run(self):
        while not self.stop_ev.wait(0.02):
            if self.rec.fresh():
                self.cf.supervisor.send_emergency_stop_watchdog()


def fly(o: FlyOptions, out=print) -> FlyResult:
    """One flight. FlyError: refused (nothing flown, or landed); LinkLost: the link went, nothing more sent."""
    try:
        import cflib.crtp
        from cflib.crazyflie import Crazyflie
        from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
    except ImportError:
        raise FlyError("flatquat fly needs cflib: pip install cflib (the dev extra pins the version tested)")
    traj = None
    if o.onboard:
        if not o.trajectory:
            raise FlyError("--onboard needs --trajectory FILE.csv (the pieces to upload)")
        traj = _trajectory_pieces(o.trajectory)
    checked = preflight(o)
    refuse_unless_forced(o, checked)                    # before the link: nothing is sent for a refused flight
    fence = None
    if o.geofence is not None:
        fence = Geofence(tuple(o.geofence[:3]), tuple(o.geofence[3:]))
    cflib.crtp.init_drivers()
    rec = Recorder(o.state_timeout, fence)
    if o.cache is None:
        from flatquat import paths
        o.cache = str(paths.cache_dir("cflib"))
    cf = Crazyflie(rw_cache=o.cache)
    period_ms = max(10, int(round(1000.0 / o.rate_hz)))
    scf = SyncCrazyflie(o.uri, cf=cf)
    failure = []

    def _open():
        try:
            scf.open_link()
        except Exception as e:                   # cflib raises a bare Exception for a link it cannot open
            failure.append(e)
    opener = threading.Thread(target=_open, daemon=True)
    opener.start()
    opener.join(o.connect_timeout)               # cflib's open_link waits without a timeout
    if opener.is_alive() or failure or not scf.is_link_open():
        cf.close_link()
        why = str(failure[0]).splitlines()[0] if failure else f"no answer within {o.connect_timeout:g} s"
        hint = (" (is `flatquat sim-server` running on that port?)" if o.uri.startswith("udp://") else
                " (is the Crazyradio plugged in and the Crazyflie on?)" if o.uri.startswith("radio://") else "")
        raise FlyError(f"{o.uri}: cannot connect: {why}{hint}")
    try:
        _check_app(cf)
        _set_app_params(cf, o.app_params)
        mass = float(cf.param.get_value("ctrlFq.mass", timeout=5))     # what the vehicle says it weighs
        if not math.isclose(mass, vehicles.get(CHECK_VEHICLE).mass, rel_tol=1e-6):
            refuse_unless_forced(o, [w for w in preflight(o, mass) if w not in checked])
        vbat = _read_vbat(cf)
        out(f"flatquat fly: {o.uri}: connected, battery {vbat:.2f} V")
        if vbat < o.min_vbat:
            raise FlyError(f"battery {vbat:.2f} V is below --min-vbat {o.min_vbat:g} V: not taking off")
        with interrupts_to(rec):
            if o.onboard:
                return _fly_onboard(o, cf, scf, rec, traj, period_ms, out)
            return _fly_offboard(o, cf, scf, rec, period_ms, out)
    finally:
        scf.close_link()


def _fly_onboard(o, cf, scf, rec, traj, period_ms, out) -> FlyResult:
    hl = cf.high_level_commander
    start = traj.sample(np.array([0.0])).pos[0]
    if rec.fence is not None and not o.relative:
        P = traj.sample(np.linspace(0, traj.duration, 500)).pos
        out_p = next((p for p in P if not rec.fence.inside(p)), None)
        if out_p is not None:
            raise FlyError(f"the trajectory leaves the --geofence at {np.round(out_p, 3).tolist()} m")
    n = _upload(cf, traj)
    out(f"flatquat fly: uploaded {n} pieces ({n * POLY4D_BYTES} bytes), {traj.duration:.2f} s")
    cf.param.set_value("stabilizer.controller", CONTROLLER_OOT)
    cf.param.set_value("commander.enHighLevel", 1)
    if o.arm:
        _arm(cf)
    blocks = _start_logs(cf, rec, period_ms, False)
    feeder = _Feeder(cf, rec) if o.deadman else None
    airborne = False
    aborted = None
    window = (0, 0)
    try:
        t0 = rec.next_state(-1)
        if rec.fence is not None and o.relative:
            here = [rec.latest["stateEstimate.x"], rec.latest["stateEstimate.y"], 0.0]
            P = traj.sample(np.linspace(0, traj.duration, 500)).pos - start
            z0 = o.takeoff_height if o.takeoff_height is not None else start[2]
            out_p = next((p + [here[0], here[1], z0] for p in P if not rec.fence.inside(p + [here[0], here[1], z0])),
                         None)
            if out_p is not None:
                raise FlyError(f"the trajectory, started here, leaves the --geofence at "
                               f"{np.round(out_p, 3).tolist()} m")
        if feeder:
            feeder.start()
        height = o.takeoff_height if o.takeoff_height is not None else float(start[2])
        # low-level setpoints (cflib's close_link sends one) outrank the high-level commander until this
        cf.commander.send_notify_setpoint_stop()
        hl.takeoff(height, o.takeoff_time)
        airborne = True
        rec.wait_ms(t0 + int(1000 * o.takeoff_time))
        z = rec.latest.get("stateEstimate.z", 0.0)
        if z < 0.5 * height:
            raise FlyError(f"the vehicle did not take off (estimate z {z:.2f} m after {o.takeoff_time:g} s, "
                           f"asked {height:g} m)")
        rec.fence_active = True                                        # from the end of the climb to the landing
        rec.wait_ms(t0 + int(1000 * (o.takeoff_time + o.hover_time)))
        if not o.relative:
            hl.go_to(*start, 0.0, o.takeoff_time)
            rec.wait_ms(rec.last_ms + int(1000 * (o.takeoff_time + o.hover_time)))
        hl.start_trajectory(TRAJECTORY_ID, o.time_scale, relative_position=o.relative)
        ts = rec.next_state(rec.last_ms)
        window = (ts, ts + int(round(1000 * traj.duration * o.time_scale)))
        rec.wait_ms(window[1] + int(1000 * o.hover_time))
    except KeyboardInterrupt:
        aborted = "keyboard stop"
    except FenceBreach as e:
        aborted = str(e)
    except LinkLost as e:
        aborted = f"link lost ({e}): nothing more sent; the vehicle's watchdogs stop it"
        airborne = False
        raise
    finally:
        rec.fence_active = False
        if airborne:
            try:
                hl.land(0.0, o.land_time)
                rec.wait_ms(rec.last_ms + int(1000 * (o.land_time + 0.3)), check_fence=False)
            except (LinkLost, KeyboardInterrupt):
                pass
            hl.stop()
        if feeder:
            feeder.stop_ev.set()
        for b in blocks:
            b.stop()
    rows = _rows_csv(rec, o.csv_path)
    if aborted:
        raise FlyError(f"flight aborted ({aborted}): landed")
    res = _metrics(rows, window, lambda r: [r.get(f"ctrltarget.{c}") for c in "xyz"]
                   if "ctrltarget.x" in r else None, "onboard")
    return res


# -- offboard: the paper's set-up -------------------------------------------------------------------------------
def _fly_offboard(o, cf, scf, rec, period_ms, out) -> FlyResult:
    com = cf.commander
    cf.param.set_value("stabilizer.controller", CONTROLLER_OOT)
    law = PositionLaw(cf, o.thrust_max_per_motor)
    if o.arm:
        _arm(cf)
    blocks = _start_logs(cf, rec, period_ms, True)
    aborted = None
    sending = False
    completed = False
    checked_up = False
    plan = []
    try:
        t0 = rec.next_state(-1)
        p0 = [rec.latest[f"stateEstimate.{c}"] for c in "xyz"]
        ref, traj, (t_ref, t_end), total = _offboard_reference(o, p0)
        if rec.fence is not None:
            # the plan in the air, from the take-off's end to the landing's start, as the fence is watched in
            # flight (Recorder.fence_active): on the ground the estimate's z is its noise about 0
            for t in np.linspace(o.takeoff_time, t_end + o.hover_time, 800):
                p = ref(t)[0]
                if not rec.fence.inside(p):
                    raise FlyError(f"the flight plan leaves the --geofence at {np.round(p, 3).tolist()} m, "
                                   f"{t:.2f} s into it")
        for _ in range(3):
            com.send_setpoint(0, 0, 0, 0)                                  # unlock the thrust
        sending = True
        ts = t0
        prev = t0
        while True:
            ts = rec.next_state(ts)
            t = (ts - t0) / 1000.0
            if t > total:
                break
            rec.fence_active = o.takeoff_time <= t <= t_end + o.hover_time
            with rec.cond:
                st = dict(rec.latest)
            pos = [st[f"stateEstimate.{c}"] for c in "xyz"]
            if not checked_up and t >= o.takeoff_time:
                checked_up = True
                height = ref(o.takeoff_time)[0][2]
                if pos[2] < p0[2] + 0.5 * (height - p0[2]):
                    raise FlyError(f"the vehicle did not take off (estimate z {pos[2]:.2f} m after "
                                   f"{o.takeoff_time:g} s, asked {height:.2f} m)")
            vel = [st[f"stateEstimate.v{c}"] for c in "xyz"]
            yaw = math.radians(st["stateEstimate.yaw"])
            rp, rv, ra, ryaw = ref(t)
            if o.setpoint == "full-state":           # crazyswarm's cmdFullState: the app onboard flies the reference
                orient = (0.0, 0.0, math.sin(0.5 * ryaw), math.cos(0.5 * ryaw))     # x, y, z, w: the heading
                com.send_full_state_setpoint(list(rp), list(rv), list(ra), orient, 0.0, 0.0, 0.0)
            else:
                (roll, pitch, yawrate, thrust), _ = law.step((ts - prev) / 1000.0, pos, vel, yaw, rp, rv, ra, ryaw)
                com.send_setpoint(roll, pitch, yawrate, thrust)
            prev = ts
            plan.append((ts, *rp))
        completed = True
    except KeyboardInterrupt:
        aborted = "keyboard stop"
    except FenceBreach as e:
        aborted = str(e)
    except LinkLost:
        sending = False
        raise
    finally:
        rec.fence_active = False
        if sending and not completed:                                  # Ctrl-C, the fence, any exception
            try:
                _offboard_descend(o, rec, law, com)
            except (LinkLost, KeyboardInterrupt):
                pass
        if sending:
            com.send_stop_setpoint()
            com.send_notify_setpoint_stop()
        for b in blocks:
            b.stop()
    rows = _rows_csv(rec, o.csv_path)
    if aborted:
        raise FlyError(f"flight aborted ({aborted}): landed")
    refs = {p[0]: p[1:] for p in plan}
    w = (t0 + int(1000 * t_ref), t0 + int(1000 * t_end))
    return _metrics(rows, w, lambda r: refs.get(r["t_ms"]), "offboard")
