"""One set of pins (issue 34): every dependency pyproject.toml names is pinned there to the version
requirements.txt (what `make` installs) pins, and every package a module of the project imports is
one of them (or the standard library's)."""

from __future__ import annotations

import ast
import re
import sys
import tomllib

from .conftest import ROOT

IMPORT_NAMES = {"tomli_w": "tomli-w", "yaml": "pyyaml", "markdown": "markdown", "distributed": "distributed"}
"""Import name -> distribution name where they differ (or to say it is the same on purpose)."""

OWN = {"fishway", "mps", "openfoam_cases", "compare", "bench", "tests"}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirements() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"requirements.txt: {line!r} is not pinned with =="
            pins[_norm(name)] = version
    return pins


def _pyproject() -> dict[str, str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = list(project["dependencies"]) + [d for group in project["optional-dependencies"].values() for d in group]
    out = {}
    for spec in names:
        name, _, version = spec.partition("==")
        assert version, f"pyproject.toml: {spec!r} is not pinned with =="
        out[_norm(name)] = version
    return out


def test_pyproject_pins_are_the_requirements_pins():
    req, proj = _requirements(), _pyproject()
    missing = sorted(set(proj) - set(req))
    assert not missing, f"pinned in pyproject.toml, absent from requirements.txt: {missing}"
    differ = {n: (proj[n], req[n]) for n in proj if proj[n] != req[n]}
    assert not differ, f"pyproject.toml and requirements.txt pin different versions: {differ}"


def test_every_imported_package_is_a_declared_dependency():
    proj = _pyproject()
    stdlib = set(sys.stdlib_module_names)
    undeclared = {}
    for pkg in ("fishway", "mps", "openfoam_cases", "compare", "bench"):
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    tops = [a.name.split(".")[0] for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    tops = [node.module.split(".")[0]]
                else:
                    continue
                for top in tops:
                    if top in stdlib or top in OWN or top == "__future__":
                        continue
                    if _norm(IMPORT_NAMES.get(top, top)) not in proj:
                        undeclared.setdefault(top, str(path.relative_to(ROOT)))
    assert not undeclared, f"imported but not a dependency in pyproject.toml: {undeclared}"
