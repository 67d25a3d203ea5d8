"""Shared test fixtures and paths."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REFERENCE_JSON = REPO / "tests" / "data" / "sloshing_linear_reference.json"
"""Independent linear sloshing reference (tests/data/README.md says where it comes from)."""


def package_files(suffix: str) -> list[Path]:
    """The files ending in ``suffix`` of the package ``cosim`` as it installs, by their paths under
    ``cosim/`` (``cosim/adapters`` and ``cosim/fmu`` are links to the top-level folders, which
    ``Path.rglob`` would not enter)."""
    out = []
    for folder, dirs, files in os.walk(REPO / "cosim", followlinks=True):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        out += [Path(folder) / f for f in files if f.endswith(suffix)]
    return sorted(out)


@pytest.fixture(scope="session")
def cdlc_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """The shipped CDLC scenario as is (DMTP liquid, sensing, observers), and with the liquid
    frozen (rigid backend, no sensing or observers): run once per test session."""
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import load_scenario

    path = REPO / "scenarios" / "cdlc_70kmh.yaml"
    sc = load_scenario(path)
    rigid = sc.model_copy(update={"fluid": sc.fluid.model_construct(backend="rigid"), "sensing": None,
                                  "observer": None, "expect": {}})
    out = {}
    for name, s in (("dmtp", sc), ("rigid", rigid)):
        out[name] = run_loaded(s, path.read_text(), path.parent,
                               RunOptions(out_dir=tmp_path_factory.mktemp(name), plot=(name == "dmtp")))
    return out
