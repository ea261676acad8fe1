"""Figures of a closed-loop run, sized for a paper: the paper's Fig. 2 (quaternion and reference), Fig. 3 (position;
the pushes marked when there are any), Fig. 5 (3D), the tracking error, the attitude (roll, pitch, yaw in degrees
and the attitude error as an angle) and the commands (collective thrust, body torque, per-motor thrust).

Every figure is FIGSIZE_IN at DPI: 1600 x 1000 px as PNG, or vector (PDF, SVG: `fmt`). A panel whose signal is
(nearly) constant gets an axis span of at least its floor (`FLOORS`: 0.02 for a quaternion component, 2 mm of
error, 1 deg, ...), so that a component that is zero up to rounding is drawn as the flat line it is, not as
autoscaled 1e-16 noise.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from flatquat.sim.run import Run

FIGSIZE_IN = (10.0, 6.25)     # in: 1600 x 1000 px at DPI
DPI = 160
FORMATS = ("png", "pdf", "svg")

# Smallest y span (in the panel's unit) a panel is drawn with.
FLOORS = {"quaternion": 0.02, "position_m": 0.02, "error_mm": 2.0, "angle_deg": 1.0, "thrust_N": 0.01,
          "motor_N": 0.005}
TORQUE_FLOOR_FRAC = 0.01      # of m g * arm length: the torque panel's floor (N m)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _fmt_of(path) -> str:
    ext = Path(path).suffix.lstrip(".").lower()
    if ext not in FORMATS:
        raise ValueError(f"{path}: figure format must be one of {', '.join(FORMATS)} (by its extension)")
    return ext


def _save(fig, path):
    """PNG at DPI (1600 x 1000 px for FIGSIZE_IN), palette-quantised to 256 colours (lossless to the eye for line
    plots, a third of the size); PDF and SVG as vector."""
    fmt = _fmt_of(path)
    if fmt != "png":
        fig.savefig(path, format=fmt)
        return
    import io

    from PIL import Image
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def floor_ylim(ax, values, span: float, pad: float = 0.05) -> None:
    """Give `ax` a y range of at least `span` around the finite `values` (autoscaling stays when they span more)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return
    lo, hi = float(v.min()), float(v.max())
    if hi - lo >= span:
        return
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * (1.0 + pad)
    ax.set_ylim(mid - half, mid + half)


def _pushlines(ax, pushes):
    for p in pushes or []:
        ax.axvline(p.t0, color="0.6", lw=0.8, ls=":")


def _subplots(plt, n, title):
    fig, axs = plt.subplots(n, 1, figsize=FIGSIZE_IN, sharex=True, squeeze=False)
    fig.suptitle(title, fontsize=13)
    return fig, list(axs[:, 0])


def _finish(fig, axs):
    for ax in axs:
        ax.grid(alpha=0.3)
    axs[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def save(fig, path) -> str:
    """Write `fig` to `path` (format by the extension: FORMATS) and close it."""
    try:
        _save(fig, path)
    finally:
        _plt().close(fig)
    return str(path)


def build_quaternion(run: Run, title=""):
    """Fig. 2 style: q0..q3 (blue) and q_r (red dashed)."""
    plt = _plt()
    fig, axs = _subplots(plt, 4, title or "Quaternion tracking, cf. Fig. 2")
    for i, ax in enumerate(axs):
        ax.plot(run.t, run.q_ref[:, i], "r--", lw=1.4, label="reference $q_r$")
        ax.plot(run.t, run.q[:, i], "b-", lw=0.9, label="simulation $q$")
        ax.set_ylabel(f"$q_{i}$")
        floor_ylim(ax, np.r_[run.q[:, i], run.q_ref[:, i]], FLOORS["quaternion"])
    axs[0].legend(loc="lower right", fontsize=9)
    return _finish(fig, axs)


def position_title(pushes) -> str:
    """Fig. 3's title only with its pushes."""
    if pushes:
        at = ", ".join(f"{p.t0:g}" for p in pushes)
        return f"Position with pushes at {at} s, cf. Fig. 3"
    return "Position and reference"


def build_position(run: Run, pushes=None, title=""):
    """Fig. 3 style: x, y, z (blue) and reference (red dashed); pushes marked."""
    plt = _plt()
    fig, axs = _subplots(plt, 3, title or position_title(pushes))
    for i, (ax, lab) in enumerate(zip(axs, "xyz")):
        ax.plot(run.t, run.ref.pos[:, i], "r--", lw=1.4, label="reference")
        ax.plot(run.t, run.pos[:, i], "b-", lw=0.9, label="simulation")
        _pushlines(ax, pushes)
        ax.set_ylabel(f"{lab} (m)")
        floor_ylim(ax, np.r_[run.pos[:, i], run.ref.pos[:, i]], FLOORS["position_m"])
    axs[0].legend(loc="lower right", fontsize=9)
    return _finish(fig, axs)


def build_error(run: Run, pushes=None, title=""):
    """The position error xi_r - xi per axis and its norm, mm."""
    plt = _plt()
    fig, axs = _subplots(plt, 1, title or "Position error")
    ax = axs[0]
    e = 1e3 * run.pos_err
    for i, lab in enumerate("xyz"):
        ax.plot(run.t, e[:, i], lw=0.9, label=lab)
    ax.plot(run.t, np.linalg.norm(e, axis=1), "k-", lw=1.1, label="norm")
    _pushlines(ax, pushes)
    ax.set_ylabel(r"$\xi_r - \xi$ (mm)")
    floor_ylim(ax, e, FLOORS["error_mm"])
    ax.legend(fontsize=9, ncol=4)
    return _finish(fig, axs)


def build_3d(run: Run, title=""):
    """Fig. 5 style: 3D path and reference."""
    plt = _plt()
    fig = plt.figure(figsize=FIGSIZE_IN)
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(*run.ref.pos.T, "r--", lw=1.4, label="reference")
    ax.plot(*run.pos.T, "b-", lw=0.9, label="simulation")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=9)
    fig.suptitle(title or "3D trajectory, cf. Fig. 5", fontsize=13)
    fig.tight_layout()
    return fig


def euler_deg(q: np.ndarray) -> np.ndarray:
    """(N, 3) roll, pitch, yaw in deg of body-to-world quaternions (N, 4), scalar first: the Z-Y-X angles of (11)
    (atan2 form, the arcsine's argument clipped), yaw unwrapped so that a turn through 180 deg is drawn
    continuous."""
    q = np.asarray(q, dtype=float)
    q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    pitch = np.arcsin(np.clip(2.0 * (q0 * q2 - q3 * q1), -1.0, 1.0))
    yaw = np.unwrap(np.arctan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3)))
    return np.degrees(np.stack([roll, pitch, yaw], axis=1))


def build_attitude(run: Run, pushes=None, title=""):
    """Roll, pitch, yaw (deg) of the vehicle and of the reference attitude q_r, and the attitude error as one
    angle, 2 acos |<q, q_r>| (deg; q and -q are one rotation)."""
    from flatquat.sim.metrics import attitude_error_deg
    plt = _plt()
    fig, axs = _subplots(plt, 4, title or "Attitude: roll, pitch, yaw and the attitude error")
    a, ar = euler_deg(run.q), euler_deg(run.q_ref)
    for i, (ax, lab) in enumerate(zip(axs, ("roll", "pitch", "yaw"))):
        ax.plot(run.t, ar[:, i], "r--", lw=1.4, label="reference $q_r$")
        ax.plot(run.t, a[:, i], "b-", lw=0.9, label="simulation $q$")
        _pushlines(ax, pushes)
        ax.set_ylabel(f"{lab} (deg)")
        floor_ylim(ax, np.r_[a[:, i], ar[:, i]], FLOORS["angle_deg"])
    axs[0].legend(loc="lower right", fontsize=9)
    err = attitude_error_deg(run.q, run.q_ref)
    axs[3].plot(run.t, err, "k-", lw=0.9)
    _pushlines(axs[3], pushes)
    axs[3].set_ylabel("attitude error (deg)")
    floor_ylim(axs[3], np.r_[err, 0.0], FLOORS["angle_deg"])
    return _finish(fig, axs)


def motor_thrusts(run: Run, plant=None) -> tuple[np.ndarray, bool] | None:
    """(N, 4) per-motor thrust (N) and whether these are the vehicle's own (the firmware path logs them) or the
    Crazyflie allocation of the applied wrench (sim.allocation.motors_from_wrench); None without a motor model."""
    if run.info.get("motors_N") is not None:
        return np.asarray(run.info["motors_N"], dtype=float), True
    plant = plant if plant is not None else run.info.get("plant")
    if plant is None or not plant.motors:
        return None
    from flatquat.sim.allocation import motors_from_wrench
    w = run.wrench
    return np.array(motors_from_wrench(w[:, 0], w[:, 1], w[:, 2], w[:, 3], plant)).T, False


def commands_panels(run: Run, plant=None) -> list[str]:
    """The y labels of fig_commands' panels (what the figure shows, for the tests and the caption)."""
    labels = ["thrust T (N)", r"$\tau_x$ (N m)", r"$\tau_y$ (N m)", r"$\tau_z$ (N m)"]
    if motor_thrusts(run, plant) is not None:
        labels.append("motor thrust (N)")
    return labels


def build_commands(run: Run, pushes=None, title="", plant=None):
    """The controller's command and what the motors gave: collective thrust T (N), body torque tau (N m) per
    axis, and the four motor thrusts (N) against [0, THRUST_MAX] when the plant has motors."""
    plt = _plt()
    plant = plant if plant is not None else run.info.get("plant")
    labels = commands_panels(run, plant)
    fig, axs = _subplots(plt, len(labels), title or "Commands: thrust, body torque, motors")
    scale = plant.mass * plant.g * plant.arm_length if plant is not None else 1e-2
    floors = [FLOORS["thrust_N"]] + [TORQUE_FLOOR_FRAC * scale] * 3
    for i, ax in enumerate(axs[:4]):
        ax.plot(run.t, run.wrench_cmd[:, i], "r--", lw=1.1, label="commanded")
        ax.plot(run.t, run.wrench[:, i], "b-", lw=0.9, label="applied")
        _pushlines(ax, pushes)
        ax.set_ylabel(labels[i])
        floor_ylim(ax, np.r_[run.wrench_cmd[:, i], run.wrench[:, i]], floors[i])
    axs[0].legend(loc="lower right", fontsize=9, ncol=2)
    mt = motor_thrusts(run, plant)
    if mt is not None:
        m, own = mt
        ax = axs[4]
        for k in range(4):
            ax.plot(run.t, m[:, k], lw=0.9, label=f"m{k + 1}")
        if plant is not None:
            for y in (0.0, plant.thrust_max):
                ax.axhline(y, color="0.3", lw=0.8, ls="--")
        ax.set_ylabel(labels[4])
        floor_ylim(ax, m, FLOORS["motor_N"])
        ax.legend(loc="lower right", fontsize=9, ncol=4,
                  title=None if own else "allocation of the applied wrench", title_fontsize=8)
    return _finish(fig, axs)


FIGURES = ("quaternion", "position", "error", "attitude", "commands", "3d")
TITLES = {"quaternion": "Quaternion tracking, cf. Fig. 2", "error": "Position error",
          "attitude": "Attitude (roll, pitch, yaw) and attitude error", "commands": "Commands: thrust, body torque, motors",
          "3d": "3D trajectory, cf. Fig. 5"}          # position: position_title(pushes)


def title_of(name: str, pushes=None, label: str = "") -> str:
    """The title of figure `name`: what it shows, the pushes only when there are any, then ` (label)`."""
    base = position_title(pushes) if name == "position" else TITLES[name]
    return base + (f" ({label})" if label else "")


def build(name: str, run: Run, pushes=None, label: str = "", plant=None):
    """The matplotlib Figure `name` (FIGURES) of `run`, titled title_of(name, pushes, label); not saved."""
    title = title_of(name, pushes, label)
    if name == "quaternion":
        return build_quaternion(run, title=title)
    if name == "3d":
        return build_3d(run, title=title)
    if name == "commands":
        return build_commands(run, pushes=pushes, title=title, plant=plant)
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}: one of {', '.join(FIGURES)}")
    return {"position": build_position, "error": build_error, "attitude": build_attitude}[name](
        run, pushes=pushes, title=title)


def figure_path(outdir, prefix: str, name: str, fmt: str = "png") -> Path:
    return Path(outdir) / f"{prefix}_{name}.{fmt}"


def all_figures(run: Run, outdir, prefix: str, pushes=None, label: str = "", fmt: str = "png") -> list[str]:
    """Every figure of `run` into `outdir` as `<prefix>_<figure>.<fmt>` (FIGURES); titles end in ` (label)`.
    `prefix` should start with the input's stem (flatquat.cli_flight.plot_prefix) so that two inputs do not overwrite
    each other's figures."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    plant = run.info.get("plant")
    return [save(build(name, run, pushes=pushes, label=label, plant=plant), figure_path(out, prefix, name, fmt))
            for name in FIGURES]


def fig_3d(run: Run, path, title=""):
    """build_3d saved to `path`."""
    return save(build_3d(run, title=title), path)


def fig_error(run: Run, path, pushes=None, title=""):
    """build_error saved to `path`."""
    return save(build_error(run, pushes=pushes, title=title), path)


def build_histogram(values: np.ndarray, xlabel: str, title: str):
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=FIGSIZE_IN)
    ax.hist(values, bins=40, color="tab:blue", alpha=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("flights")
    ax.set_title(title, fontsize=13)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def histogram(values: np.ndarray, path, xlabel: str, title: str) -> str:
    return save(build_histogram(values, xlabel, title), path)
