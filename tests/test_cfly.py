"""flatquat fly's conventions (crazyflie/groundstation.py legacy_setpoint): the legacy setpoint it makes of a reference attitude
and thrust, packed by cflib's own Commander, is turned back by the firmware's decoding (the sim-server's
crtp_commander_rpyt.c) and the app's manual mode into the same reference attitude and thrust: signs, units and
the yaw-rate inversion checked end to end, not against a copy of themselves."""
from __future__ import annotations

import math
import socket

import numpy as np
import pytest
from cflib.crazyflie.commander import Commander

from flatquat.codegen import bindings
from flatquat.crazyflie import groundstation as cfly, simserver


class _Capture:
    """What cflib's Commander needs of a Crazyflie: send_packet (and the protocol version it asks)."""

    def __init__(self):
        self.sent = []

        class _Platform:
            @staticmethod
            def get_protocol_version():
                return 12
        self.platform = _Platform()

    def send_packet(self, pk):
        self.sent.append(bytes([pk.get_header()]) + bytes(pk.data))


def _server():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    srv = simserver.SimServer(vehicle="ideal", sock=s)
    c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    c.connect(s.getsockname())
    return srv, c


def _log(srv, name):
    return next(v for v in srv.logs if v.full == name).get()


def _euler(q):
    ffi, lib = bindings.load("float")
    rpy = ffi.new("float[3]")
    lib.fq_euler(ffi.new("float[4]", list(q)), rpy)
    return list(rpy)


def _q_ref(acc, yaw=0.0):
    ffi, lib = bindings.load("float")
    a = ffi.new("float[3]", list(acc))
    q = ffi.new("float[4]")
    T = ffi.new("float *")
    assert lib.fq_flat_map(a, math.sin(yaw / 2), 0.029, 9.81, q, T) == 0
    return list(q), T[0]


@pytest.mark.parametrize("acc", [(2.0, 0.0, 0.0), (0.0, -1.5, 0.5), (1.0, 1.0, -1.0)])
def test_legacy_setpoint_through_cflib_firmware_and_app_gives_back_the_reference(acc):
    q, T = _q_ref(acc)
    roll, pitch, yawrate, thrust = cfly.legacy_setpoint(q, T, yaw_now=0.0)
    cap = _Capture()
    com = Commander(cap)
    com.send_setpoint(0.0, 0.0, 0.0, 0)                      # unlock the thrust, as fly does
    com.send_setpoint(roll, pitch, yawrate, thrust)
    srv, c = _server()
    try:
        for raw in cap.sent:
            c.send(raw)
        srv._wait(0.02)
        srv.poll()
        for _ in range(3):
            srv.tick10()                                     # position ticks of the app's manual mode
        qr = [_log(srv, f"ctrlFq.qr{i}") for i in range(4)]
        # the app's reference attitude has (11)'s roll and pitch of q; its heading starts at the vehicle's (0)
        # and turns at the yaw rate sent (the legacy packet carries a rate: the heading loop closes on the PC),
        # YAW_GAIN times (11)'s yaw of q, over the 3 position ticks flown
        e_app, e_ref = _euler(qr), _euler(q)
        assert np.allclose(e_app[:2], e_ref[:2], atol=3e-6), (e_app, e_ref)
        assert e_app[2] == pytest.approx(3 * 0.01 * cfly.YAW_GAIN * e_ref[2], rel=1e-3, abs=1e-9)
        if abs(e_ref[2]) < 1e-7:
            assert np.allclose(qr, q, atol=2e-6), (qr, q)    # single-axis tilts: the same quaternion
        # the thrust the app took: legacy units back to N (65535 per 4 THRUST_MAX), to the unit's rounding
        assert srv.setpoint["thrust"] == thrust
        assert abs(thrust / 65535.0 * 4 * cfly.THRUST_MAX_PER_MOTOR - T) < 4 * 0.12 / 65535.0
    finally:
        c.close()
        srv.close()


def test_pitch_and_roll_signs_and_the_yaw_rate_turns_the_right_way():
    q, _ = _q_ref((2.0, 0.0, 0.0))                          # accelerate to +x: nose down about +y, pitch > 0
    roll, pitch, _, _ = cfly.legacy_setpoint(q, 0.3, 0.0)
    assert pitch > 5.0 and abs(roll) < 1e-4
    q, _ = _q_ref((0.0, 2.0, 0.0))                          # to +y: roll < 0 (right-hand about +x)
    roll, pitch, _, _ = cfly.legacy_setpoint(q, 0.3, 0.0)
    assert roll < -5.0 and abs(pitch) < 1e-4
    # heading reference 0.3 rad ahead (counter-clockwise): the app's heading reference must rise
    q, T = _q_ref((0.0, 0.0, 0.0), yaw=0.3)
    roll, pitch, yawrate, thrust = cfly.legacy_setpoint(q, T, yaw_now=0.0)
    assert yawrate < 0.0                                     # the legacy packet's yaw rate is inverted
    cap = _Capture()
    com = Commander(cap)
    srv, c = _server()
    try:
        com.send_setpoint(0.0, 0.0, 0.0, 0)                  # unlock the thrust
        com.send_setpoint(roll, pitch, yawrate, thrust)
        for raw in cap.sent:
            c.send(raw)
        srv._wait(0.02)
        srv.poll()
        for _ in range(40):                                   # 0.4 s (before the watchdog's 500 ms)
            srv.tick10()
        qr = [_log(srv, f"ctrlFq.qr{i}") for i in range(4)]
        yaw = 2 * math.atan2(qr[3], qr[0])
        assert yaw == pytest.approx(0.4 * cfly.YAW_GAIN * 0.3, rel=0.05)     # counter-clockwise, as asked
    finally:
        c.close()
        srv.close()


def test_thrust_units_are_clipped_to_the_firmware_range():
    q, _ = _q_ref((0.0, 0.0, 0.0))
    assert cfly.legacy_setpoint(q, 10.0, 0.0)[3] == cfly.LEGACY_THRUST_MAX      # 60000 (MAX_THRUST)
    assert cfly.legacy_setpoint(q, 0.0, 0.0)[3] == cfly.LEGACY_THRUST_MIN       # never the motors-off range


def test_every_log_block_has_a_period_cflib_can_send():
    """fly's log blocks at the slowest --rate (0.4 Hz: a 2500 ms state period; the attitude block at twice it, the
    estimates at ten times) stay within the 10-2540 ms cflib's LogConfig sends (in 10 ms units, 1 to 254); beyond it
    cflib raised "The log configuration is too large or has an invalid parameter" before the flight."""
    from types import SimpleNamespace
    from flatquat.crazyflie.flightlog import _log_blocks
    names = {"stateEstimate": dict.fromkeys(["x", "y", "z", "vx", "vy", "vz", "yaw", "qx", "qy", "qz", "qw"]),
             "ctrltarget": dict.fromkeys("xyz"), "sim": dict.fromkeys("xyz"),
             "ctrlFq": dict.fromkeys(["thrust", "status", "stage", "qr0", "errX", "eta1"])}
    cf = SimpleNamespace(log=SimpleNamespace(toc=SimpleNamespace(toc=names)))
    for rate in (0.4, 100.0):
        for offboard in (False, True):
            blocks = _log_blocks(cf, max(10, int(round(1000.0 / rate))), offboard)
            assert {b.name for b in blocks} >= {"state", "attitude", "estimates"}
            assert all(10 <= b.period_in_ms <= 2540 for b in blocks), [(b.name, b.period_in_ms) for b in blocks]
