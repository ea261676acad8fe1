"""The vehicle behind the simulated Crazyflie: the firmware path of `flatquat simulate` (sim.firmware,
sim/csrc/fqs_fw.h) stepped chunk by chunk under the held setpoint_t (stabilizer_types.h) of the commander.

The out-of-tree app's controllerOutOfTree runs in the loop at 1 kHz on the vehicle (`crazyflie21` by default, or
`ideal`), fed the held setpoint (fqs_fw_run_t.setpoint) in 10 ms chunks, the estimate and the filtered sensors out
of each chunk (fqs_fw_ctx_t.state, .sensors). What the simulation adds that a firmware does not have: the ground
(z = 0: resting there, the ground's reaction, the weight less the thrust's vertical part, acts on the body over
each 10 ms chunk, so the accelerometer reads 1 G as on a table; a vehicle below it is put back on it, level, at
rest). The vehicle's clock: 1 tick = 1 ms.
"""
from __future__ import annotations

import math

import numpy as np

HL_PERIOD_MS = 10                                       # RATE_HL_COMMANDER 100 Hz


class Vehicle:
    """The firmware path (sim.firmware.fly's loop) stepped chunk by chunk under a held setpoint_t, from rest on
    the ground at `start` (x, y) m. Same plant, vehicle, draws and per-tick noise stream (seed) as `flatquat
    simulate` on that vehicle (the trajectory, flown when the client says, meets that stream at another tick)."""

    def __init__(self, vehicle: str = "crazyflie21", seed: int = 0, start=(0.0, 0.0), dt: float = 1e-3,
                 overrides: dict | None = None, estimator=None):
        """estimator: None (the vehicle's estimate model) or the firmware's own filter fed by a positioning system
        (sim.firmware.fly `estimator`: crazyflie.compare.FirmwareEstimator), initialised at the resting pose."""
        from flatquat.sim import firmware
        from flatquat.sim.cloop import plant_struct
        from flatquat.sim.simulation import SimOptions, build_plant, build_vehicle
        o = SimOptions(profile="crazyflie", vehicle=vehicle, seed=seed, vehicle_overrides=dict(overrides or {}))
        self.v = v = build_vehicle(o)
        pp = build_plant(o)
        self.pp = pp.replace(motors=False, motor_lag=0.0 if v.rotor_tau > 0 else v.motor_lag)
        self.ffi, self.lib = ffi, lib = firmware.load()
        self._set_platform = firmware.set_platform
        self.ps = plant_struct(ffi, self.pp, ())
        self.draws = firmware.Draws.of(v, seed)
        self.vs = firmware.vehicle_struct(ffi, v, self.draws)
        self.sd = firmware.noise_sd(v)
        self.rng = np.random.default_rng([seed, 1])
        # the vehicle's fitted estimate model (None: white, or the firmware's filter makes the estimate)
        self.coloured = firmware.estimate_error(v, seed, dt) if estimator is None else None
        self.dt = dt
        self.st = ffi.new("fqs_state_t *")
        self.st.z = [start[0], start[1], 0.0] + [0.0] * 10       # at rest on the ground, motors off
        self.st.q = [1.0, 0.0, 0.0, 0.0]
        self.ctx = ffi.new("fqs_fw_ctx_t *")
        self.estimator, self.est = estimator, None
        if estimator is not None:
            self.est = firmware.bind_estimator(ffi, lib, estimator, v, list(self.st.z), tuple(self.st.q), dt, seed)
            self.ctx.estimator = self.est
            self.est_rng = np.random.default_rng([seed, 2])     # as a flight of `flatquat simulate`
        self.run = ffi.new("fqs_fw_run_t *")
        self.sp = ffi.new("setpoint_t *")                          # the null setpoint
        self.run.dt = dt
        self.run.log_every = 1
        self.run.ref = self.run.noise = self.run.log = ffi.NULL
        self.run.est_noise = self.run.est_log = ffi.NULL
        self.run.setpoint = self.sp
        self.k = 0
        self.finite = True
        self.run.k0, self.run.n_ticks = 0, 0
        self._ground(HL_PERIOD_MS)
        firmware.set_platform(lib, v)               # the app built for this vehicle file (a per-process setting)
        self.app = firmware.AppController()
        self.app.init()                             # the app from boot
        self.app.bind(ffi, self.ctx.controller)
        lib.fqs_fw_run(self.ps, self.vs, self.st, self.ctx, self.run)   # no tick: the sensors at rest
        self.app_params = self._table(lib.fq_standin_param_group_ctrlFq())
        self.app_logs = self._table(lib.fq_standin_log_group_ctrlFq())

    def _table(self, t) -> list:
        out, i = [], 0
        while t[i].name != self.ffi.NULL:
            out.append(t[i])
            i += 1
        return out

    @property
    def t(self) -> float:
        return self.k * self.dt

    @property
    def ms(self) -> int:
        return self.k          # 1 tick = 1 ms

    def _ground(self, n: int) -> None:
        """On the ground (z <= 0): the ground's reaction for the next n ticks, the weight less the thrust's vertical
        part (never pulling), as a force on the body (the plant's push slot 0): the vehicle rests, and the
        accelerometer reads what a resting one does (1 G up), not free fall."""
        z, q, ps = self.st.z, self.st.q, self.ps
        if z[2] > 1e-9:
            ps.n_push = 0
            return
        r33 = q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3]
        thrust = z[9] if self.pp.motor_lag > 0.0 else self.ctx.w_cmd[0]
        ps.n_push = 1
        ps.push_t0[0], ps.push_dur[0] = self.k * self.dt, n * self.dt
        ps.push_f[0] = [0.0, 0.0, max(0.0, self.pp.mass * self.pp.g - thrust * r33)]

    def external(self, pos=None, quat=None) -> None:
        """The external position (m) and attitude (scalar first) the estimate takes over the next steps (None: the
        modelled estimate; sim/csrc/fqs_fw.h ext_pos, ext_quat)."""
        ffi = self.ffi
        self._ext_pos = ffi.new("double[3]", list(pos)) if pos is not None else None
        self._ext_quat = ffi.new("double[4]", list(quat)) if quat is not None else None
        self.run.ext_pos = self._ext_pos if pos is not None else ffi.NULL
        self.run.ext_quat = self._ext_quat if quat is not None else ffi.NULL

    def step(self, n: int) -> None:
        """n ticks under self.sp (resting on the ground's reaction when there), then the ground's clamp."""
        ffi = self.ffi
        self._ground(n)
        nz = None
        if np.any(self.sd > 0) or self.coloured is not None:
            nz = self.rng.standard_normal((n, len(self.sd))) * self.sd
            if self.coloured is not None:   # the part that grows with the acceleration: the setpoint's (held)
                a = self.sp.acceleration
                t = (self.k + np.arange(n)) * self.dt
                nz[:, 6:15] += self.coloured.chunk(t, np.full(n, math.sqrt(a.x * a.x + a.y * a.y + a.z * a.z)))
            nz = np.ascontiguousarray(nz)
            self.run.noise = ffi.cast("const double *", ffi.from_buffer(nz))
        en = None
        if self.est is not None:     # the positioning system's draws of these ticks
            en = np.ascontiguousarray(self.est_rng.standard_normal((n, self.lib.FQS_EST_NOISE_COLS)))
            self.run.est_noise = ffi.cast("const double *", ffi.from_buffer(en))
        self.run.k0, self.run.n_ticks = self.k, n
        self._set_platform(self.lib, self.v)        # another flight in this process may have built it for another
        rc = self.lib.fqs_fw_run(self.ps, self.vs, self.st, self.ctx, self.run)
        self.run.noise = self.run.est_noise = ffi.NULL
        self.k += n
        if rc != 0:
            self.finite = False
            return
        z = self.st.z
        if z[2] < 0.0:                                   # the ground: rest on it, level, keeping the heading
            q = self.st.q
            yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]))
            z[2] = 0.0
            for i in range(3, 9):
                z[i] = 0.0
            self.st.q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


    def position_variance(self, axis: int) -> float:
        """m^2: what the estimate's position error on `axis` is expected to be (kalman.varPX..Z): the white noise's
        and the fitted model's (its coloured part and its bias) variance; with the firmware's filter, its own
        covariance P of that state."""
        if self.est is not None:
            return float(self.estimator.position_variance(axis))
        var = self.v.pos_noise ** 2
        if self.coloured is not None:
            var += self.coloured.m.sd[axis] ** 2 + self.coloured.m.bias[axis] ** 2
        return float(var)

    def truth(self):
        z = self.st.z
        return [z[0], z[1], z[2]]

    def load_setpoint(self, sp: dict) -> None:
        """The commander's setpoint (a dict: mode per axis, position, velocity, ...) into the setpoint_t the
        app's next ticks read."""
        lib, c = self.lib, self.sp
        modes = {"abs": lib.modeAbs, "velocity": lib.modeVelocity}
        for axis in ("x", "y", "z", "roll", "pitch", "yaw", "quat"):
            setattr(c.mode, axis, modes[sp["mode"][axis]] if axis in sp["mode"] else lib.modeDisable)
        for name in ("position", "velocity", "acceleration", "jerk"):
            v = getattr(c, name)
            v.x, v.y, v.z = sp[name]
        c.attitude.roll, c.attitude.pitch, c.attitude.yaw = sp["attitude"]
        c.attitudeRate.roll, c.attitudeRate.pitch, c.attitudeRate.yaw = sp["attitudeRate"]
        q = c.attitudeQuaternion                       # x, y, z, w as setpoint_t holds it
        q.x, q.y, q.z, q.w = sp.get("attitudeQuaternion", (0.0, 0.0, 0.0, 1.0))
        c.thrust = sp["thrust"]
        c.velocity_body = bool(sp["velocity_body"])
