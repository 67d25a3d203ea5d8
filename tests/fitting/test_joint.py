"""The family refined jointly over fill (cosim/fitting/joint.py): it recovers a family it made the
data from, its file is one the parameter-file reader takes, and on the shipped No.1 data it
holds on the held-out CFD fills better than the family of per-fill fits."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from cosim.common.yamlio import load_yaml
from cosim.dataset.store import CaseData, Dataset, load_dataset
from cosim.fitting.joint import refine_jointly
from cosim.fitting.loss import CaseBatch, model_loads
from cosim.pendulum import family as fam
from cosim.pendulum.defaults import modes
from cosim.pendulum.models import make_model
from cosim.pendulum.params import SPParams
from cosim.pendulum.params_file import read_params_file
from cosim.physics.tank import EllipticalTank

REPO = Path(__file__).resolve().parents[2]
TANK = EllipticalTank()
FILLS = (0.3, 0.5, 0.7)


def _sp(fill: float, zeta: float, d: float) -> SPParams:
    """The linear-theory SP at ``fill`` with damping ratio ``zeta`` and quadratic damping ``d``."""
    m = modes(TANK, fill, 1).modes[0]
    return SPParams(m1_kg=m.mass_kg_per_m * TANK.length_m, L_m=m.pendulum_length_m, H_m=m.hinge_z_m,
                    c1_1ps=2 * zeta * m.omega_radps, d1_1prad=d)


def _synthetic(truth: dict[float, SPParams]) -> Dataset:
    """Steps of 2 and 4 m/s^2 (6 s at 50 Hz) at each fill, loads of the ``truth`` SPs."""
    t = np.arange(300) / 50.0
    cases = []
    for fill, p in truth.items():
        for a in (2.0, 4.0):
            u = np.zeros((t.size, 5))
            u[1:, 0] = a
            c = CaseData(f"f{round(100 * fill)}_step_a{a:g}", fill, "step", a, 0.0, t, u, np.zeros((t.size, 3)),
                         np.zeros(t.size))
            c.loads = model_loads(make_model("sp", TANK, fill, p), c)
            cases.append(c)
    return Dataset(Path("synthetic.h5"), "synthetic", TANK, {}, cases, {})


def test_it_recovers_the_family_the_data_came_from() -> None:
    """Data of SPs at linear theory with 2 % damping and a quadratic damping of 0.3 / rad at three
    fills; the per-fill family starts at 6 % and no quadratic damping. Refined jointly with
    quadratic damping, the loss falls to almost nothing and the coordinates come back (every one
    is constant over fill, so a polynomial holds them exactly)."""
    ds = _synthetic({f: _sp(f, 0.02, 0.3) for f in FILLS})
    start = fam.build_family("sp", TANK, [(f, _sp(f, 0.06, 0.0), "start") for f in FILLS])
    r = refine_jointly("sp", start, ds, degree=1, damping="quadratic", max_nfev=30)
    assert sum(r.J_after.values()) < 1e-6 * sum(r.J_before.values())
    c = r.family["coordinates"]
    for name, want in (("q1", 1.0), ("r1", 1.0), ("h1", 0.0), ("zeta1", 0.02), ("dq1", 0.3)):
        np.testing.assert_allclose(c[name], want, atol=2e-3 * max(1.0, want), err_msg=name)
    assert r.family["joint"]["damping"] == "quadratic" and r.family["joint"]["nfev"] == r.nfev


def test_with_linear_damping_the_quadratic_dampings_stay_as_they_were() -> None:
    ds = _synthetic({f: _sp(f, 0.02, 0.3) for f in FILLS})
    start = fam.build_family("sp", TANK, [(f, _sp(f, 0.06, 0.0), "start") for f in FILLS])
    r = refine_jointly("sp", start, ds, degree=1, damping="linear", max_nfev=20)
    assert r.family["coordinates"]["dq1"] == [0.0] * len(FILLS)
    assert sum(r.J_after.values()) < sum(r.J_before.values())


def test_the_degree_must_leave_the_fills_something_to_fit() -> None:
    ds = _synthetic({f: _sp(f, 0.02, 0.0) for f in FILLS})
    start = fam.build_family("sp", TANK, [(f, _sp(f, 0.02, 0.0), "start") for f in FILLS])
    with pytest.raises(ValueError, match="degree: got 3; allowed: 0 <= degree < 3"):
        refine_jointly("sp", start, ds, degree=3)


def test_the_cli_writes_a_family_the_reader_takes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``slosh-cosim family FITS --dataset DS --joint --damping quadratic`` on two of No.1's fits
    (SP at 40 and 50 %, refined on their own cases): family_joint.yaml, whose member at the
    fitted fills is what the refinement found and which the one parameter-file reader evaluates
    between them; without --dataset it refuses with exit 2."""
    import shutil

    from cosim.cli import main

    (tmp_path / "sp").mkdir()
    for f in ("fill_40.yaml", "fill_50.yaml"):
        shutil.copy(REPO / "data" / "fits" / "no1_step" / "sp" / f, tmp_path / "sp" / f)
    assert main(["family", str(tmp_path), "--joint"]) == 2
    assert "--joint needs --dataset" in capsys.readouterr().err
    assert main(["family", str(tmp_path), "--dataset", str(REPO / "data" / "no1_step.h5"), "--joint", "--degree",
                 "1", "--damping", "quadratic", "--max-nfev", "8"]) == 0
    path = tmp_path / "sp" / "family_joint.yaml"
    doc = load_yaml(path.read_text())
    joint = doc["family"]["joint"]
    assert sum(joint["J_after"]) < sum(joint["J_before"])
    assert all(v > 0.0 for v in doc["family"]["coordinates"]["dq1"])
    assert "sp: " in capsys.readouterr().out
    values = read_params_file(path, "test", "sp", 0.45)
    assert 0.4 < values["L_m"] / read_params_file(path, "test", "sp", 0.5)["L_m"] < 1.6


def test_the_cli_refines_on_several_datasets_weighed_alike(tmp_path: Path) -> None:
    """``--joint-on A B --weights dataset``: the step fits refined on No.1's steps and No.2's sines
    together (every case at the fitted fills, each dataset weighing alike), said in the file."""
    import shutil

    from cosim.cli import main

    (tmp_path / "sp").mkdir()
    for f in ("fill_40.yaml", "fill_50.yaml"):
        shutil.copy(REPO / "data" / "fits" / "no1_step" / "sp" / f, tmp_path / "sp" / f)
    on = [REPO / "data" / "no1_step.h5", REPO / "data" / "no2_sine.h5"]
    assert main(["family", str(tmp_path), "--joint-on", *map(str, on), "--weights", "dataset", "--degree", "1",
                 "--max-nfev", "3"]) == 0
    path = tmp_path / "sp" / "family_joint.yaml"
    joint = load_yaml(path.read_text())["family"]["joint"]
    n_cases = sum(len(load_dataset(d).select(fill=f)) for d in on for f in (0.4, 0.5))
    assert joint["weights"] == "dataset" and joint["cases"] == n_cases
    assert "no1_step.h5 + no2_sine.h5" in path.read_text().splitlines()[0]
    assert joint["dataset"] == " + ".join(map(str, on))
    assert sum(joint["J_after"]) < sum(joint["J_before"])


def _mean_E(kind: str, params, cases: list, fill: float) -> float:  # type: ignore[no-untyped-def]
    b = CaseBatch.build(cases, TANK.liquid_mass_kg(fill) * TANK.g_mps2, 2)
    return float(np.mean(np.sqrt(b.case_losses(kind, params.kernel_vector(TANK, fill)[None, :])[0].sum(axis=1))))


FITS = REPO / "data" / "fits" / "no1_step"
JOINT_KINDS = sorted(k for k in fam.COORDINATES if (FITS / k / "family_joint.yaml").is_file())


@pytest.mark.parametrize("kind", JOINT_KINDS)
def test_shipped_joint_family_beats_the_per_fill_family_on_held_out_fills(kind: str) -> None:
    """data/fits/no1_step/<kind>/family_joint.yaml (refined jointly on No.1's steps with quadratic
    damping) on data/no1_heldout.h5 (No.1's steps at 33/45/55/67/82 %, never fitted on): below
    the per-fill family's mean E at every held-out fill, and within 1.2 x its own in-sample E at
    the neighbouring fitted fills."""
    no1, held = load_dataset(REPO / "data" / "no1_step.h5"), load_dataset(REPO / "data" / "no1_heldout.h5")
    joint = load_yaml((FITS / kind / "family_joint.yaml").read_text())["family"]
    plain = load_yaml((FITS / kind / "family.yaml").read_text())["family"]
    assert joint["joint"]["damping"] == "quadratic"
    fills = joint["fills"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # members held inside the tank say so
        inside = {f: _mean_E(kind, fam.family_params(kind, joint, f, "joint"), no1.select(fill=f), f) for f in fills}
        for f in held.fills:
            cases = held.select(fill=f)
            e_joint = _mean_E(kind, fam.family_params(kind, joint, f, "joint"), cases, f)
            e_plain = _mean_E(kind, fam.family_params(kind, plain, f, "plain"), cases, f)
            lo = max(x for x in fills if x < f)
            hi = min(x for x in fills if x > f)
            assert e_joint < e_plain, (f, e_joint, e_plain)
            assert e_joint <= 1.2 * 0.5 * (inside[lo] + inside[hi]), (f, e_joint, inside[lo], inside[hi])
            assert math.isfinite(e_joint)


@pytest.mark.parametrize("kind", JOINT_KINDS)
def test_shipped_joint_family_holds_better_under_sines_it_never_saw(kind: str) -> None:
    """Refined on steps only, the quadratic damping carries over to the held-out sines of
    data/no2_heldout.h5 (A = 1, 3, 5 m/s^2, T = 6, 4, 2 s at 33-82 %): the joint family's mean E
    is below the per-fill (linear-damping) family's at every held-out fill."""
    held = load_dataset(REPO / "data" / "no2_heldout.h5")
    joint = load_yaml((FITS / kind / "family_joint.yaml").read_text())["family"]
    plain = load_yaml((FITS / kind / "family.yaml").read_text())["family"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for f in held.fills:
            cases = held.select(fill=f)
            e_joint = _mean_E(kind, fam.family_params(kind, joint, f, "joint"), cases, f)
            e_plain = _mean_E(kind, fam.family_params(kind, plain, f, "plain"), cases, f)
            assert e_joint < e_plain, (f, e_joint, e_plain)


def test_it_says_when_polynomials_in_fill_cannot_hold_the_fits() -> None:
    """Per-fill SPs that are exact (J = 0) with a damping that jumps between the fills (1, 10,
    1 % of critical): a constant over fill (degree 0) cannot follow it, and the result says so."""
    truth = {0.3: _sp(0.3, 0.01, 0.0), 0.5: _sp(0.5, 0.10, 0.0), 0.7: _sp(0.7, 0.01, 0.0)}
    ds = _synthetic(truth)
    start = fam.build_family("sp", TANK, [(f, p, "exact") for f, p in truth.items()])
    r = refine_jointly("sp", start, ds, degree=0, max_nfev=10)
    assert max(r.J_before.values()) < 1e-12
    assert r.worse
    exact = refine_jointly("sp", start, ds, degree=2, max_nfev=10)
    assert not exact.worse and sum(exact.J_after.values()) < 1e-10


def test_shipped_sine_joint_dmtp_family_beats_the_sine_family_on_held_out_sines() -> None:
    """data/fits/no2_sine/dmtp/family_joint.yaml (the sine-fitted DMTP family refined jointly on
    No.2 with quadratic damping) on the held-out sines of data/no2_heldout.h5: below the sine
    family's mean E at every held-out fill."""
    fits = REPO / "data" / "fits" / "no2_sine" / "dmtp"
    held = load_dataset(REPO / "data" / "no2_heldout.h5")
    joint = load_yaml((fits / "family_joint.yaml").read_text())["family"]
    plain = load_yaml((fits / "family.yaml").read_text())["family"]
    assert joint["joint"]["damping"] == "quadratic" and joint["joint"]["cases"] == 150
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for f in held.fills:
            cases = held.select(fill=f)
            e_joint = _mean_E("dmtp", fam.family_params("dmtp", joint, f, "joint"), cases, f)
            e_plain = _mean_E("dmtp", fam.family_params("dmtp", plain, f, "plain"), cases, f)
            assert e_joint < e_plain, (f, e_joint, e_plain)
