"""The commands of the Crazyflie integration: `compare` (the firmware's own controllers beside the app, through its
bindings), `sim-server` (a simulated Crazyflie for cflib) and `fly` (cflib's ground station), their parsers and
mains. flatquat/cli.py dispatches to them (its COMMANDS); the options they share with the other commands are
flatquat/cli_options.py's.
"""
from __future__ import annotations

import json
import sys
import time

from flatquat.cli_flight import app_estimates_line, input_errors
from flatquat.cli_options import (POSITIONING_ANCHORS_HELP, _add_app_param, _add_coordinates, _add_fault_options,
                                  _add_pushes, _add_takeoff_duration, _add_time_scale, _add_vehicle_options,
                                  _add_positioning, _Formatter, _pushes, _raw, app_params_from, positioning_fields,
                                  positioning_system)
from flatquat.cli_settings import (DURATION, HEIGHT, PERIOD, POSITION, RAMP, SEED, VBAT, VEHICLE_SETTINGS, WORKERS,
                                   _default_vehicle, _faults, _SettingsAction, _vehicle_choices, check_flown,
                                   settings_table, vehicle_overrides, vehicle_settings)
from flatquat.validate import InputError, Parser, fields, integer, output_file, real


def _compare_parser():
    from flatquat.crazyflie import compare
    ap = Parser(prog="flatquat compare", formatter_class=_Formatter,
                description="PID, Mellinger, Brescianini, Lee and this app, each through the firmware's own "
                            "bindings (cffirmware with the app compiled in), on the same vehicle, trajectory and "
                            "draws: one table (crazyflie/compare.py). A --trajectory file is flown relative to the hover "
                            "point, as flatquat simulate's default.",
                epilog=_raw(settings_table("--set") + "\n"))
    ap.add_argument("--bindings", metavar="DIR",
                    help=f"the build folder of `{compare.MAKE_HINT}` (build/sil-firmware; default ${compare.ENV})")
    ap.add_argument("--controllers", nargs="+", choices=compare.CONTROLLERS, default=list(compare.CONTROLLERS),
                    help="the controllers to fly (default all: " + ", ".join(compare.CONTROLLERS) + ")")
    ap.add_argument("--workers", type=WORKERS, default=2,
                    help="flights in parallel, each in its own process, 1-64 (default 2)")
    ap.add_argument("--json", type=output_file, metavar="FILE", help="write the rows as JSON")
    t = ap.add_argument_group("trajectory")
    t.add_argument("--scenario", nargs="+", choices=["figure8", "hover", "paper"], default=["figure8", "hover"],
                   help="one or more (default figure8 hover): as flatquat simulate")
    t.add_argument("--period", type=PERIOD, default=4.0, metavar="S",
                   help="figure-eight period T in s, 0.5-600 (default 4)")
    t.add_argument("--trajectory", metavar="FILE.csv", help="a Crazyflie 33-column CSV instead of --scenario")
    t.add_argument("--duration", type=DURATION, metavar="S",
                   help="fly this long, 0.01-3600 s (default: the trajectory's duration)")
    v = ap.add_argument_group("vehicle (the firmware loop's, as flatquat simulate)")
    _add_vehicle_options(v, "default crazyflie21")
    v.add_argument("--seed", type=SEED, default=0,
                   help="seed of the noise and the vehicle's draws, 0 to 2**32-1 (default 0)")
    from flatquat.sim.positioning import NAMES
    v.add_argument("--positioning", type=positioning_system, default=None, metavar="SYSTEM",
                   help=f"the firmware's own state estimator (its extended Kalman filter, from --bindings) makes "
                        f"every controller's estimate, fed by the positioning system SYSTEM, one of "
                        f"{', '.join(NAMES)} ({POSITIONING_ANCHORS_HELP}); the table then adds the estimate's "
                        f"own error (default: the vehicle's model estimate, the truth delayed plus noise)")
    f = ap.add_argument_group("faults")
    _add_pushes(f, "on for the paper scenario, off otherwise")
    _add_fault_options(f)
    return ap


def compare_main(argv: list[str]) -> int:
    from flatquat.crazyflie import compare
    a = _compare_parser().parse_args(argv)

    def flown_as_is(name):
        if name in ("mass_scale", "inertia_scale", "drag"):
            return "not in flatquat compare: every controller flies the vehicle file's plant"
        return None

    vehicle = a.vehicle or _default_vehicle()
    vset = vehicle_settings(a.set, "firmware", flown_as_is)
    ov = {**vehicle_overrides(vset), **_faults(a)}
    if "motor_lag" in vset:
        ov["motor_lag"] = VEHICLE_SETTINGS["motor_lag"].si(vset["motor_lag"])
    scenarios = ["csv"] if a.trajectory else a.scenario
    jobs = [compare.Job(c, scenario=sc, period=a.period, trajectory=a.trajectory, t_end=a.duration,
                        pushes=_pushes(a), seed=a.seed, vehicle=vehicle, vehicle_overrides=ov,
                        positioning=a.positioning)
            for sc in scenarios for c in a.controllers]
    from flatquat.sim.simulation import build_trajectory
    from flatquat.trajectories.checks import check_flight
    for job in jobs[::len(a.controllers)]:      # each trajectory as flown, checked here (the flights run in child
        o = job.options()                        # processes): a bad file is an InputError naming file:row:column
        with input_errors():
            warnings = check_flight(o).warnings
        if a.duration is None:
            check_flown(build_trajectory(o).duration, a.trajectory)
        for w in warnings:
            print(f"flatquat: warning: {w}", file=sys.stderr)
    try:
        d = compare.bindings_dir(a.bindings)
        compare.load_bindings(d)                 # controllerOutOfTree present (the flights run in child processes)
    except compare.BindingsMissing as e:
        print(f"flatquat compare: error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        results = compare.run_flights(jobs, d, workers=a.workers)
    except (compare.BindingsMissing, ValueError) as e:
        print(f"flatquat compare: error: {e}", file=sys.stderr)
        return 2
    from flatquat.crazyflie.sil_firmware import loaded_stamp
    fwv = loaded_stamp(d).get("firmware") or "unknown version"
    estimate = f", estimate: the firmware's filter with {a.positioning}" if a.positioning else ""
    print(compare.format_table(results, title=f"flatquat compare: vehicle {vehicle}, seed {a.seed}, "
                                              f"crazyflie-firmware {fwv} (bindings {d}){estimate}"))
    print("RMS / max err: position error (norm) over the scored window; saturated: time with a motor capped or "
          "floored; stable: finite, error < 1 m, tilt < 90 deg, control_t finite. Motors: the firmware's "
          f"powerDistribution and powerDistributionCap. ({time.perf_counter() - t0:.1f} s wall)")
    if a.json:
        rows = [{"scenario": r.info.get("label"), "controller": r.controller, "control_mode": r.control_mode,
                 "rms_pos_err_m": list(r.rms_pos_err_m), "rms_pos_err_norm_m": r.rms_pos_err_norm_m,
                 "max_pos_err_m": r.max_pos_err_m, "max_tilt_deg": r.max_tilt_deg,
                 "time_saturated_s": r.time_saturated_s, "finite": r.finite, "stable": r.stable, "note": r.note,
                 "nonfinite_control_ticks": r.nonfinite_control_ticks, "duration_s": r.duration_s,
                 **({"estimate": r.estimate} if r.estimate is not None else {})}
                for r in results]
        with open(a.json, "w") as fh:
            json.dump({"vehicle": vehicle, "seed": a.seed, "firmware": fwv, "rows": rows}, fh, indent=1)
    return 0




# ----------------------------------------------------------------------------------------------------------------
# flatquat trajectory: waypoints or a scenario -> the Crazyflie's degree-7 pieces (trajectories/mintraj.py)
# ----------------------------------------------------------------------------------------------------------------
def sim_server_main(argv: list[str]) -> int:
    from flatquat.crazyflie.simserver import server
    ap = Parser(prog="flatquat sim-server", formatter_class=_Formatter,
                description="A simulated Crazyflie for cflib over UDP (udp://127.0.0.1:19850): the out-of-tree app "
                            "in the loop on the simulated vehicle (the firmware loop of flatquat simulate).")
    ap.add_argument("--host", default=server.DEFAULT_HOST, help=f"address to listen on (default {server.DEFAULT_HOST})")
    ap.add_argument("--port", type=integer(1, 65535), default=server.DEFAULT_PORT,
                    help=f"UDP port, 1-65535 (default {server.DEFAULT_PORT})")
    ap.add_argument("--vehicle", choices=_vehicle_choices(), default=_default_vehicle(),
                    help=f"the simulated vehicle, one of flatquat simulate's (default {_default_vehicle()}: the "
                         "realistic Crazyflie 2.1; ideal: the comparison one)")
    ap.add_argument("--set", action=_SettingsAction, table=lambda: settings_table("--set"), default=[],
                    metavar="NAME=VALUE",
                    help="set a quantity of the vehicle as flatquat simulate --set does (repeatable; `--set help` "
                         "lists them), e.g. --set estimate=lps-twr (the filter's fitted error with Loco TWR)")
    _add_positioning(ap)
    ap.add_argument("--seed", type=SEED, default=0,
                    help="seed of the vehicle's draws and noise, 0 to 2**32-1 (default 0)")
    # speed: from a tenth of real time to 100 times it (a cflib client then sees the 100 Hz log at 10 kHz)
    ap.add_argument("--speed", type=real(0.1, 100.0), default=1.0,
                    help="the vehicle's clock over the wall clock, 0.1-100 (default 1: real time; 4: four times "
                         "faster)")
    ap.add_argument("--start", action=fields(("X", POSITION), ("Y", POSITION)), default=(0.0, 0.0),
                    help="where the vehicle rests on the ground, m, each within +-100 (default 0 0)")
    ap.add_argument("--vbat", type=VBAT, default=4.0, help="battery voltage at start, V, 3.0-4.2 (default 4.0)")
    ap.add_argument("--duration", type=DURATION, default=None, metavar="S",
                    help="stop after S seconds of the vehicle's clock, 0.01-3600 (default: run until Ctrl-C)")
    # cflib's UDP driver scans 10 ports from 19850 (cflib/crtp/udpdriver.py: _BASE_PORT, _NR_OF_PORTS_TO_SCAN)
    ap.add_argument("--count", type=integer(1, 10), default=1, metavar="N",
                    help="N vehicles (1-10), one process each, on ports PORT..PORT+N-1 (cflib scans 19850-19859), "
                         "seeds SEED+i, resting --spacing m apart along x")
    ap.add_argument("--spacing", type=real(0.0, 20.0, unit="m"), default=0.5, metavar="M",
                    help="between vehicles, m, 0-20 (default 0.5)")
    # latency: at most 1 s; past flatquat fly's --state-timeout (default 0.5 s) the link is lost anyway
    ap.add_argument("--latency-ms", type=integer(0, 1000), default=0, metavar="MS",
                    help="the link's latency each way, ms of the vehicle's clock, 0-1000 (served on its 10 ms step)")
    ap.add_argument("--loss", type=real(0.0, 1.0, hi_open=True), default=0.0, metavar="P",
                    help="packet loss each way, 0 <= P < 1")
    ap.add_argument("--param-store", metavar="FILE.json",
                    help="the vehicle's stored parameters (cflib's param.persistent_store), kept in this JSON file "
                         "across restarts (default: in memory while the server runs); vehicle i > 0: FILE.json.i")
    ap.add_argument("-v", "--verbose", action="store_true",
                    help="log every ignored packet and event (motors on/off with the vehicle's time)")
    a = ap.parse_args(argv)

    def on_the_vehicle_file(name):
        if name in ("mass_scale", "inertia_scale", "drag"):
            return "not in flatquat sim-server: the vehicle flies its vehicle file's plant"
        return None

    vset = vehicle_settings(a.set, "firmware", on_the_vehicle_file)
    ov = vehicle_overrides(vset)
    if "motor_lag" in vset:
        ov["motor_lag"] = VEHICLE_SETTINGS["motor_lag"].si(vset["motor_lag"])
    if a.port + a.count - 1 > 65535:
        raise InputError(f"ports {a.port}..{a.port + a.count - 1}: the ports must stay below 65536", "--count")
    if abs(a.start[0] + (a.count - 1) * a.spacing) > 100.0:
        raise InputError(f"the last vehicle rests at x = {a.start[0] + (a.count - 1) * a.spacing:g} m: outside "
                         "+-100 m (--start, --count)", "--spacing")
    return server.serve(a.host, a.port, a.vehicle, a.seed, a.speed, tuple(a.start), a.vbat, a.duration,
                        count=a.count, spacing=a.spacing, latency_ms=a.latency_ms, loss=a.loss, verbose=a.verbose,
                        param_store=a.param_store, vehicle_overrides=ov, **positioning_fields(a, "firmware"))


def _fly_parser():
    from flatquat.crazyflie.groundstation import THRUST_MAX_PER_MOTOR
    ap = Parser(prog="flatquat fly", description="Fly a Crazyflie (or flatquat sim-server) with cflib.")
    ap.add_argument("--uri", default="udp://127.0.0.1:19850",
                    help="as cflib spells it: udp://127.0.0.1:19850 (flatquat sim-server: the default) or "
                         "radio://0/80/2M/E7E7E7E7E7 (a Crazyflie over a Crazyradio)")
    m = ap.add_mutually_exclusive_group()
    m.add_argument("--onboard", dest="onboard", action="store_true", default=True,
                   help="the app flies the uploaded trajectory (default)")
    m.add_argument("--offboard", dest="onboard", action="store_false",
                   help="the paper's set-up: position law and flat map here, roll/pitch/yaw rate/thrust sent")
    ap.add_argument("--setpoint", choices=["attitude", "full-state"], default="attitude",
                    help="offboard: attitude (the paper's set-up, the default) or full-state (the reference streamed "
                         "at --rate as crazyswarm's cmdFullState, cflib's send_full_state_setpoint: the app onboard "
                         "flies it)")
    t = ap.add_argument_group("trajectory")
    t.add_argument("--trajectory", metavar="FILE.csv", help="degree-7 pieces (33 columns, flatquat trajectory)")
    t.add_argument("--scenario", choices=["paper", "figure8", "hover"], default="figure8",
                   help="offboard without --trajectory: the reference (paper: Section 4.2)")
    t.add_argument("--period", type=PERIOD, default=4.0, metavar="S",
                   help="figure-eight period, s, 0.5-600 (offboard; default 4)")
    _add_coordinates(t, "onboard; default relative; absolute: the vehicle goes to the trajectory's start first")
    t.add_argument("--takeoff", type=HEIGHT, default=None, metavar="HEIGHT",
                   help="take-off height, m, 0-10 (default: the trajectory's start height)")
    _add_takeoff_duration(t, "2")
    t.add_argument("--hover-duration", type=real(0.0, 60.0, unit="s"), default=1.0, metavar="S",
                   help="hover after the take-off before the trajectory starts, s, 0-60 (default 1)")
    t.add_argument("--land-duration", type=RAMP, default=2.0, metavar="S",
                   help="duration of the high-level commander's landing, s, 0.1-60 (default 2)")
    _add_time_scale(t, "")
    s = ap.add_argument_group("safety")
    s.add_argument("--min-vbat", type=VBAT, default=3.6, metavar="V",
                   help="no take-off below this battery voltage, 3.0-4.2 (default 3.6)")
    s.add_argument("--geofence", action=fields(*((n, POSITION) for n in ("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX",
                                                                         "ZMAX"))),
                   help="a box in m, each within +-100 (the estimate's frame): a plan that leaves it is refused, "
                        "leaving it in flight lands")
    # state timeout: at least two of the 100 Hz log's 10 ms packets, at most 10 s (the link is lost long before);
    # connect timeout: up to 10 minutes (a TOC download without a cache takes seconds)
    s.add_argument("--state-timeout", type=real(0.02, 10.0, unit="s"), default=0.5, metavar="S",
                   help="s without state: the link is lost, stop sending, 0.02-10 (default 0.5)")
    s.add_argument("--no-arm", action="store_true", help="do not send the arming request")
    s.add_argument("--no-deadman", action="store_true",
                   help="onboard: do not feed the emergency-stop watchdog (a vanished client then leaves the "
                        "vehicle flying its trajectory and hovering, as the firmware does; with it the vehicle "
                        "stops within 1 s and locks after the flight until restarted)")
    s.add_argument("--connect-timeout", type=real(0.1, 600.0, unit="s"), default=10.0, metavar="S",
                   help="s to connect, 0.1-600 (default 10)")
    s.add_argument("--force", action="store_true",
                   help="fly a trajectory the pre-flight checks (those of flatquat simulate, on the crazyflie21 "
                        "vehicle and the vehicle's ctrlFq.mass) call infeasible or discontinuous")
    v = ap.add_argument_group("vehicle")
    # a Crazyflie-sized motor: 0.01 N to 1 N (the 2.1's 0.12 N, 0.18 N with the thrust-upgrade kit)
    v.add_argument("--thrust-max", type=real(0.01, 1.0, unit="N"), default=THRUST_MAX_PER_MOTOR, metavar="N",
                   help="N per motor at full PWM, 0.01-1 (THRUST_MAX; default the 2.1's; 0.18 with the "
                        "thrust-upgrade kit)")
    _add_app_param(v, "before the flight")
    o = ap.add_argument_group("output")
    # cflib's LogConfig sends its period in 10 ms units, 1 to 255 (cflib/crazyflie/log.py: int(period_in_ms / 10),
    # added only when 0 < period < 0xFF): 100 Hz down to 1000 / 2540 ms = 0.4 Hz
    o.add_argument("--rate", type=real(0.4, 100.0, unit="Hz"), default=100.0, metavar="HZ",
                   help="state log rate, Hz, 0.4-100 (offboard: the loop's, more than 2; default 100)")
    o.add_argument("--csv", metavar="FILE.csv", help="the flight's log")
    o.add_argument("--plot", metavar="DIR", help="the flight against the reference: flatquat simulate's figures")
    o.add_argument("--cache", metavar="DIR", help="cflib's TOC cache folder")
    return ap


def fly_main(argv: list[str]) -> int:
    a = _fly_parser().parse_args(argv)
    import logging
    from flatquat.crazyflie import groundstation as gs
    logging.basicConfig(level=logging.WARNING, format="flatquat fly: %(message)s")
    # cflib logs a link it cannot open with its traceback (udpdriver, crazyradio, open_link) before fly's own one
    # line says the same ("cannot connect: <cflib's first line>"): its own warnings are not the user's to read
    logging.getLogger("cflib").setLevel(logging.CRITICAL)
    if a.setpoint != "attitude" and a.onboard:
        raise InputError("a setpoint kind of the offboard flight: it needs --offboard", "--setpoint")
    from flatquat.crazyflie.simserver.commander_service import WDT_STABILIZE_MS
    if not a.onboard and a.rate <= 1000.0 / WDT_STABILIZE_MS:
        raise InputError(f"offboard, a setpoint goes at this rate, and the firmware levels the vehicle when the last "
                         f"is older than {WDT_STABILIZE_MS} ms (supervisor.c COMMANDER_WDT_TIMEOUT_STABILIZE): more "
                         f"than {1000.0 / WDT_STABILIZE_MS:g} Hz", "--rate")
    if a.geofence is not None and not all(a.geofence[i] < a.geofence[i + 3] for i in range(3)):
        raise InputError("each minimum must be below its maximum", "--geofence")
    app_params = app_params_from(a.app_param, check_names=False)     # the vehicle's TOC decides
    o = gs.FlyOptions(uri=a.uri, onboard=a.onboard, trajectory=a.trajectory, scenario=a.scenario, period=a.period,
                      time_scale=a.time_scale, relative=a.coordinates != "absolute", takeoff_height=a.takeoff,
                      takeoff_time=2.0 if a.takeoff_duration is None else a.takeoff_duration,
                      hover_time=a.hover_duration, land_time=a.land_duration, min_vbat=a.min_vbat,
                      geofence=tuple(a.geofence) if a.geofence else None, csv_path=a.csv, rate_hz=a.rate,
                      state_timeout=a.state_timeout, thrust_max_per_motor=a.thrust_max, cache=a.cache,
                      arm=not a.no_arm, deadman=not a.no_deadman, connect_timeout=a.connect_timeout, plot=a.plot,
                      app_params=app_params, force=a.force, setpoint=a.setpoint)
    try:
        r = gs.fly(o)
    except gs.FlyError as e:
        print(f"flatquat: error: {e}", file=sys.stderr)
        return 2
    except gs.LinkLost as e:
        print(f"flatquat fly: link lost ({e}): stopped sending; the vehicle's watchdog stops it", file=sys.stderr)
        return 1
    except KeyboardInterrupt:                    # before the take-off (in the air the flight lands: FlyError)
        print("flatquat: error: interrupted before the take-off: nothing flown", file=sys.stderr)
        return 2
    print(f"flatquat fly: {r.mode}: RMS position error {1e3 * r.rms_pos_err_m[0]:.1f}/{1e3 * r.rms_pos_err_m[1]:.1f}/"
          f"{1e3 * r.rms_pos_err_m[2]:.1f} mm (x/y/z; norm {1e3 * r.rms_pos_err_norm_m:.1f} mm, max "
          f"{1e3 * max(r.max_pos_err_m):.1f} mm) of the {r.source}, over "
          f"{(r.window_ms[1] - r.window_ms[0]) / 1000:.2f} s" + (f"; log {a.csv}" if a.csv else ""))
    att = r.attitude()
    print(f"flatquat fly: {r.mode}: max tilt {att['max_tilt_deg']:.1f} deg" +
          (f", attitude error against the app's reference RMS {att['rms_att_err_deg']:.2f} deg, max "
           f"{att['max_att_err_deg']:.2f} deg" if "rms_att_err_deg" in att else ""))
    stages, estimates = r.stage_shares(), r.estimates()
    if stages is not None:
        print(f"flatquat fly: {r.mode}: stages at the motors: the yaw gave way {100 * stages[0]:.3g} % of the logged "
              f"samples, the thrust (a descent, the yaw rate held at its bound) {100 * stages[1]:.3g} %")
    if estimates is not None:
        print(f"flatquat fly: {r.mode}: " + app_estimates_line(estimates))
    if a.plot:
        print("wrote " + ", ".join(gs.plot_flight(r, a.plot, o)))
    return 0
