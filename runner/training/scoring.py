"""The score of an attempt, built from the thesis metrics (:mod:`kaxan.runner.common.metrics`).

Metric values (``metric_values``):

==================  ======  ==================================================================
time                s       time to complete every objective (NaN if not completed)
iae_depth           m s     IAE of the depth, ∫ |Z_d - z| dt (metrics.iae, time-varying Z_d)
iae_heading         deg s   IAE of the heading while heading hold is on, ∫ |wrap(psi_d - psi)| dt
path_deviation      m       time-mean horizontal distance from the exercise's reference path
                            (start -> gates, the marker, the circle, start -> target;
                            metrics.path_deviation)
effort              V s     ∫ (|V1| + |V2| + |V3| + |V4|) dt of the applied voltages
                            (metrics.control_effort: the FMU has no power model, so the
                            thesis' control effort stands in for the energy used)
contacts            -       touches of the seabed (outside a landing) and of structures
touchdown_speed     m/s     |w| at the touch-down of a landing objective
in_view             -       fraction of the circling time with the leg in the front camera
==================  ======  ==================================================================

Each ``[[exercise.score]]`` term turns one value into points: all of ``points`` at ``good``,
none at ``bad``, linear between (:meth:`kaxan.runner.formats.exercise.ScoreTerm.award`).  A
failed or unfinished attempt scores 0; its breakdown still shows what each term would give.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common import metrics

UNITS = {"time": "s", "iae_depth": "m·s", "iae_heading": "°·s", "path_deviation": "m", "effort": "V·s",
         "contacts": "", "touchdown_speed": "m/s", "in_view": ""}
NAMES = {"time": "time to complete", "iae_depth": "depth IAE (|Z_d - z| dt)",
         "iae_heading": "heading IAE (|psi_d - psi| dt)", "path_deviation": "mean path deviation",
         "effort": "thruster effort (sum |V| dt)", "contacts": "contacts",
         "touchdown_speed": "sink rate at touch-down", "in_view": "leg in front camera (time)"}


def metric_values(run) -> dict:
    """Every metric of :data:`UNITS` for an :class:`kaxan.runner.training.exercise.ExerciseRun`."""
    r = {k: np.asarray(v, dtype=float) for k, v in run.rec.items()}
    t = r["t"]
    out = {k: math.nan for k in UNITS}
    out["contacts"] = float(run.penalty_contacts)
    if run.state == "passed" and run.t_end is not None:
        out["time"] = float(run.t_end - t[0]) if t.size else math.nan
    if t.size >= 2:
        out["iae_depth"] = metrics.iae(t, r["z"], r["depth_ref"])
        out["iae_heading"] = metrics.iae(t, r["heading_error_deg"], 0.0)
        out["effort"] = metrics.control_effort(t, r["effort"])
        out["path_deviation"] = metrics.path_deviation(t, r["x"], r["y"], run.path)
    elif t.size == 1:
        out.update(iae_depth=0.0, iae_heading=0.0, effort=0.0,
                   path_deviation=float(metrics.distance_to_path(r["x"], r["y"], run.path)[0]))
    out.update(run.objective_metrics())
    return out


@dataclass
class TermResult:
    metric: str
    value: float
    points: float
    max_points: float
    good: float
    bad: float

    @property
    def name(self) -> str:
        return NAMES[self.metric]

    @property
    def unit(self) -> str:
        return UNITS[self.metric]

    def value_text(self) -> str:
        if not math.isfinite(self.value):
            return "--"
        if self.metric == "contacts":
            return f"{self.value:.0f}"
        if self.metric == "in_view":
            return f"{100 * self.value:.0f} %"
        return f"{self.value:.2f} {self.unit}".strip()


@dataclass
class Score:
    total: float
    max_points: float
    counted: bool                 # False: failed or unfinished -> total 0
    terms: list

    def text(self) -> str:
        return f"{self.total:.1f} / {self.max_points:.0f}"


def score(exercise, values: dict, passed: bool) -> Score:
    terms = [TermResult(t.metric, values.get(t.metric, math.nan), round(t.award(values.get(t.metric, math.nan)), 6),
                        t.points, t.good, t.bad) for t in exercise.score]
    total = round(sum(t.points for t in terms), 1) if passed else 0.0
    return Score(total=total, max_points=exercise.max_points, counted=passed, terms=terms)
