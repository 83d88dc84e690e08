"""`kaxan bench`'s coupled-system figures (issue 16): registered, and sensible on a short run.
(The convergence itself is tested in tests/test_tether.py; the figures are reported, not timed.)"""
from __future__ import annotations

import math

import pytest

from kaxan.runner import bench


@pytest.mark.slow
def test_the_system_figures_are_registered_and_come_out():
    from kaxan.runner.bench import system as system_bench

    assert bench.MEASUREMENTS["system_step_cost"][0] == "kaxan.runner.bench.system:measure_step_cost"
    assert bench.MEASUREMENTS["coupling_difference"][0] == \
        "kaxan.runner.bench.system:measure_coupling_difference"
    cost = system_bench.step_cost(seconds=0.3)
    for key in ("vehicle_alone_steps_per_s", "tether_alone_steps_per_s", "system_jacobi_steps_per_s",
                "system_gs_steps_per_s", "system_gs_cost_x_vehicle"):
        assert cost[key][0] > 0, key
    # the ratios are of the rates of the same run (timing itself is kaxan bench's, not a test's)
    for c, name in (("gs", "system_gs"), ("jacobi", "system_jacobi")):
        assert cost[f"system_{c}_cost_x_vehicle"][0] == pytest.approx(
            cost["vehicle_alone_steps_per_s"][0] / cost[f"{name}_steps_per_s"][0])
    diff = system_bench.coupling_difference(seconds=0.3, long_seconds=0.3)
    assert diff["jacobi_vs_gs_max_position_m"][0] >= 0
    for c in ("jacobi", "gs"):
        for h in ("20", "10", "5", "2.5"):
            assert math.isfinite(diff[f"{c}_error_{h}ms_m"][0])
