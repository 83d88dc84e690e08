"""The tree shows the architecture: packages per concern, imports one way, one namespace."""
from __future__ import annotations

import ast
import subprocess
import sys
import tomllib

from conftest import REPO

# What each part may import (kaxan.runner.<part>, or the viewer); runner/__init__.py has the diagram.
ALLOWED = {
    "common": set(),
    "fmi": {"common"},
    "build": {"common"},
    "crosscheck": {"common", "fmi", "build"},
    "export": {"common", "fmi"},
    "thesis": {"common", "fmi"},
    "formats": {"common", "fmi"},
    "sweep": {"common", "fmi", "thesis", "formats"},
    "controls": {"common"},
    "training": {"common", "formats"},
    "instructor": {"common", "formats"},
    "records": {"common", "formats"},
    "centre": {"common", "formats", "records", "instructor"},
    "live": {"common", "fmi", "formats", "controls", "training", "centre"},
    "viewer": {"common", "formats", "thesis", "controls"},
}
TOP_LEVEL_TOOLS = {"cli", "bench", "claims", "__main__"}   # runner/cli.py, bench/, claims/, __main__.py: anything


def _part(module: str) -> str | None:
    """kaxan.runner.sweep.spec -> 'sweep'; kaxan.viewer.hud -> 'viewer'; kaxan.runner.cli -> 'cli'."""
    parts = module.split(".")
    if parts[:2] == ["kaxan", "viewer"]:
        return "viewer"
    if parts[:2] == ["kaxan", "runner"] and len(parts) > 2:
        return parts[2]
    return None


def _modules():
    """(module name, path) of every Python module of the two packages."""
    for folder, package in (("runner", "kaxan.runner"), ("viewer", "kaxan.viewer")):
        for path in (REPO / folder).rglob("*.py"):
            rel = path.relative_to(REPO / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            if "assets" in parts:        # a generator script, not part of the package
                continue
            yield ".".join([package, *parts]), path


def _kaxan_imports(module: str, path):
    """Absolute names of every kaxan module that ``module`` imports, and its absolute imports."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found, absolute = [], []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
                if target.startswith("kaxan"):
                    absolute.append(target)
            names = [f"{target}.{a.name}" for a in node.names]
            found += [target, *names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith(("kaxan", "runner", "viewer")):
                    absolute.append(a.name)
                    found.append(a.name)
    return [f for f in found if f.startswith("kaxan.")], absolute


#: the data folders of the checkout and their packages (kaxan.runner.common.paths reads them)
DATA_PACKAGES = {"fmus": "kaxan.data.fmus", "scenarios": "kaxan.data.scenarios",
                 "systems": "kaxan.data.systems", "sweeps": "kaxan.data.sweeps"}


def _package_folders(root, package: str, data_only: bool = False) -> set[str]:
    """The packages setuptools sees under ``root`` (as ``package``): every folder with an
    importable name holding an __init__.py or any file (a data folder setuptools would take
    for a package and warn about); ``data_only``: a data folder's sub-folders only."""
    found = set()
    for path in root.rglob("*"):
        if not path.is_dir() or "__pycache__" in path.parts:
            continue
        parts = path.relative_to(root).parts
        if not all(p.isidentifier() for p in parts):      # pad-scripts/: the parent's package data
            continue
        if (path / "__init__.py").is_file() or any(p.is_file() for p in path.iterdir()):
            found.add(".".join([package, *parts]))
    return found


def test_pyproject_lists_every_package_folder():
    """Every Python package and every data folder inside them (C sources, mappings, the thesis'
    tables, the viewer's models, the centre's pages, the migrations, the exercises) is a package
    of its own: setuptools warns for each data folder it meets as the parent's package data
    (some 300 lines of `make setup`)."""
    with open(REPO / "pyproject.toml", "rb") as f:
        pyproject = tomllib.load(f)
    setuptools = pyproject["tool"]["setuptools"]
    assert setuptools["package-dir"] == {"kaxan.runner": "runner", "kaxan.viewer": "viewer",
                                         **{package: folder for folder, package in DATA_PACKAGES.items()}}
    folders = {"kaxan.runner", "kaxan.viewer", *DATA_PACKAGES.values()}
    for folder, package in (("runner", "kaxan.runner"), ("viewer", "kaxan.viewer"), *DATA_PACKAGES.items()):
        folders |= _package_folders(REPO / folder, package)
    assert set(setuptools["packages"]) == folders
    assert isinstance(pyproject["project"]["license"], str)     # SPDX (a table is deprecated)


def _globbed(folder, patterns) -> set:
    return {p for pattern in patterns for p in folder.glob(pattern) if p.is_file()}


def test_data_folders_are_packages_of_data_only_shipped_whole():
    """Each data folder is a regular package (an __init__.py that says so: importlib.resources
    cannot read a namespace package of an editable install on Python 3.11) holding no code, and
    the package-data globs of it and its sub-packages take every file in it, sub-folders
    included, so a new FMU, exercise, pad script or system file ships without an edit of
    pyproject.toml."""
    from kaxan.runner.common import paths

    with open(REPO / "pyproject.toml", "rb") as f:
        setuptools = tomllib.load(f)["tool"]["setuptools"]
    assert setuptools["include-package-data"] is False      # package data = the globs, nothing else
    data = setuptools["package-data"]
    for folder, package in DATA_PACKAGES.items():
        init = REPO / folder / "__init__.py"
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
        assert doc and "Imports nothing" in doc and "no code" in doc, init
        assert [p.name for p in (REPO / folder).rglob("*.py")] == ["__init__.py"], folder
        files = {p for p in (REPO / folder).rglob("*") if p.is_file() and "__pycache__" not in p.parts}
        shipped = _globbed(REPO / folder, data[package])
        for sub in _package_folders(REPO / folder, package):
            shipped |= _globbed(REPO / folder / sub[len(package) + 1:].replace(".", "/"), data[sub])
        assert files - shipped == set(), package
        assert getattr(paths, folder.upper()) == REPO / folder      # the checkout's, used in place
    assert paths.DATA == REPO and paths.CHECKOUT == REPO


def test_every_sub_package_says_what_it_is_for_and_may_import():
    for init in [*(REPO / "runner").glob("*/__init__.py"), REPO / "viewer" / "__init__.py"]:
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
        assert doc, f"{init.relative_to(REPO)} has no docstring"
        assert "May import" in doc or "Imports nothing" in doc, f"{init.relative_to(REPO)}: no import rule"


def test_imports_go_one_way_and_are_relative_inside_the_packages():
    wrong, absolute = [], []
    for module, path in _modules():
        here = _part(module)
        imports, abs_ = _kaxan_imports(module, path)
        absolute += [f"{path.relative_to(REPO)}: {a}" for a in abs_]
        if here in TOP_LEVEL_TOOLS or here is None:
            continue
        for target in imports:
            there = _part(target)
            if there is None or there == here:
                continue
            if there not in ALLOWED.get(here, set()):
                wrong.append(f"{path.relative_to(REPO)} ({here}) imports {target} ({there})")
    assert not wrong, "\n".join(wrong)
    assert not absolute, "absolute kaxan/runner/viewer imports inside the packages:\n" + "\n".join(absolute)


def test_nothing_but_the_cli_and_bench_import_live():
    for module, path in _modules():
        if _part(module) in TOP_LEVEL_TOOLS | {"live"}:
            continue
        imports, _ = _kaxan_imports(module, path)
        assert not [t for t in imports if _part(t) == "live"], path


def test_installed_under_one_namespace_only(tmp_path):
    """`runner` and `viewer` are not top-level import names; kaxan.runner / kaxan.viewer are,
    and their `python -m` entry points work from any directory."""
    code = ("import importlib.util as u; import kaxan.runner, kaxan.viewer; "
            "print(u.find_spec('runner') is None, u.find_spec('viewer') is None)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True"]
    for entry in (["-m", "kaxan.runner.cli", "--help"], ["-m", "kaxan.runner", "--help"],
                  ["-m", "kaxan.viewer", "--help"]):
        proc = subprocess.run([sys.executable, *entry], cwd=tmp_path, capture_output=True, text=True)
        assert proc.returncode == 0 and "usage:" in proc.stdout, (entry, proc.stderr)
