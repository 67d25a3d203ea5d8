"""The installed package (``pip install .``, the README's main command) carries every file the
code reads at run time: the C sources compiled on first use and the FMU's sources. Checked
against pyproject.toml's package data (building a wheel here would need the network for its
build requirements); the CI runs the README's ``pip install .`` for real."""

from __future__ import annotations

import fnmatch
import tomllib

from tests.conftest import REPO, package_files


def test_package_data_lists_every_source_the_code_compiles() -> None:
    rules = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    needed = [p.relative_to(REPO) for suffix in (".c", ".h", ".xml") for p in package_files(suffix)]
    assert needed, "no sources found"

    def packaged(path) -> bool:  # type: ignore[no-untyped-def]
        for pkg, patterns in rules.items():
            base = REPO.joinpath(*pkg.split("."))
            if base in (REPO / path).parents:
                rel = str((REPO / path).relative_to(base))
                if any(fnmatch.fnmatch(rel, pat) for pat in patterns):
                    return True
        return False

    missing = [str(p) for p in needed if not packaged(p)]
    assert not missing, f"not in pyproject.toml [tool.setuptools.package-data]: {missing}"


def test_the_distribution_installs_one_namespace() -> None:
    """setuptools' own discovery, with pyproject.toml's settings, finds only ``cosim`` and its
    subpackages, ``cosim.adapters`` and ``cosim.fmu`` among them (through the links to the
    top-level folders); ``.ci/run`` checks the installed files too."""
    from setuptools import find_packages

    find = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    found = find_packages(where=str(REPO), include=find["include"], exclude=find.get("exclude", ()))
    assert {p.split(".")[0] for p in found} == {"cosim"}
    assert {"cosim.adapters", "cosim.adapters.openfoam", "cosim.fmu", "cosim.run"} <= set(found)
