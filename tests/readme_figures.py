"""The README's figures from runs, so they cannot go stale.

A figure in README.md is a number followed by a marker naming where it comes from::

    we measure 1.8<!-- cdlc:peak_ay_tractor_mps2 --> m/s^2

``cdlc`` is the shipped ``scenarios/cdlc_70kmh.yaml`` as is, ``cdlc-rigid`` the same with the
liquid frozen (rigid backend, no sensing or observers: the ``cdlc_runs`` fixture of
``tests/conftest.py``). ``tests/test_readme.py`` checks every marked number against the runs'
metrics to the digits printed; ``python -m tests.readme_figures`` runs both and rewrites the
numbers (keeping their digits).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

README = Path(__file__).resolve().parents[1] / "README.md"
FIGURE = re.compile(r"(-?\d+(?:\.(\d+))?)<!-- ([\w-]+):([\w.-]+) -->")


def figures(text: str) -> list[tuple[str, int, str, str]]:
    """(number as printed, decimals, source, metric) of every marked figure."""
    return [(m.group(1), len(m.group(2) or ""), m.group(3), m.group(4)) for m in FIGURE.finditer(text)]


def printed(value: float, decimals: int) -> str:
    return f"{value:.{decimals}f}"


def rewrite(text: str, metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """``text`` with every marked number replaced by its metric, to the same digits."""
    def sub(m: re.Match[str]) -> str:
        value = metrics[m.group(3)][m.group(4)]
        return f"{printed(float(value), len(m.group(2) or ''))}<!-- {m.group(3)}:{m.group(4)} -->"

    return FIGURE.sub(sub, text)


def run_sources(out: Path) -> dict[str, dict[str, Any]]:
    """Metrics of every source a figure may name (the runs of the ``cdlc_runs`` fixture)."""
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import load_scenario

    path = README.parent / "scenarios" / "cdlc_70kmh.yaml"
    sc = load_scenario(path)
    rigid = sc.model_copy(update={"fluid": sc.fluid.model_construct(backend="rigid"), "sensing": None,
                                  "observer": None, "expect": {}})
    return {name: run_loaded(s, path.read_text(), path.parent, RunOptions(out_dir=out / name, plot=False)).metrics
            for name, s in (("cdlc", sc), ("cdlc-rigid", rigid))}


def main() -> int:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        metrics = run_sources(Path(tmp))
    text = README.read_text()
    new = rewrite(text, metrics)
    README.write_text(new)
    changed = sum(a != b for a, b in zip(figures(text), figures(new), strict=False))
    print(f"README.md: {len(figures(new))} figures, {changed} changed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
