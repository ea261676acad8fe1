"""The log service of the simulated Crazyflie.

  port 5    log (log.c): TOC v2, blocks create/append (v2), start (v1 period x10 ms, v2 ms), stop, delete, reset;
            LOG_MAX_BLOCKS 16, LOG_MAX_OPS 128, LOG_MAX_LEN 26 bytes; data packets [id, 24-bit ms timestamp, ...]

Its TOC is the app's ctrlFq logs plus stateEstimate, stabilizer, ctrltarget, pm, kalman, supervisor, gyro, acc,
and the group `sim` (the simulator's true state: no real Crazyflie has it). The battery voltage pm.vbat (the
variable of pm_stm32f4.c) is a stand-in: `--vbat` volts lowered by the vehicle's thrust-sag fraction over its sag
time, VehicleParams.sag_frac/sag_time; not a battery model. Periods and timestamps are in the vehicle's clock.
"""
from __future__ import annotations

import errno
import math
import struct
from dataclasses import dataclass, field

from flatquat.crazyflie.simserver.crtp_common import PORT_LOG, Malformed, TocService, Var

LOG_MAX_BLOCKS, LOG_MAX_OPS, LOG_MAX_LEN = 16, 128, 26  # log.c
# log.c type codes
LOG_TYPES = {1: "<B", 2: "<H", 3: "<I", 4: "<b", 5: "<h", 6: "<i", 7: "<f", 8: "<e"}
STANDIN_LOG_CTYPE = {1: "uint8_t", 2: "uint16_t", 3: "uint32_t", 5: "int16_t", 7: "float"}


def log_bytes(x, ltype: int) -> bytes:
    """A log variable's value in the fetch type the client asked for, as logRunBlock converts it: float or FP16
    from the value (FP16 saturating to +-inf, as single2half), an integer type as the low bytes (little-endian)
    of the value converted to int (0 for a non-finite one)."""
    fmt = LOG_TYPES[ltype]
    if fmt in ("<f", "<e"):
        try:
            return struct.pack(fmt, float(x))
        except (OverflowError, struct.error):
            return struct.pack(fmt, math.copysign(math.inf, float(x)))
    v = int(x) if math.isfinite(float(x)) else 0
    return (v & 0xFFFFFFFF).to_bytes(4, "little")[:struct.calcsize(fmt)]


@dataclass
class LogBlock:
    ops: list = field(default_factory=list)     # [(Var, log type)]
    period_ms: int = 0
    next_ms: int = 0
    running: bool = False

    def length(self) -> int:
        return sum(struct.calcsize(LOG_TYPES[t]) for _, t in self.ops)


class LogService(TocService):
    """Port 5: `handle`; `run_due` sends the blocks that are due. Holds the blocks and the battery's voltage at
    start; the supervisor gives supervisor.info."""
    PORT = PORT_LOG
    LOG_TOC = True
    V1_REFUSAL = "log TOC command {cmd} (v1 TOC not served)"

    def __init__(self, send, veh, vbat0: float, supervisor):
        self.veh = veh
        self.vbat0 = vbat0
        self.supervisor = supervisor
        self.log_blocks: dict = {}
        super().__init__(send, self._toc())

    def info_tail(self) -> bytes:
        return struct.pack("<BB", LOG_MAX_BLOCKS, LOG_MAX_OPS)

    def vbat(self) -> float:
        v = self.veh.v
        frac = v.sag_frac * min(self.veh.t / v.sag_time, 1.0) if v.sag_time > 0 else 0.0
        return self.vbat0 * (1.0 - frac)

    def _toc(self) -> list:
        veh = self.veh
        ffi = veh.ffi
        st = veh.ctx.state
        se = veh.ctx.sensors
        logs = []
        for e in veh.app_logs:
            kind = e.type & 0xFF
            ptr = ffi.cast(f"{STANDIN_LOG_CTYPE[kind]} *", e.address)
            logs.append(Var("ctrlFq", ffi.string(e.name).decode(), kind, (lambda p=ptr: p[0])))
        F = 7
        for i, c in enumerate("xyz"):
            logs.append(Var("stateEstimate", c, F, lambda c=c: getattr(st.position, c)))
        for c in "xyz":
            logs.append(Var("stateEstimate", "v" + c, F, lambda c=c: getattr(st.velocity, c)))
        for c in ("roll", "pitch", "yaw"):
            logs.append(Var("stateEstimate", c, F, lambda c=c: getattr(st.attitude, c)))
        for c in "xyzw":
            logs.append(Var("stateEstimate", "q" + c, F, lambda c=c: getattr(st.attitudeQuaternion, c)))
        for c in ("roll", "pitch", "yaw"):
            logs.append(Var("stabilizer", c, F, lambda c=c: getattr(st.attitude, c)))
        logs.append(Var("stabilizer", "thrust", F, lambda: veh.ctx.control.thrustSi / (4 * veh.v.thrust_max)
                        * 65535.0))
        for c in "xyz":
            logs.append(Var("ctrltarget", c, F, lambda c=c: getattr(veh.sp.position, c)))
        for c in "xyz":
            logs.append(Var("gyro", c, F, lambda c=c: getattr(se.gyro, c)))
        for c in "xyz":
            logs.append(Var("acc", c, F, lambda c=c: getattr(se.acc, c)))
        logs += [Var("pm", "vbat", F, self.vbat), Var("pm", "state", 4, lambda: 0),
                 Var("supervisor", "info", 2, self.supervisor.info_bitfield)]
        for i, c in enumerate(("varPX", "varPY", "varPZ")):
            logs.append(Var("kalman", c, F, lambda i=i: veh.position_variance(i)))
        for c in "XYZ":      # estimator_kalman.c: the filter's position state S[KC_STATE_X..Z], m, world
            logs.append(Var("kalman", "state" + c, F, lambda c=c.lower(): getattr(st.position, c)))
        for i, c in enumerate("xyz"):
            logs.append(Var("sim", c, F, lambda i=i: veh.st.z[i]))     # the true state: simulator only
        logs.append(Var("sim", "motorsOn", 1, lambda: int(veh.ctx.control.thrustSi > 0.0)))
        return logs

    def handle(self, ch, data):
        if ch == 0:
            self.on_toc(data)
        elif ch == 1:
            cmd = data[0]
            if cmd == 5:                                                   # reset
                self.log_blocks.clear()
                self.send(PORT_LOG, 1, bytes([5, data[1] if len(data) > 1 else 0, 0]))
                return
            bid = data[1]
            if cmd in (6, 7):
                ret = self._create_append(bid, data[2:], create=cmd == 6)
            elif cmd == 2:
                ret = 0 if self.log_blocks.pop(bid, None) is not None else errno.ENOENT
            elif cmd in (3, 8):
                period = data[2] * 10 if cmd == 3 else struct.unpack("<H", data[2:4])[0]
                b = self.log_blocks.get(bid)
                if b is None:
                    ret = errno.ENOENT
                else:
                    b.period_ms, b.next_ms, b.running = period, self.veh.ms + period, period > 0
                    if period == 0:
                        self._send_block(bid, b)                          # single shot
                    ret = 0
            elif cmd == 4:
                b = self.log_blocks.get(bid)
                ret = errno.ENOENT if b is None else 0
                if b is not None:
                    b.running = False
            else:
                ret = errno.ENOEXEC
            self.send(PORT_LOG, 1, bytes([cmd, bid, ret]))
        else:
            raise Malformed("log channel")

    def _create_append(self, bid: int, ops: bytes, create: bool) -> int:
        if create:
            if bid in self.log_blocks:
                return errno.EEXIST
            if len(self.log_blocks) >= LOG_MAX_BLOCKS:
                return errno.ENOMEM
            self.log_blocks[bid] = LogBlock()
        b = self.log_blocks.get(bid)
        if b is None:
            return errno.ENOENT
        if len(ops) % 3:
            raise Malformed("log block variables come in 3 bytes (type, id)")
        for j in range(0, len(ops), 3):
            ltype, vid = ops[j] & 0x0F, struct.unpack("<H", ops[j + 1:j + 3])[0]
            if ltype not in LOG_TYPES:
                return errno.EINVAL
            if b.length() + struct.calcsize(LOG_TYPES[ltype]) > LOG_MAX_LEN:
                return errno.E2BIG
            if sum(len(x.ops) for x in self.log_blocks.values()) >= LOG_MAX_OPS:
                return errno.ENOMEM
            if vid >= len(self.entries):
                return errno.ENOENT                                       # (memory variables not served)
            b.ops.append((self.entries[vid], ltype))
        return 0

    def _send_block(self, bid: int, b: LogBlock) -> None:
        out = bytearray([bid]) + struct.pack("<I", self.veh.ms & 0xFFFFFF)[:3]
        for v, ltype in b.ops:
            out += log_bytes(v.get(), ltype)
        self.send(PORT_LOG, 2, bytes(out))

    def run_due(self) -> None:
        """The blocks that are due at the vehicle's time, each as often as its period has passed."""
        for bid, b in list(self.log_blocks.items()):
            while b.running and self.veh.ms >= b.next_ms:
                self._send_block(bid, b)
                b.next_ms += b.period_ms
