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

The CSV is streamed (:func:`kaxan.runner.formats.telemetry.iter_telemetry`) and, beyond
:data:`PLOT_BUCKETS` x 4 rows, each curve is reduced to the first, smallest, largest and
last sample of each of :data:`PLOT_BUCKETS` equal slices of the run (the "M4" reduction: the
same pixels as drawing every sample at the figure's width, spikes included), so memory and
time do not grow with the length of the run.
Exit status: 0, or 2 when the CSV is missing or unusable.
"""
from __future__ import annotations

from pathlib import Path

from ..common.cliargs import path

#: slices per curve for long runs (the figures are 1000 px wide)
PLOT_BUCKETS = 2000
#: every column a figure draws
PLOT_COLUMNS = ("time", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                "u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot",
                "V1", "V2", "V3", "V4", "V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd",
                "F1", "F2", "F3", "F4", "depth_ref", "heading_ref", "heading_hold")


def add_arguments(p) -> None:
    p.add_argument("csv", type=path(), help="telemetry CSV written by `kaxan run`")
    p.add_argument("--out", type=path(), help="output folder (default: <csv without .csv>_plots)")
    p.add_argument("--title", help="title prefix of every figure")


class _M4:
    """Streaming M4 reduction of one curve: per slice of ``k`` rows, the first, min, max and
    last sample in time order (all rows kept when ``k`` <= 1)."""

    def __init__(self, k: int):
        import numpy as np

        self.k = k
        self._np = np
        self.t_parts, self.y_parts = [], []
        self._t, self._y = np.empty(0), np.empty(0)

    def add(self, t, y) -> None:
        np = self._np
        if self.k <= 1:
            self.t_parts.append(t)
            self.y_parts.append(y)
            return
        t, y = np.concatenate((self._t, t)), np.concatenate((self._y, y))
        full = len(t) // self.k * self.k
        if full:
            T, Y = t[:full].reshape(-1, self.k), y[:full].reshape(-1, self.k)
            finite = np.isfinite(Y)
            lo = np.where(finite, Y, np.inf).argmin(axis=1)
            hi = np.where(finite, Y, -np.inf).argmax(axis=1)
            idx = np.stack((np.zeros_like(lo), np.minimum(lo, hi), np.maximum(lo, hi),
                            np.full_like(lo, self.k - 1)), axis=1)
            rows = np.arange(len(T))[:, None]
            self.t_parts.append(T[rows, idx].ravel())
            self.y_parts.append(Y[rows, idx].ravel())
        self._t, self._y = t[full:], y[full:]

    def result(self):
        np = self._np
        parts_t, parts_y = self.t_parts + [self._t], self.y_parts + [self._y]
        return np.concatenate(parts_t), np.concatenate(parts_y)


def load_curves(csv_path: str | Path, columns=PLOT_COLUMNS, buckets: int = PLOT_BUCKETS) -> dict:
    """{column: (t, y)} of a telemetry CSV for plotting, M4-reduced when long (see module
    docstring); only ``columns`` are read.  TelemetryError if the file is not telemetry."""
    from ..formats.telemetry import count_rows, iter_telemetry

    rows = count_rows(csv_path)
    k = -(-rows // buckets) if rows > 4 * buckets else 1
    curves: dict = {}
    for block in iter_telemetry(csv_path, columns):
        if "time" not in block:
            break
        t = block["time"]
        for name, y in block.items():
            if name not in curves:
                curves[name] = _M4(k)
            curves[name].add(t, y)
    return {name: m4.result() for name, m4 in curves.items()}


def _six(data, names, units, title, deg_from=3):
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True)
    for i, name in enumerate(names):
        ax = axes[i % 3][i // 3]
        t, y = data[name]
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

    from ..common.outputs import save_figure, writable_dir
    from ..formats.telemetry import TelemetryError, telemetry_columns

    csv_path = Path(csv_path)
    names = telemetry_columns(csv_path)
    missing = [c for c in PLOT_COLUMNS if c not in names and c not in ("V1_cmd", "V2_cmd",
                                                                        "V3_cmd", "V4_cmd",
                                                                        "heading_hold")]
    if "time" in missing:
        raise TelemetryError(f"{csv_path}: no 'time' column (not a `kaxan run` telemetry file?)")
    if missing:
        raise TelemetryError(f"{csv_path}: not a `kaxan run` telemetry file: no column(s) "
                             f"{', '.join(missing)}")
    data = load_curves(csv_path)
    if "time" not in data or len(data["time"][0]) == 0:
        raise TelemetryError(f"{csv_path}: no rows to plot")
    out = writable_dir(Path(out_dir) if out_dir else csv_path.with_name(csv_path.stem + "_plots"))
    prefix = f"{title}: " if title else ""
    files = []

    def save(fig, name):
        try:
            files.append(save_figure(fig, out / name, {"the telemetry": csv_path}, dpi=100))
        finally:
            plt.close(fig)

    save(_six(data, ("x", "y", "z", "phi", "theta", "psi"), ("m", "deg"),
              prefix + "position eta (NED)"), "position.png")
    save(_six(data, ("u", "v", "w", "p", "q", "r"), ("m/s", "deg/s"),
              prefix + "velocity nu (body)"), "velocity.png")
    save(_six(data, ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"),
              ("m/s²", "deg/s²"), prefix + "acceleration nu_dot (body)"), "acceleration.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i in range(1, 5):
        a1.plot(*data[f"V{i}"], label=f"V{i}")
        if f"V{i}_cmd" in data:
            a2.plot(*data[f"V{i}_cmd"], label=f"V{i}_cmd")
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
        ax.plot(*data[f"F{i}"], label=f"F{i}")
    ax.set_ylabel("thrust [N]")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=4)
    ax.set_title(prefix + "thruster forces")
    fig.tight_layout()
    save(fig, "forces.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(*data["z"], label="Z")
    ax.plot(*data["depth_ref"], "--", label="Z_d")
    ax.invert_yaxis()  # NED: deeper is down
    ax.set_xlabel("t [s]")
    ax.set_ylabel("depth [m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(prefix + "depth controller: Z vs Z_d")
    fig.tight_layout()
    save(fig, "depth.png")

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(data["psi"][0], np.degrees(data["psi"][1]), label="psi")
    ax.plot(data["heading_ref"][0], np.degrees(data["heading_ref"][1]), "--", label="psi_d")
    if "heading_hold" in data and np.any(data["heading_hold"][1] == 0):
        t_hold, hold = data["heading_hold"]
        ax.fill_between(t_hold, 0, 1, where=hold == 0, transform=ax.get_xaxis_transform(),
                        alpha=0.1, color="red", label="heading hold off")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(prefix + "orientation controller: psi vs psi_d")
    fig.tight_layout()
    save(fig, "heading.png")
    return files


def main(args) -> int:
    files = plot_run(args.csv, args.out, args.title)   # errors: one line via common.command
    for f in files:
        print(f)
    return 0
