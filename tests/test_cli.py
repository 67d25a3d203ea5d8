"""The command line: exit codes, JUnit report, schema, list, validate, plot."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

from cosim.cli import EXIT_BAD_INPUT, EXIT_EXPECT, EXIT_OK, main
from tests.conftest import REPO

SMOKE = REPO / "scenarios" / "smoke.yaml"


def test_run_smoke_exits_0_and_writes_junit(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    junit = tmp_path / "report.xml"
    code = main(["run", str(SMOKE), "--out", str(tmp_path / "run"), "--quiet", "--no-plot", "--junit", str(junit)])
    assert code == EXIT_OK
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None and suite.get("failures") == "0"
    assert {tc.get("name") for tc in suite.iter("testcase")} == {"run", "max_path_error_m", "peak_LTR_trailer"}
    assert "run directory:" in capsys.readouterr().out


def test_violated_expectation_exits_3_and_names_it(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    text = SMOKE.read_text().replace("peak_LTR_trailer: {max: 0.8}", "peak_LTR_trailer: {max: 0.01}")
    sc = tmp_path / "strict.yaml"
    sc.write_text(text)
    junit = tmp_path / "report.xml"
    code = main(["run", str(sc), "--out", str(tmp_path / "run"), "--quiet", "--no-plot", "--junit", str(junit)])
    assert code == EXIT_EXPECT
    out = capsys.readouterr().out
    assert "expect FAIL peak_LTR_trailer" in out
    failures = [tc for tc in ET.parse(junit).getroot().iter("testcase") if tc.find("failure") is not None]
    assert [tc.get("name") for tc in failures] == ["peak_LTR_trailer"]


def test_bad_scenario_exits_2_with_location(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstop_time_s: 2\ncoupling:\n  mode: sometimes\n")
    assert main(["run", str(bad), "--quiet"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"{bad}:4: coupling.mode:" in err
    assert main(["validate", str(bad)]) == EXIT_BAD_INPUT


def test_validate_schema_list(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["validate", *map(str, sorted((REPO / "scenarios").glob("*.yaml")))]) == EXIT_OK
    assert main(["schema", "--out", str(tmp_path / "s.json")]) == EXIT_OK
    assert json.loads((tmp_path / "s.json").read_text())["title"] == "slosh-cosim scenario"
    capsys.readouterr()
    assert main(["list"]) == EXIT_OK
    out = capsys.readouterr().out
    for name in ("dmtp", "tpsp", "sp", "tp", "quasi-static", "rigid", "cdlc", "step_steer", "sine_steer"):
        assert f"  {name} " in out


def test_plot_command_and_console_script(tmp_path: Path) -> None:
    run = tmp_path / "run"
    assert main(["run", str(SMOKE), "--out", str(run), "--quiet", "--no-plot"]) == EXIT_OK
    assert main(["plot", str(run)]) == EXIT_OK
    assert (run / "plots" / "ltr.png").stat().st_size > 10_000
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "validate", str(SMOKE)], capture_output=True, text=True)
    assert proc.returncode == 0 and "ok" in proc.stdout


def test_validate_imports_none_of_the_run_stacks() -> None:
    """``import cosim.config.scenario`` and ``slosh-cosim validate`` (a fresh process) load no OpenCV,
    filterpy, Dask, ZeroMQ, matplotlib, SciPy, SymPy, h5py or fmpy: checking a scenario must
    start at once and work where those are broken."""
    heavy = ("cv2", "filterpy", "dask", "distributed", "zmq", "matplotlib", "scipy", "sympy", "h5py", "fmpy")
    code = ("import sys\nimport cosim.config.scenario\nfirst = [m for m in HEAVY if m in sys.modules]\n"
            "from cosim.cli import main\n"
            f"rc = main(['validate', {str(REPO / 'scenarios' / 'cdlc_70kmh.yaml')!r}, "
            f"{str(REPO / 'scenarios' / 'cdlc_70kmh_openfoam.yaml')!r}])\n"
            "print(rc, first, [m for m in HEAVY if m in sys.modules])\n").replace("HEAVY", repr(heavy))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip().splitlines()[-1] == "0 [] []", out.stdout + out.stderr


def test_a_warm_run_imports_no_scipy_sympy_or_filterpy(tmp_path: Path) -> None:
    """The run path (the main CDLC's stages: DMTP liquid, images, six observers) needs no SciPy,
    SymPy or filterpy once the set-up results are on disk (modes, defaults, tilt factors), nor
    OpenCV where the compiled image path builds: a second run in a fresh process imports none of
    them (the README's Speed section)."""
    from cosim.sensing.compiled import clib

    unwanted = ("scipy", "sympy", "filterpy") + (("cv2",) if clib() is not None else ())
    text = (REPO / "scenarios" / "cdlc_70kmh.yaml").read_text().replace("stop_time_s: 25.0", "stop_time_s: 0.5")
    assert "stop_time_s: 0.5" in text
    scenario = tmp_path / "short.yaml"
    scenario.write_text(text)
    code = ("import sys\nfrom cosim.api import RunOptions, run_scenario\n"
            f"r = run_scenario({str(scenario)!r}, "
            f"RunOptions(out_dir={str(tmp_path / 'run')!r}, plot=False, overwrite=True))\n"
            f"print(r.status, [m for m in {unwanted!r} if m in sys.modules])\n")
    for _ in range(2):  # the first run may compute and keep the set-up results
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.strip().splitlines()[-1] == "complete []", out.stdout + out.stderr
