"""`kaxan plot RUN.csv`: the thesis' figure set from a telemetry file (matplotlib, Agg).

Figures (thesis §3.6.6, Figs. 3.48-3.61, and ch. 4-5)::

    <out>/position.png       eta: x, y, z [m] and phi, theta, psi [deg]
    <out>/velocity.png       nu:  u, v, w [m/s] and p, q, r [deg/s]
    <out>/acceleration.png   nu_dot
    <out>/voltages.png       applied V1..V4 (as the thesis' voltage figures) and the
                             operator's commands V1_cmd..V4_cmd [V]
    <out>/forces.png         thruster forces F1..F4 [N]
    <out>/depth.png          Z vs Z_d (depth controller, ch. 4)
    <out>/heading.png        psi vs psi_d (orientation controller, ch. 5)

Example::

    kaxan plot runs/test-20261214-193000.csv --out runs/plots

Data columns carry the FMI names of kaxan.runner.formats.telemetry (``time``, ``depth_ref``,
``heading_ref``); t, Z_d and psi_d appear only as axis labels and legends.
Exit status: 0, or 2 when the CSV is missing or unusable.
"""
from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(p) -> None:
    p.add_argument("csv", help="telemetry CSV written by `kaxan run`")
    p.add_argument("--out", help="output folder (default: <csv without .csv>_plots)")
    p.add_argument("--title", help="title prefix of every figure")


def _six(data, names, units, title, deg_from=3):
    import matplotlib.pyplot as plt
    import numpy as np

    t = data["time"]
    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True)
    for i, name in enumerate(names):
        ax = axes[i % 3][i // 3]
        y = data[name]
        unit = units[i // 3]
        if i >= deg_from:
            y = np.degrees(y)
        ax.plot(t, y, lw=1.2)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_run(csv_path: str | Path, out_dir: str | Path | None = None, title: str | None = None) -> list[Path]:
    """Write the figure set of one run; return the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..formats.telemetry import read_telemetry

    csv_path = Path(csv_path)
    data = read_telemetry(csv_path)
    if "time" not in data:
        raise ValueError(f"{csv_path}: no 'time' column (not a `kaxan run` telemetry file?)")
    if len(data["time"]) == 0:
        raise ValueError(f"{csv_path}: no rows to plot")
    out = Path(out_dir) if out_dir else csv_path.with_name(csv_path.stem + "_plots")
    out.mkdir(parents=True, exist_ok=True)
    prefix = f"{title}: " if title else ""
    t = data["time"]
    files = []

    def save(fig, name):
        path = out / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        files.append(path)

    save(_six(data, ("x", "y", "z", "phi", "theta", "psi"), ("m", "deg"),
              prefix + "position eta (NED)"), "position.png")
    save(_six(data, ("u", "v", "w", "p", "q", "r"), ("m/s", "deg/s"),
              prefix + "velocity nu (body)"), "velocity.png")
    save(_six(data, ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"),
              ("m/s²", "deg/s²"), prefix + "acceleration nu_dot (body)"), "acceleration.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i in range(1, 5):
        a1.plot(t, data[f"V{i}"], label=f"V{i}")
        if f"V{i}_cmd" in data:
            a2.plot(t, data[f"V{i}_cmd"], label=f"V{i}_cmd")
    a1.set_ylabel("applied voltage [V]")
    a2.set_ylabel("operator command [V]")
    a2.set_xlabel("t [s]")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", ncol=4)
    fig.suptitle(prefix + "thruster voltages")
    fig.tight_layout()
    save(fig, "voltages.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i in range(1, 5):
        ax.plot(t, data[f"F{i}"], label=f"F{i}")
    ax.set_ylabel("thrust [N]")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=4)
    ax.set_title(prefix + "thruster forces")
    fig.tight_layout()
    save(fig, "forces.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(t, data["z"], label="Z")
    ax.plot(t, data["depth_ref"], "--", label="Z_d")
    ax.invert_yaxis()  # NED: deeper is down
    ax.set_xlabel("t [s]")
    ax.set_ylabel("depth [m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(prefix + "depth controller: Z vs Z_d")
    fig.tight_layout()
    save(fig, "depth.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(t, np.degrees(data["psi"]), label="psi")
    ax.plot(t, np.degrees(data["heading_ref"]), "--", label="psi_d")
    if "heading_hold" in data and np.any(data["heading_hold"] == 0):
        off = data["heading_hold"] == 0
        ax.fill_between(t, 0, 1, where=off, transform=ax.get_xaxis_transform(), alpha=0.1,
                        color="red", label="heading hold off")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(prefix + "orientation controller: psi vs psi_d")
    fig.tight_layout()
    save(fig, "heading.png")
    return files


def main(args) -> int:
    if not Path(args.csv).is_file():
        print(f"kaxan plot: {args.csv}: no such file", file=sys.stderr)
        return 2
    try:
        files = plot_run(args.csv, args.out, args.title)
    except (ValueError, KeyError) as exc:   # empty, truncated header, not telemetry
        print(f"kaxan plot: {args.csv}: {exc}", file=sys.stderr)
        return 2
    for f in files:
        print(f)
    return 0
