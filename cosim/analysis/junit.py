"""JUnit XML for scenario expectations, so any CI system shows scenario results as tests."""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

from cosim.run.record import write_atomic


def write_junit(path: Path, suite: str, status: str, message: str,
                expectations: list[tuple[str, bool, str]], wall_s: float) -> None:
    """One test case per expectation, plus one for the run itself."""
    cases = [("run", status == "complete", f"run {status}" + (f": {message}" if message else ""))]
    cases += expectations
    failures = sum(1 for _, ok, _ in cases if not ok)
    ts = ET.Element("testsuite", name=suite, tests=str(len(cases)), failures=str(failures), errors="0",
                    time=f"{wall_s:.3f}")
    for name, ok, msg in cases:
        tc = ET.SubElement(ts, "testcase", classname=suite, name=name)
        if not ok:
            ET.SubElement(tc, "failure", message=msg).text = msg
        else:
            ET.SubElement(tc, "system-out").text = msg
    root = ET.Element("testsuites")
    root.append(ts)
    write_atomic(Path(path), ET.tostring(root, encoding="unicode", xml_declaration=True))
