"""A coloured model of the state estimate's error, fitted to flights with the firmware's own filter in the loop
(sim.firmware.fly `estimator`): per axis of position, velocity and attitude, a first-order Gauss-Markov process
around a constant mean,

    e(t) = mean + x(t),   x' = -x / tau + w,   E[x(t) x(t + s)] = sd^2 exp(-|s| / tau),

with sd the standard deviation of the error about its mean and tau the lag at which its autocorrelation falls to
1/e. The fit is only a description: an error that follows the motion (a periodic trajectory) has an
autocorrelation that goes negative and back, which no Gauss-Markov process has (`acf_min` says how far).
crazyflie.compare.fit_estimate_model flies the flights and writes the fitted numbers.
"""
from __future__ import annotations

import numpy as np

from flatquat.sim.rotation import quat_mul


def gauss_markov_fit(x: np.ndarray, dt: float, max_lag_s: float | None = None) -> dict:
    """mean, sd (about the mean), rms, tau_s (the first lag where the autocorrelation of x - mean falls below 1/e;
    nan when it does not within max_lag_s, by default a quarter of the record: beyond it the estimate rests on too
    few pairs) and acf_min (the autocorrelation's minimum within that range) of the samples x taken every dt s."""
    x = np.asarray(x, dtype=float)
    mean = float(np.mean(x))
    d = x - mean
    sd = float(np.std(d))
    out = {"mean": mean, "sd": sd, "rms": float(np.sqrt(np.mean(np.square(x)))), "tau_s": float("nan"),
           "acf_min": float("nan")}
    if sd == 0.0 or len(d) < 4:
        return out
    n = len(d)
    m = min(n - 1, int(round((n * dt / 4.0 if max_lag_s is None else max_lag_s) / dt)))
    f = np.fft.rfft(d, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:m + 1] / (np.arange(n, n - m - 1, -1) * sd * sd)
    below = np.nonzero(acf < np.exp(-1.0))[0]
    if len(below):
        i = below[0]      # interpolated between the lags i - 1 and i
        a0, a1 = acf[i - 1], acf[i]
        out["tau_s"] = float(dt * (i - 1 + (a0 - np.exp(-1.0)) / (a0 - a1)))
    out["acf_min"] = float(np.min(acf))
    return out


def attitude_error(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """Rows: the rotation vector (rad, body frame) of q_true^-1 q_est, scalar-first quaternions (rows)."""
    qi = np.asarray(q_true, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])
    dq = np.stack(quat_mul(qi.T, np.asarray(q_est, dtype=float).T), axis=1)   # column-wise, every row at once
    dq = dq * np.where(dq[:, :1] < 0.0, -1.0, 1.0)
    s = np.linalg.norm(dq[:, 1:], axis=1, keepdims=True)
    ang = 2.0 * np.arctan2(s, dq[:, :1])
    return np.where(s > 0.0, dq[:, 1:] * ang / np.where(s > 0.0, s, 1.0), 0.0)


def estimate_errors(estimate_log: np.ndarray, log: np.ndarray) -> dict:
    """The estimate's error against the truth per logged row: pos, vel (m, m/s, world frame) and att (rad, body)
    as (rows, 3), from sim.firmware.FlightResult's estimate_log and log (same rows)."""
    return {"pos": estimate_log[:, 0:3] - log[:, 1:4], "vel": estimate_log[:, 3:6] - log[:, 4:7],
            "att": attitude_error(estimate_log[:, 6:10], log[:, 7:11])}


def fit_errors(errors: dict, dt: float) -> dict:
    """{quantity: [fit of axis x, y, z]} of `estimate_errors` sampled every dt s."""
    return {k: [gauss_markov_fit(e[:, j], dt) for j in range(3)] for k, e in errors.items()}


# -- the model a vehicle flies without the filter: `VehicleParams.estimate` names the positioning system ----------
WHITE = "white"      # no fitted model: the truth delayed (est_delay) plus white noise (pos_noise, ...) only
QUANTITIES = ("pos", "vel", "att")      # the order of the noise table's columns 6-14 (FQS_FW_NOISE_COLS)
HOVER, MOTION = "hover", "figure8_T4"   # the fitted cases (crazyflie.compare.FIT_CASES)


def model_file(vehicle: str, system: str):
    """vehicles/estimates/<vehicle>-<system>.json: the fit of `crazyflie.compare.fit_estimate_model`."""
    from pathlib import Path

    import flatquat.vehicles
    return Path(flatquat.vehicles.__file__).resolve().parent / "estimates" / f"{vehicle}-{system}.json"


class EstimateModel:
    """The fitted error of the firmware's filter fed by one positioning system, as a vehicle flies it without the
    filter: per axis of position, velocity and attitude (9 columns: m, m/s, rad)

        e(t) = s * bias + x_h(t) + gain * |a_ref(t)| * x_m(t)      (an axis that drifts: s * rate * t)

    with s a sign drawn per flight, x_h the hover's Gauss-Markov process (sd, tau of the hover fit) and x_m a unit
    one with the figure-eight's tau, scaled by the reference's acceleration: the filter's error grows with the
    acceleration its flight model does not see (the issue's first loop: 0.6 mm in hover, 8 mm in the fast laps).
    gain^2 = (sd_fig8^2 - sd_hover^2) / mean |a_ref|^2 over the figure-eight's window, so the model has the fitted
    RMS in both cases."""

    def __init__(self, vehicle: str, system: str):
        import json
        path = model_file(vehicle, system)
        try:
            fit = json.loads(path.read_text())
        except FileNotFoundError:
            raise ValueError(f"no estimate model of {system!r} for the vehicle {vehicle!r} ({path.name} is not in "
                             f"vehicles/estimates: fit one with `python -m flatquat.crazyflie.compare --bindings "
                             f"DIR --vehicle {vehicle} --positioning {system} --out {path.name}`)") from None
        self.vehicle, self.system, self.file, self.command = vehicle, system, path.name, fit["command"]
        h, m = fit["cases"][HOVER], fit["cases"][MOTION]
        col = lambda case, key: np.array([a[key] for q in QUANTITIES for a in case[q]])   # noqa: E731
        self.bias, self.sd, self.tau = col(h, "bias_rms"), col(h, "sd"), col(h, "tau_s")
        self.motion_tau = col(m, "tau_s")
        excess = np.maximum(col(m, "sd") ** 2 - self.sd ** 2, 0.0)
        self.gain = np.sqrt(excess / m["ref_acc_ms"])
        # An axis that drifts (no correlation time within an eighth of the hover's record, where a correlation time
        # can still be told from a drift: the yaw of a system that measures none, the gyro's residual bias
        # integrated; the Flow deck's horizontal position) is a drift from take-off instead, e = s * rate * t, its
        # rate that of the hover's RMS: rms^2 = rate^2 mean(t^2) over the window. In the figure-eight the filter
        # sees some of that yaw through the accelerations, which this does not model: there it errs high.
        t0, t1 = h["window_s"]
        self.drift = ~(self.tau <= (t1 - t0) / 8.0)
        self.rate = np.where(self.drift, col(h, "rms") / np.sqrt((t1 ** 3 - t0 ** 3) / (3.0 * (t1 - t0))), 0.0)
        for a in (self.bias, self.sd, self.gain):
            a[self.drift] = 0.0
        self.tau = np.where(self.drift, 1.0, self.tau)
        self.motion_tau = np.where(np.isfinite(self.motion_tau), self.motion_tau, 1.0)

    def process(self, seed: int, dt: float) -> "EstimateError":
        return EstimateError(self, seed, dt)


# The 1/e lag of the critically damped second-order process's autocorrelation (1 + w s) exp(-w s), in units of 1/w
SECOND_ORDER_LAG = 2.1461932206205825


class EstimateError:
    """One flight's draw of an EstimateModel, chunk after chunk: np.random.default_rng([seed, 4]) draws the bias
    signs, the processes' initial values (their stationary distribution) and the ticks, in that order.

    Each process is second order, critically damped (x'' = -2 w x' - w^2 x + noise, its autocorrelation
    (1 + w |s|) exp(-w |s|), which falls to 1/e at the fitted correlation time: w = 2.146 / tau), not first order:
    the filter's error is smooth (its output moves with its state), and a first-order process's 10 ms difference
    would be noise no filter's position has (measured on the figure-eight: a first-order model's position rate errs
    by hundreds of mm/s, the filter's by 80)."""

    def __init__(self, model: EstimateModel, seed: int, dt: float):
        self.m = model
        self.rng = np.random.default_rng([seed, 4])
        signs = self.rng.choice([-1.0, 1.0], 9)
        self.offset, self.rate = model.bias * signs, model.rate * signs
        tau = np.concatenate([model.tau, model.motion_tau])
        sd = np.concatenate([model.sd, np.ones(9)])
        self.a = np.exp(-SECOND_ORDER_LAG * dt / tau)      # the double pole of x[k] = 2a x[k-1] - a^2 x[k-2] + b w
        q = self.a ** 2
        self.b = sd * np.sqrt((1.0 - q) ** 3 / (1.0 + q))   # stationary variance b^2 (1 + q) / (1 - q)^3 = sd^2
        rho = 2.0 * self.a / (1.0 + q)                      # the lag-one autocorrelation
        y1 = self.rng.standard_normal(18) * sd
        y2 = rho * y1 + np.sqrt(1.0 - rho ** 2) * sd * self.rng.standard_normal(18)
        self.last = np.stack([y1, y2])                      # x[-1], x[-2]

    def chunk(self, t: np.ndarray, acc_norm: np.ndarray) -> np.ndarray:
        """(n, 9) errors for the n ticks at t (s from take-off) whose reference acceleration norm (m/s^2) is
        `acc_norm`."""
        from flatquat.sim.fw_module import load
        ffi, lib = load()
        w = np.ascontiguousarray(self.rng.standard_normal((len(acc_norm), 18)))
        y = np.empty_like(w)
        pw, py = ffi.cast("const double *", ffi.from_buffer(w)), ffi.cast("double *", ffi.from_buffer(y))
        for j in range(18):      # in C (sim/csrc/fqs_fw.c fqs_ar2): a recursion, tick after tick
            last = ffi.new("double[2]", [float(self.last[0, j]), float(self.last[1, j])])
            lib.fqs_ar2(pw, py, len(w), 18, j, float(self.a[j]), float(self.b[j]), last)
            self.last[:, j] = last[0], last[1]
        return (self.offset + self.rate * np.asarray(t)[:, None] + y[:, :9]
                + self.m.gain * np.asarray(acc_norm)[:, None] * y[:, 9:])
