"""FMU swap: `kaxan run --fmu OTHER.fmu` with an FMU built with other parameters.

The variant is compiled by rumoca from a copy of modelica/ with one added model,
``extends KaxanROV(m = 2 m0, volume = 2 volume0)`` inside ``KaxanROV.Export`` (twice as heavy, still
neutrally buoyant).  Prediction, independent of both FMUs and of the runner: at rest
(nu = 0, eta = eta0, no current) C and D vanish, so thesis eq. 3.16 gives

    nu_dot(0) = M^-1 (B F - g(eta0)),   M = M_RB (eq. 2.11) + M_A,   g eq. 2.16,

evaluated here with numpy from each FMU's own parameter start values and its first thrust
output F; the surge accelerations then differ by the ratio of the M matrices.  Second, the
depth-controller scenario: the heavier vehicle must be deeper behind at t = 4 s.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from kaxan.runner import cli
from kaxan.runner.formats.telemetry import read_telemetry
from runner_helpers import REPO, require_kaxan_fmu

VARIANT = """within KaxanROV.Export;
model HeavyKaxanROV "KaxanROV with twice the mass and volume (test variant)"
  extends KaxanROV(m = {m}, volume = {volume});  // Export.KaxanROV, found first in scope
end HeavyKaxanROV;
"""


def skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]], float)


def start_values(fmu: Path) -> dict:
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.type == "Real" and v.start is not None}


def predicted_nu_dot0(p: dict, F) -> np.ndarray:
    """M^-1 (B F - g(eta0)) at rest, from the thesis/Fossen formulas (eq. 2.11, 2.16, 2.17)."""
    m, rG, rB = p["m"], np.array([p["xG"], p["yG"], p["zG"]]), np.array([p["xB"], p["yB"], p["zB"]])
    M_RB = np.block([[m * np.eye(3), -m * skew(rG)], [m * skew(rG), np.diag([p["Ix"], p["Iy"], p["Iz"]])]])
    M_A = -np.diag([p[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")])
    phi, theta = p["phi_start"], p["theta_start"]
    W, B = m * p["g"], p["rho"] * p["g"] * p["volume"]
    sth, cth, sph, cph = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    xG, yG, zG = rG
    xB, yB, zB = rB
    g = np.array([(W - B) * sth, -(W - B) * cth * sph, -(W - B) * cth * cph,
                  -(yG * W - yB * B) * cth * cph + (zG * W - zB * B) * cth * sph,
                  (zG * W - zB * B) * sth + (xG * W - xB * B) * cth * cph,
                  -(xG * W - xB * B) * cth * sph - (yG * W - yB * B) * sth])
    d = [np.array([1.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])]
    r = [np.array([p[f"r{i}x"], p[f"r{i}y"], p[f"r{i}z"]]) for i in range(1, 5)]
    Bm = np.column_stack([np.concatenate([d[i], np.cross(r[i], d[i])]) for i in range(4)])
    return np.linalg.solve(M_RB + M_A, Bm @ np.asarray(F, float) - g)


@pytest.fixture(scope="module")
def heavy_fmu(tmp_path_factory):
    base = require_kaxan_fmu()
    from kaxan.runner.build.command import BuildError, find_rumoca

    try:
        rumoca = find_rumoca()
    except BuildError as exc:
        pytest.skip(str(exc))
    if shutil.which("cmake") is None:
        pytest.skip("cmake not available")
    p0 = start_values(base)
    tmp = tmp_path_factory.mktemp("swap")
    pkg = tmp / "KaxanROV"
    shutil.copytree(REPO / "modelica" / "KaxanROV", pkg)
    (pkg / "Export" / "HeavyKaxanROV.mo").write_text(
        VARIANT.format(m=repr(2 * p0["m"]), volume=repr(2 * p0["volume"])))
    with open(pkg / "Export" / "package.order", "a") as f:
        f.write("HeavyKaxanROV\n")
    return base, build_fmu(rumoca, pkg / "package.mo", "KaxanROV.Export.HeavyKaxanROV", tmp)


def build_fmu(rumoca, source: Path, model: str, tmp: Path) -> Path:
    """The steps of `kaxan build` (kaxan.runner.build.command) for one model outside fmus/manifest.toml:
    rumoca -> unpacked source FMU, linux64 binary, zip.  (build.compile_sources also
    normalises, which needs the sources inside the repository; the test variant lives in
    a temporary copy.)  rumoca itself: README.md "Rebuilding the FMUs", tools/build-rumoca."""
    from kaxan.runner.build import command as build

    spec = build.FmuSpec(name="KaxanHeavy", model=model, source=source)
    fmu_dir = build.run_rumoca(rumoca, spec, tmp / "rumoca")
    build.build_binary(fmu_dir)
    target = tmp / "KaxanHeavy.fmu"
    build.write_fmu(fmu_dir, target)
    return target


def run_cli(fmu, csv, *extra):
    rc = cli.main(["run", "--fmu", str(fmu), "--headless", "--speed", "0", "--no-stream",
                   "--no-plots", "--quiet", "--telemetry", str(csv), *extra])
    assert rc == 0
    return read_telemetry(csv)


@pytest.mark.slow
def test_heavier_fmu_gives_the_predicted_initial_acceleration(heavy_fmu, tmp_path):
    base, heavy = heavy_fmu
    pb, ph = start_values(base), start_values(heavy)
    assert ph["m"] == pytest.approx(2 * pb["m"]) and ph["volume"] == pytest.approx(2 * pb["volume"])
    scenario = str(REPO / "scenarios" / "constant-force.toml")   # V1 = V2 = 2.5 V, holds off
    result = {}
    for name, fmu, p in (("base", base, pb), ("heavy", heavy, ph)):
        d = run_cli(fmu, tmp_path / f"{name}.csv", "--scenario", scenario,
                    "--step", "0.0001", "--duration", "0.001")
        # t = 0.1 ms: nu still ~ 0, so C(nu) nu and D(nu) nu are negligible (the calibrated
        # yaw damping, N_r / (Iz - N_rdot) = 5.3 1/s, changes r_dot by 0.05 % by then)
        k = 1
        F = [d[f"F{i}"][k] for i in range(1, 5)]
        assert F[0] > 0 and F[2] == 0.0 and F[3] == 0.0
        nu_dot = np.array([d[n][k] for n in ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot")])
        pred = predicted_nu_dot0(p, F)
        assert nu_dot == pytest.approx(pred, rel=2e-3, abs=1e-6)
        result[name] = (nu_dot, F)
    # same thrust, heavier body: surge acceleration scales with the M_11 entries
    assert result["heavy"][1] == pytest.approx(result["base"][1])
    ratio = result["heavy"][0][0] / result["base"][0][0]
    assert ratio == pytest.approx((pb["m"] - pb["X_udot"]) / (ph["m"] - ph["X_udot"]), rel=5e-3)
    assert ratio < 0.8


@pytest.mark.slow
def test_heavier_fmu_has_a_slower_depth_response(heavy_fmu, tmp_path):
    base, heavy = heavy_fmu
    scenario = str(REPO / "scenarios" / "depth-controller.toml")
    zb = run_cli(base, tmp_path / "b.csv", "--scenario", scenario, "--duration", "4")["z"]
    zh = run_cli(heavy, tmp_path / "h.csv", "--scenario", scenario, "--duration", "4")["z"]
    assert 0.1 < zh[-1] < zb[-1] < 5.5
