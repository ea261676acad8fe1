"""The paper's figures redrawn from a closed-loop run: Fig. 2 (quaternion and reference), Fig. 3 (position with the
pushes), Fig. 5 (3D), plus a tracking-error plot. Small PNGs (for the README)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .loop import Run

DPI = 80


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path):
    """PNG quantised to a 64-colour palette (small files for the README)."""
    import io

    from PIL import Image
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=64, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def _pushlines(ax, pushes):
    for p in pushes or []:
        ax.axvline(p.t0, color="0.6", lw=0.8, ls=":")


def fig_quaternion(run: Run, path, title=""):
    """Fig. 2 style: q0..q3 (blue) and q_r (red dashed)."""
    plt = _plt()
    fig, axs = plt.subplots(4, 1, figsize=(6, 5.2), sharex=True)
    for i, ax in enumerate(axs):
        ax.plot(run.t, run.q_ref[:, i], "r--", lw=1.2, label="reference")
        ax.plot(run.t, run.q[:, i], "b-", lw=0.8, label="simulation")
        ax.set_ylabel(f"$q_{i}$")
        ax.grid(alpha=0.3)
    axs[0].legend(loc="lower right", fontsize=7)
    axs[-1].set_xlabel("t (s)")
    fig.suptitle(title or "Quaternion tracking (cf. Fig. 2)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fig_position(run: Run, path, pushes=None, title=""):
    """Fig. 3 style: x, y, z (blue) and reference (red dashed); pushes marked."""
    plt = _plt()
    fig, axs = plt.subplots(3, 1, figsize=(6, 4.6), sharex=True)
    for i, (ax, lab) in enumerate(zip(axs, "xyz")):
        ax.plot(run.t, run.ref.pos[:, i], "r--", lw=1.2, label="reference")
        ax.plot(run.t, run.pos[:, i], "b-", lw=0.8, label="simulation")
        _pushlines(ax, pushes)
        ax.set_ylabel(f"{lab} (m)")
        ax.grid(alpha=0.3)
    axs[0].legend(loc="lower right", fontsize=7)
    axs[-1].set_xlabel("t (s)")
    fig.suptitle(title or "Position with disturbances (cf. Fig. 3)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fig_error(run: Run, path, pushes=None, title=""):
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=(6, 2.6))
    for i, lab in enumerate("xyz"):
        ax.plot(run.t, 1e3 * run.pos_err[:, i], lw=0.8, label=lab)
    _pushlines(ax, pushes)
    ax.set_ylabel("error (mm)")
    ax.set_xlabel("t (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(title or "Position error xi_r - xi", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fig_3d(run: Run, path, title=""):
    """Fig. 5 style: 3D path and reference."""
    plt = _plt()
    fig = plt.figure(figsize=(5, 4.2))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(*run.ref.pos.T, "r--", lw=1.2, label="reference")
    ax.plot(*run.pos.T, "b-", lw=0.8, label="simulation")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=7)
    ax.set_title(title or "3D trajectory (cf. Fig. 5)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def all_figures(run: Run, outdir, prefix: str, pushes=None, label: str = "") -> list[str]:
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    sfx = f" ({label})" if label else ""
    paths = []
    for name, fn, kw in (("quaternion", fig_quaternion, {"title": "Quaternion tracking, cf. Fig. 2" + sfx}),
                         ("position", fig_position, {"pushes": pushes,
                                                     "title": "Position with pushes, cf. Fig. 3" + sfx}),
                         ("error", fig_error, {"pushes": pushes, "title": "Position error" + sfx}),
                         ("3d", fig_3d, {"title": "3D trajectory, cf. Fig. 5" + sfx})):
        p = out / f"{prefix}_{name}.png"
        fn(run, p, **kw)
        paths.append(str(p))
    return paths


def histogram(values: np.ndarray, path, xlabel: str, title: str):
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=(5, 3))
    ax.hist(values, bins=40, color="tab:blue", alpha=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("flights")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
