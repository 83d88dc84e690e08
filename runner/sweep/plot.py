"""Metric-vs-parameter figures of a sweep (thesis Figs 4.1, 4.3, 4.5, 5.1, 5.3, 5.5).

One PNG per swept variable: one panel per metric, the metric against that
variable (a line through the points of a one-variable grid, a scatter
otherwise), with the reference (thesis) values as open markers when the spec
has a ``[reference]``.  Matplotlib with the Agg backend: no display needed.
"""
from __future__ import annotations

import math
from pathlib import Path

from .report import pair_with_reference
from .spec import SweepSpec


def plot_sweep(spec: SweepSpec, rows: list[dict], outdir: str | Path) -> list[Path]:
    """Write the figures into ``outdir``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..common.outputs import save_figure, writable_dir

    outdir = writable_dir(outdir)
    rows, ref_cols = pair_with_reference(spec, sorted(rows, key=lambda r: r["run_id"]))
    ref_label = (spec.reference or {}).get("label", "thesis")
    ok = [r for r in rows if r["status"] == "ok"]
    metrics = spec.metric_columns
    paths = []
    letters = "abcdefghijklmnopqrstuvwxyz"
    for var in spec.swept_names:
        if not all(isinstance(r[var], (int, float)) and not isinstance(r[var], bool) for r in rows):
            continue  # non-numeric axis: nothing sensible to put on an x axis
        n = len(metrics)
        ncols = min(n, 3)
        nrows = math.ceil(n / ncols)
        fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.4 * nrows), squeeze=False)
        others = [n for n in spec.swept_names if n != var]
        # a grid: one line per combination of the other axes (if few); random: a scatter
        groups: dict = {}
        for r in ok:
            groups.setdefault(tuple(r[n] for n in others), []).append(r)
        line = spec.sampling == "grid" and len(groups) <= 8
        if not line:
            groups = {(): ok}
        for i, m in enumerate(metrics):
            ax = axes[i // ncols][i % ncols]
            for key, members in groups.items():
                pts = sorted((r[var], r[m]) for r in members if not _nan(r[m]))
                if not pts:
                    continue
                xs, ys = zip(*pts)
                label = ", ".join(f"{n}={_short(v)}" for n, v in zip(others, key)) or "this model"
                ax.plot(xs, ys, "o-" if line else "o", ms=4, lw=1.2,
                        alpha=1.0 if line else 0.4, label=label)
            if line and len(groups) > 1:
                ax.legend(fontsize=7)
            if m in ref_cols:
                rp = sorted((r[var], r[m + "@ref"]) for r in rows if not _nan(r[m + "@ref"]))
                if rp:
                    xs, ys = zip(*rp)
                    ax.plot(xs, ys, "s--", mfc="none", ms=6, lw=0.8, color="C3", label=ref_label)
                ax.legend(fontsize=8)
            ax.set_xlabel(var)
            ax.set_ylabel(m)
            ax.set_title(f"({letters[i % 26]}) {m} vs {var}", fontsize=10)
            ax.grid(True, alpha=0.3)
        for j in range(n, nrows * ncols):
            axes[j // ncols][j % ncols].axis("off")
        title = (spec.reference or {}).get("title") or spec.name
        fig.suptitle(title, fontsize=11)
        fig.tight_layout()
        path = outdir / f"{spec.name}_{_safe(var)}.png"
        try:
            save_figure(fig, path, dpi=110)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths


def _short(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _nan(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
