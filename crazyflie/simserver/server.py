"""The simulated Crazyflie's server: cflib's UDP link (cflib/crtp/udpdriver.py), the dispatch of CRTP packets by
port to the services (crtp.c's crtpRxTask), the vehicle's loop in 10 ms steps (stabilizer.c's order:
the supervisor's setpoint, the controller on the vehicle, then the high-level commander and the log blocks), and
`serve`, what `flatquat sim-server` runs (its options: flatquat/cli.py).

One datagram is one CRTP packet: byte 0 the header (port << 4 | 0x0C | channel), then 0..30 bytes of payload; the
null packet 0xFF (cflib's scan probe) is answered 0xFF. The link's latency (each way, in vehicle ms, served on the
10 ms step) and packet loss are the server's. The vehicle's clock runs `--speed` times the wall clock.
"""
from __future__ import annotations

import logging
import math
import socket
import struct
import sys
import time

import numpy as np

from flatquat import vehicles

from flatquat.crazyflie.simserver.commander_service import Commander
from flatquat.crazyflie.simserver.console_service import Console
from flatquat.crazyflie.simserver.crtp_common import (CRTP_MAX_DATA, PORT_GENERIC, PORT_HL, PORT_LINK, PORT_LOC,
                                                      PORT_LOG, PORT_MEM, PORT_PARAM, PORT_PLATFORM, PORT_SETPOINT,
                                                      PORT_SUPERVISOR, Malformed, log)
from flatquat.crazyflie.simserver.highlevel_service import HighLevelCommander
from flatquat.crazyflie.simserver.link_service import LinkService
from flatquat.crazyflie.simserver.localization_service import Localization
from flatquat.crazyflie.simserver.log_service import LogService
from flatquat.crazyflie.simserver.memory_service import MemoryService
from flatquat.crazyflie.simserver.param_service import ParamService
from flatquat.crazyflie.simserver.supervisor_service import Supervisor
from flatquat.crazyflie.simserver.vehicle import HL_PERIOD_MS, Vehicle

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 19850       # cflib udpdriver _BASE_PORT
# platformConfigGetDeviceTypeName of each firmware platform (platform_cf2.c, platform_cf21bl.c: deviceTypeName)
DEVICE_NAMES = {"CF2": "Crazyflie 2.1", "CF21BL": "Crazyflie 2.1 Brushless"}


class SimServer:
    """One simulated Crazyflie on a UDP socket: the vehicle, one object per service (link and platform, param,
    log, commander, high-level commander, memory, supervisor) and the link between them and the client."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, vehicle: str = "crazyflie21",
                 seed: int = 0, speed: float = 1.0, start=(0.0, 0.0), vbat: float = 4.0,
                 duration: float | None = None, sock: socket.socket | None = None, latency_ms: int = 0,
                 loss: float = 0.0, param_store=None, vehicle_overrides=None, positioning: str | None = None,
                 bindings: str | None = None):
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"--speed {speed}: must be a finite number > 0")
        if latency_ms < 0 or not 0.0 <= loss < 1.0:
            raise ValueError("latency >= 0 ms and loss in [0, 1)")
        self.speed = speed
        self.duration = duration
        # the link's latency (each way, vehicle ms; served on the 10 ms step) and packet loss (each way)
        self.latency_ms, self.loss = int(latency_ms), float(loss)
        self.link_rng = np.random.default_rng([seed, 2])
        self.inq: list = []
        self.outq: list = []
        self.n_lost = 0
        self.last_rx_ms = None
        self.motors_on = False
        self.flight_top, self.flight_tilt = -math.inf, 0.0   # m, deg: while the motors are on
        estimator = None
        if positioning:          # the firmware's own filter, fed by the simulated positioning system
            from flatquat.crazyflie.compare import FirmwareEstimator, load_bindings
            estimator = FirmwareEstimator(load_bindings(bindings), positioning)
        self.veh = Vehicle(vehicle, seed, start, overrides=vehicle_overrides, estimator=estimator)
        self.ext_ignored = False
        self.sock = sock or socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if sock is None:
            self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.client = None
        self.n_ignored = 0
        send, veh = self.send, self.veh
        self.linked = False                     # a client has sent a CRTP packet (not only null probes)
        self.console = Console(send, lambda: self.linked and self.client is not None)
        self.console.print("SYS", "----------------------------")
        self.console.print("SYS", f"{DEVICE_NAMES[vehicles.get(veh.v.body).platform]} is up and running!")
        self.console.print("SIM", f"flatquat sim-server: the {vehicle} vehicle, seed {seed}, the out-of-tree "
                                  "controller (ctrlFq) flying")
        self.memory = MemoryService(send)
        self.highlevel = HighLevelCommander(send, veh, self.memory)
        self.supervisor = Supervisor(send, veh, self.highlevel.planner, self.console)
        self.commander = Commander(veh, self.supervisor, self.highlevel)
        self.link_service = LinkService(send, self.supervisor)
        try:
            self.param_service = ParamService(send, veh, self.supervisor, param_store)
        except ValueError:
            self.console.close()
            if sock is None:
                self.sock.close()                 # the port is free again for the corrected command
            raise
        self.log_service = LogService(send, veh, vbat, self.supervisor)
        self.localization = Localization(self.supervisor)
        self.handlers = {PORT_LINK: self.link_service.on_link, PORT_PLATFORM: self.link_service.on_platform,
                         PORT_PARAM: self.param_service.handle, PORT_LOG: self.log_service.handle,
                         PORT_SETPOINT: self.commander.on_legacy, PORT_GENERIC: self.commander.on_generic,
                         PORT_HL: self.highlevel.handle, PORT_MEM: self.memory.handle,
                         PORT_SUPERVISOR: self.supervisor.on_supervisor,
                         PORT_LOC: lambda ch, data: self.localization.handle(ch, data, self.veh.ms)}

    # -- the services' state, as read from outside ----------------------------------------------------------
    ms = property(lambda self: self.veh.ms)                               # 1 tick = 1 ms
    params = property(lambda self: self.param_service.entries)            # the parameter TOC (Var)
    logs = property(lambda self: self.log_service.entries)                # the log TOC (Var)
    log_blocks = property(lambda self: self.log_service.log_blocks)
    controller = property(lambda self: self.param_service.controller)     # stabilizer.controller
    setpoint = property(lambda self: self.commander.setpoint)             # the commander's held setpoint
    priority = property(lambda self: self.commander.priority)
    planner = property(lambda self: self.highlevel.planner)

    def effective_setpoint(self) -> tuple[dict, str]:
        """The setpoint the stabilizer uses after the supervisor (supervisorOverrideSetpoint)."""
        return self.commander.effective_setpoint()

    # -- I/O -------------------------------------------------------------------------------------------------
    def close(self) -> None:
        """The socket, and the console's hold on the server's logger (its warnings go to this console only while
        the server is open)."""
        self.console.close()
        self.sock.close()

    def send(self, port: int, channel: int, data: bytes) -> None:
        if self.client is None:
            return
        if len(data) > CRTP_MAX_DATA:
            raise AssertionError(f"reply of {len(data)} bytes on port {port}")     # a bug of this server
        raw = bytes([(port << 4) | 0x0C | channel]) + data
        if self.loss and self.link_rng.random() < self.loss:
            self.n_lost += 1
            return
        if self.latency_ms:
            self.outq.append((self.ms + self.latency_ms, raw, self.client))
            return
        self._sendto(raw, self.client)

    def _sendto(self, raw: bytes, addr) -> None:
        try:
            self.sock.sendto(raw, addr)
        except OSError as e:
            log.warning("send to %s failed: %s", addr, e)

    def handle(self, datagram: bytes, addr) -> None:
        """One datagram: one CRTP packet. Malformed or unknown: logged and ignored."""
        if not datagram:
            self._ignore("empty datagram")
            return
        self.client = addr
        self.last_rx_ms = self.ms
        header, data = datagram[0], bytes(datagram[1:])
        if header != 0xFF and not self.linked:  # a client's first packet (a scan's null probes are not one):
            self.linked = True                  # what the console printed until now goes to it
            self.console.flush()
        if header == 0xFF:                      # the null packet (scan probe, radio keep-alive)
            self.sock.sendto(b"\xff", addr)
            return
        port, channel = header >> 4, header & 0x03
        if len(data) > CRTP_MAX_DATA:
            self._ignore(f"port {port}: {len(data)} bytes of payload (at most {CRTP_MAX_DATA})")
            return
        handler = self.handlers.get(port)
        if handler is None:
            self._ignore(f"port {port} channel {channel}: no such service here")
            return
        try:
            handler(channel, data)
        except (Malformed, struct.error, IndexError, KeyError, ValueError, OverflowError) as e:
            self._ignore(f"port {port} channel {channel} {data.hex()}: {e}")

    def _ignore(self, what: str) -> None:
        self.n_ignored += 1
        log.warning("ignored: %s", what)

    # -- the loop --------------------------------------------------------------------------------------------
    def tick10(self) -> None:
        """10 ms of the vehicle: the supervisor's setpoint, the app on the vehicle; then, at the new time, the
        high-level commander's setpoint (what the next 10 ms fly, as the firmware's 100 Hz tick computes it) and
        the log blocks that are due (their state and their ctrltarget of one instant)."""
        while self.inq and self.inq[0][0] <= self.ms:                   # the link's latency, uplink
            self.handle(*self.inq.pop(0)[1:])
        sp, self.sp_status = self.effective_setpoint()
        self.veh.load_setpoint(sp)
        ext = self.localization.current(self.veh.ms)
        if self.veh.est is None:
            self.veh.external(*ext)
        elif ext[0] is not None and not self.ext_ignored:
            self.ext_ignored = True
            self.console.print("SIM", f"the external position is not used: the filter is fed by the simulated "
                                      f"{self.veh.estimator.positioning.name}")
        self.veh.step(HL_PERIOD_MS)
        on = self.veh.ctx.control.thrustSi > 0.0
        if on:                                           # what the flight reached, for the motors-off line
            q = self.veh.st.q
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2)))))
            self.flight_top = max(self.flight_top, self.veh.st.z[2])
            self.flight_tilt = max(self.flight_tilt, tilt)
        if on != self.motors_on:
            reached = f", highest z={self.flight_top:.3f} m, largest tilt {self.flight_tilt:.1f} deg" if not on else ""
            log.info("t=%.3f s: motors %s (%s, z=%.3f m%s; last packet from the client at t=%s s)", self.veh.t,
                     "on" if on else "off", self.sp_status, self.veh.st.z[2], reached,
                     "-" if self.last_rx_ms is None else f"{self.last_rx_ms / 1000:.3f}")
            self.motors_on = on
            self.flight_top, self.flight_tilt = -math.inf, 0.0
        self.commander.tick_high_level()
        self.veh.load_setpoint(self.effective_setpoint()[0])
        self.log_service.run_due()
        while self.outq and self.outq[0][0] <= self.ms:                 # the link's latency, downlink
            self._sendto(*self.outq.pop(0)[1:])

    def poll(self) -> None:
        while True:
            try:
                datagram, addr = self.sock.recvfrom(64)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionResetError:
                continue
            if datagram[:1] != b"\xff":
                if self.loss and self.link_rng.random() < self.loss:
                    self.n_lost += 1
                    continue
                if self.latency_ms:
                    self.inq.append((self.ms + self.latency_ms, datagram, addr))
                    continue
            self.handle(datagram, addr)

    def serve(self) -> int:
        wall0 = time.monotonic()
        while self.duration is None or self.veh.t < self.duration:
            self.poll()
            self.tick10()
            if not self.veh.finite:
                log.error("the vehicle's state left the finite numbers at t = %.3f s", self.veh.t)
                return 1
            ahead = self.veh.t / self.speed - (time.monotonic() - wall0)
            if ahead > 0:
                self._wait(ahead)
        return 0

    def _wait(self, seconds: float) -> None:
        """Sleep, answering packets as they come."""
        import select
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            r, _, _ = select.select([self.sock], [], [], left)
            if r:
                self.poll()


def serve(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, vehicle: str = "crazyflie21", seed: int = 0,
          speed: float = 1.0, start=(0.0, 0.0), vbat: float = 4.0, duration: float | None = None, count: int = 1,
          spacing: float = 0.5, latency_ms: int = 0, loss: float = 0.0, verbose: bool = False,
          param_store: str | None = None, vehicle_overrides: dict | None = None, positioning: str | None = None,
          bindings: str | None = None) -> int:
    """`flatquat sim-server` (its options in flatquat/cli.py): `count` vehicles on the ports port..port+count-1,
    seeds seed+i, resting `spacing` m apart along x, each in a process of its own (the app is one global instance
    per process); until Ctrl-C, SIGTERM or `duration` s of the vehicle's clock. A port that cannot be listened on:
    InputError naming --port. param_store: the JSON file of the stored parameters (vehicle i > 0: FILE.i); a file
    that is not one: InputError naming --param-store."""
    from flatquat.validate import InputError
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, format="flatquat sim-server: %(message)s")
    kw = dict(vehicle=vehicle, speed=speed, vbat=vbat, duration=duration, latency_ms=latency_ms, loss=loss,
              vehicle_overrides=vehicle_overrides, positioning=positioning, bindings=bindings)
    from flatquat.crazyflie.compare import BindingsMissing
    try:
        srv = SimServer(host, port, seed=seed, start=tuple(start), param_store=param_store, **kw)
    except BindingsMissing as e:
        raise InputError(str(e), "--bindings") from None
    except OSError as e:
        raise InputError(f"cannot listen on {host}:{port}: {e.strerror}", "--port") from None
    except ValueError as e:
        raise InputError(str(e), "--param-store") from None
    _banner(host, port, vehicle, seed, speed, latency_ms, loss, srv.veh)
    import signal
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))           # kill: the summary line still printed
    others = []
    if count > 1:                                                   # the other vehicles: one process each
        import multiprocessing
        ctx = multiprocessing.get_context("spawn")
        for i in range(1, count):
            store_i = None if param_store is None else f"{param_store}.{i}"
            p = ctx.Process(target=_serve_one, args=(host, port + i, seed + i, (start[0] + i * spacing, start[1]),
                                                     verbose, dict(kw, param_store=store_i)))
            p.start()
            others.append(p)
    try:
        return srv.serve()
    except KeyboardInterrupt:
        return 0
    finally:
        srv.close()
        for p in others:
            p.terminate()
            p.join(10)
        _summary(srv)


def _banner(host, port, vehicle, seed, speed, latency_ms, loss, veh=None) -> None:
    est = ""
    if veh is not None:
        est = (f", estimate: the firmware's filter with {veh.estimator.positioning.name}" if veh.est is not None
               else "" if veh.v.estimate == "white" else f", estimate: the filter's fitted error with {veh.v.estimate}")
    print(f"flatquat sim-server: udp://{host}:{port} ({vehicle}{est}, seed {seed}, {speed:g} x real time"
          + (f", latency {latency_ms} ms" if latency_ms else "") + (f", loss {loss:g}" if loss else "")
          + "); Ctrl-C stops", flush=True)


def _summary(srv: SimServer) -> None:
    print(f"flatquat sim-server: {srv.veh.t:.2f} s flown, {srv.n_ignored} packets ignored, {srv.n_lost} lost",
          flush=True)


def _serve_one(host, port, seed, start, verbose, kw) -> None:
    """One of the other vehicles of `serve(count=N)`, in its own process."""
    import signal
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, format="flatquat sim-server: %(message)s")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        srv = SimServer(host, port, seed=seed, start=start, **kw)
    except OSError as e:
        print(f"flatquat: error: --port: cannot listen on {host}:{port}: {e.strerror}", file=sys.stderr, flush=True)
        sys.exit(2)
    except ValueError as e:
        print(f"flatquat: error: --param-store: {e}", file=sys.stderr, flush=True)
        sys.exit(2)
    _banner(host, port, kw["vehicle"], seed, kw["speed"], kw["latency_ms"], kw["loss"])
    try:
        srv.serve()
    except KeyboardInterrupt:
        pass
    finally:
        srv.close()
        _summary(srv)
