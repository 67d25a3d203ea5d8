"""Search spaces, loss (15) and the genetic fit: recovering a known DMTP."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.dataset.store import Dataset
from cosim.fitting.ga import GASettings, fit_model, loss_of
from cosim.fitting.loss import PENALTY, CaseBatch, Objective, case_scales
from cosim.fitting.space import FIT_KINDS, search_space
from cosim.pendulum.defaults import default_params
from cosim.pendulum.params import params_from_dict
from cosim.physics.tank import EllipticalTank
from tests.fitting.conftest import truth_params

TANK = EllipticalTank(1.24, 0.90, 11.0)


def _truth(ds: Dataset):  # type: ignore[no-untyped-def]
    return truth_params()


@pytest.mark.parametrize("kind", FIT_KINDS)
@pytest.mark.parametrize("fill", [0.25, 0.5, 0.9])
def test_space_round_trip_and_defaults_inside(kind: str, fill: float) -> None:
    sp = search_space(kind, TANK, fill)
    p = default_params(kind, TANK, fill)
    x = sp.coords(p)
    lo, hi = np.array(sp.bounds).T
    assert np.all(x >= lo) and np.all(x <= hi)
    back = sp.params(x)
    for k, v in p.as_dict().items():
        if v is not None and k != "z0_m":  # the fit derives z0 (space.py docstring)
            assert getattr(back, k) == pytest.approx(v, rel=1e-9, abs=1e-12), k


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_the_breaking_law_searches_gain_and_onset_per_dof(kind: str) -> None:
    """``damping: breaking`` adds d, kb and wb of every DOF to the box; a point maps to a
    parameter set that carries them and back; an unknown law is refused, and the CLI offers
    the laws the space knows."""
    from cosim.fitting import commands
    from cosim.fitting.space import DAMPINGS

    sp = search_space(kind, TANK, 0.5, "breaking")
    dofs = (1,) if kind in ("sp", "tp") else (1, 2)
    for i in dofs:
        assert {f"d{i}_1prad", f"kb{i}_1prad", f"wb{i}_radps"} <= set(sp.names)
    x = sp.coords(default_params(kind, TANK, 0.5))
    x[sp.names.index("kb1_1prad")], x[sp.names.index("wb1_radps")] = 0.6, 0.7
    p = sp.params(x)
    assert (p.kb1_1prad, p.wb1_radps) == (0.6, 0.7)
    np.testing.assert_allclose(sp.coords(p), x, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="allowed: linear, quadratic, breaking"):
        search_space(kind, TANK, 0.5, "cubic")
    assert commands.DAMPINGS == DAMPINGS


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_the_hardening_is_searched_when_asked(kind: str) -> None:
    """``hardening`` adds the one kh of the model to the box (with any damping law); a point
    maps to a parameter set that carries it and back; without it the box has none, and the
    fit's CLI takes ``--hardening``."""
    from cosim.fitting import commands

    assert "kh_1prad2" not in search_space(kind, TANK, 0.5, "breaking").names
    sp = search_space(kind, TANK, 0.5, "quadratic", hardening=True)
    assert sp.names[-1] == "kh_1prad2"
    x = sp.coords(default_params(kind, TANK, 0.5))
    x[-1] = 2.5
    p = sp.params(x)
    assert p.kh_1prad2 == 2.5
    np.testing.assert_allclose(sp.coords(p), x, rtol=1e-9, atol=1e-12)
    parser = argparse.ArgumentParser()
    commands.add_arguments(parser.add_subparsers())
    assert parser.parse_args(["fit", "x.h5", "--hardening"]).hardening
    assert not parser.parse_args(["fit", "x.h5"]).hardening


def test_space_invalid_points_are_none_not_errors() -> None:
    sp = search_space("dmtp", TANK, 0.5)
    rng = np.random.default_rng(1)
    lo, hi = np.array(sp.bounds).T
    X = lo + rng.random((300, sp.dim)) * (hi - lo)
    vecs = [sp.kernel_vector(x) for x in X]
    ok = [v for v in vecs if v is not None]
    assert 0.2 * len(X) < len(ok) < len(X)  # most of the box is physical, some is not
    for v in ok:
        assert v[0] >= 0.0  # fixed mass m0 never negative


def test_scales_mean_for_steps_rms_for_sines(truth_dataset: Dataset) -> None:
    w = truth_dataset.tank.liquid_mass_kg(0.5) * truth_dataset.tank.g_mps2
    step, sine = truth_dataset.case("f50_step_a3"), truth_dataset.case("f50_sine_a2_T4")
    assert case_scales(step, w) == pytest.approx(np.abs(step.loads.mean(axis=0)))
    s = case_scales(sine, w)
    assert s == pytest.approx(np.sqrt((sine.loads**2).mean(axis=0)))
    assert abs(sine.loads[:, 0].mean()) < 0.2 * s[0]  # why the mean would be a bad scale here


def test_loss_is_zero_for_the_generating_model_and_positive_otherwise(truth_dataset: Dataset) -> None:
    cases = truth_dataset.select(0.5)
    J, per = loss_of("dmtp", _truth(truth_dataset), truth_dataset.tank, 0.5, cases)
    assert J < 1e-8 and per.shape == (len(cases), 3)  # the dataset's RK4 at 1 ms vs the loss's at 10 ms
    Jd, _ = loss_of("dmtp", default_params("dmtp", truth_dataset.tank, 0.5), truth_dataset.tank, 0.5, cases)
    assert Jd > 1e-2


def test_objective_vectorised_equals_one_by_one(truth_dataset: Dataset) -> None:
    tank = truth_dataset.tank
    sp = search_space("tp", tank, 0.5)
    b = CaseBatch.build(truth_dataset.select(0.5, "step"), tank.liquid_mass_kg(0.5) * tank.g_mps2)
    obj = Objective(sp, b)
    rng = np.random.default_rng(3)
    lo, hi = np.array(sp.bounds).T
    X = lo + rng.random((7, sp.dim)) * (hi - lo)
    X[0] = sp.coords(default_params("tp", tank, 0.5))
    X[1, 1] = hi[1]  # ap = a with bp = b: a trammel that cannot fit unless centred -> maybe penalty
    J = obj(X.T)
    single = np.array([obj(x) for x in X])
    assert J.shape == (7,) and np.allclose(J, single, rtol=1e-12)
    assert np.all((J > 0) & (J <= PENALTY))


def test_fit_recovers_the_generating_dmtp(truth_dataset: Dataset) -> None:
    """Fit on the three steps only; the truth is 8 % stiffer and 4x more damped than the defaults
    (the defaults are in the initial population, the truth is not)."""
    tank = truth_dataset.tank
    r = fit_model("dmtp", tank, 0.5, truth_dataset.select(0.5, "step"),
                  GASettings(restarts=2, seed=0, popsize=10, maxiter=80), workers=2)
    truth = _truth(truth_dataset)
    assert r.default_loss > 1.0 and r.loss < 1e-8
    for name in ("m1_kg", "m2_kg", "ap_m", "bp_m", "r_m", "c1_1ps", "c2_1ps"):
        assert getattr(r.params, name) == pytest.approx(getattr(truth, name), rel=1e-3), name
    assert r.params.zc_m == pytest.approx(truth.zc_m, abs=1e-3 * tank.b_m)
    # and it generalises to the sines it never saw
    Js, _ = loss_of("dmtp", r.params, tank, 0.5, truth_dataset.select(0.5, "sine"))
    assert Js < 1e-3


def test_fit_is_deterministic_for_a_seed_and_independent_of_workers(truth_dataset: Dataset) -> None:
    cases = truth_dataset.select(0.5, "step")
    s = GASettings(restarts=2, seed=5, popsize=5, maxiter=4, polish=False)
    a = fit_model("tp", truth_dataset.tank, 0.5, cases, s, workers=1)
    b = fit_model("tp", truth_dataset.tank, 0.5, cases, s, workers=2)
    assert [x.x for x in a.restarts] == [x.x for x in b.restarts]
    assert a.loss == b.loss and a.params == b.params
    assert a.loss <= a.default_loss  # the defaults are in the initial population


def test_cli_fit_writes_parameter_files_a_scenario_can_use(truth_dataset: Dataset, tmp_path: Path) -> None:
    from cosim.cli import main

    out = tmp_path / "fits"
    assert main(["fit", str(truth_dataset.path), "--model", "sp,tp", "--restarts", "2", "--maxiter", "5",
                 "--popsize", "5", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    for kind in ("sp", "tp"):
        doc = yaml.safe_load((out / kind / "fill_50.yaml").read_text())
        assert doc["kind"] == kind and doc["fill"] == 0.5 and len(doc["restart_losses"]) == 2
        params_from_dict(kind, doc["params"])  # valid parameter set
        rep = (out / kind / "report.json").read_text()
        assert "cfd_free_sloshing" in rep and "case_losses" in rep
        assert (out / kind / "fill_50_cases.png").stat().st_size > 10_000
    md = (out / "fit_report.md").read_text()
    assert "| 0.5 |" in md and "modal f1" in md and "Fitted with `--damping linear`." in md
    assert (out / "fit_losses.png").is_file()
    # the surrogate backend runs on the fitted file
    from cosim import adapters
    from cosim.contract import FluidInit

    fl = adapters.create("tp", options={"params_file": str(out / "tp" / "fill_50.yaml")}, base_dir=tmp_path)
    rep0 = fl.start(FluidInit(truth_dataset.tank, 0.5, 0.0, 0.01))
    assert rep0.loads_end[1] < 0
    assert fl.model.params.ap_m == pytest.approx(
        yaml.safe_load((out / "tp" / "fill_50.yaml").read_text())["params"]["ap_m"])
    # bad input: unknown model, fill not in the dataset
    assert main(["fit", str(truth_dataset.path), "--model", "xyz", "--out", str(out), "--quiet"]) == 2
    assert main(["fit", str(truth_dataset.path), "--fills", "0.3", "--out", str(out), "--quiet"]) == 2


def test_observers_read_fitted_parameter_files(tmp_path: Path) -> None:
    from cosim.common.errors import SloshCosimError
    from cosim.config.scenario import ObserverSpec
    from cosim.run.observation import observer_model_params

    p = default_params("dmtp", TANK, 0.5)
    doc = {"kind": "dmtp", "fill": 0.5, "params": {k: v for k, v in p.as_dict().items() if v is not None}}
    doc["params"]["c1_1ps"] = 0.3
    (tmp_path / "dmtp.yaml").write_text(yaml.safe_dump(doc))
    obs = ObserverSpec(run=[{"name": "ukf-full"}], model_params_files={"dmtp": "dmtp.yaml"},
                       model_params={"dmtp": {"c2_1ps": 0.7}})
    mp = observer_model_params(obs, 0.5, tmp_path)
    assert mp["dmtp"]["c1_1ps"] == 0.3 and mp["dmtp"]["c2_1ps"] == 0.7 and mp["dmtp"]["m1_kg"] == p.m1_kg
    with pytest.raises(SloshCosimError, match="fitted at fill 0.5, the scenario's fill is 0.6"):
        observer_model_params(obs, 0.6, tmp_path)
    wrong = ObserverSpec(run=[{"name": "ukf-full"}], model_params_files={"tpsp": "dmtp.yaml"})
    with pytest.raises(SloshCosimError, match="holds dmtp parameters, not tpsp"):
        observer_model_params(wrong, 0.5, tmp_path)
    missing = ObserverSpec(run=[{"name": "ukf-full"}], model_params_files={"dmtp": "nope.yaml"})
    with pytest.raises(SloshCosimError, match=r"observer.model_params_files.dmtp: .*nope.yaml does not exist"):
        observer_model_params(missing, 0.5, tmp_path)


def test_space_rejects_frequencies_no_lateral_sloshing_mode_has() -> None:
    """The degenerate DMTP of the unconstrained fits (1 % mass on a tiny trammel, a 11 Hz mode)."""
    from cosim.common.errors import ParameterError
    from cosim.pendulum.defaults import linear_frequencies_Hz
    from cosim.pendulum.params import DMTPParams

    sp = search_space("dmtp", TANK, 0.5)
    assert sp.max_freq_Hz == pytest.approx(1.5 * modes_f3(0.5))
    bad = DMTPParams(m1_kg=136.2, m2_kg=12867.4, ap_m=0.1018, bp_m=0.0446, r_m=0.8448, zc_m=0.1605,
                     c1_1ps=0.29, c2_1ps=0.59)
    assert max(linear_frequencies_Hz("dmtp", bad, TANK.g_mps2)) > 10.0
    bad.kernel_vector(TANK, 0.5)  # geometrically valid ...
    with pytest.raises(ParameterError, match="third lateral mode"):
        sp.params(sp.coords(bad))  # ... but not a sloshing model
    rng = np.random.default_rng(2)
    lo, hi = np.array(sp.bounds).T
    for x in lo + rng.random((200, sp.dim)) * (hi - lo):
        v = sp.kernel_vector(x)
        if v is not None:
            assert max(linear_frequencies_Hz("dmtp", sp.params(x), TANK.g_mps2)) <= sp.max_freq_Hz


def modes_f3(fill: float) -> float:
    from cosim.pendulum.defaults import modes

    return modes(TANK, fill).modes[2].freq_Hz


def test_refitting_a_fill_replaces_its_report_row(truth_dataset: Dataset, tmp_path: Path) -> None:
    import json

    from cosim.cli import main

    args = ["fit", str(truth_dataset.path), "--model", "sp", "--restarts", "1", "--maxiter", "2", "--popsize", "4",
            "--workers", "1", "--out", str(tmp_path), "--quiet"]
    assert main(args) == 0 and main(args + ["--seed", "3"]) == 0
    rows = json.loads((tmp_path / "sp" / "report.json").read_text())["fills"]
    assert [r["fill"] for r in rows] == [0.5]
    assert json.loads((tmp_path / "sp" / "report.json").read_text())["settings"]["seed"] == 3


def test_cli_fits_several_datasets_together_with_quadratic_damping(tmp_path: Path) -> None:
    """`slosh-cosim fit A.h5 B.h5 --damping quadratic`: one fit over both datasets' cases at the
    fill (steps and sines), the quadratic dampings searched and written, both sources recorded."""
    from cosim.cli import main
    from tests.conftest import REPO

    out = tmp_path / "fits"
    data = REPO / "data"
    assert main(["fit", str(data / "no1_step.h5"), str(data / "no2_sine.h5"), "--model", "sp", "--fills", "0.5",
                 "--cases", "all", "--damping", "quadratic", "--weights", "dataset", "--restarts", "1", "--maxiter",
                 "2", "--popsize", "3", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    from cosim.common.yamlio import load_yaml
    from cosim.pendulum.params_file import read_params_file

    doc = load_yaml((out / "sp" / "fill_50.yaml").read_text())  # the project's reader (no YAML aliases)
    assert doc["settings"]["damping"] == "quadratic" and "d1_1prad" in doc["params"]
    assert doc["settings"]["weights"] == "dataset"
    assert read_params_file(out / "sp" / "fill_50.yaml", "x", "sp", 0.5)["d1_1prad"] == doc["params"]["d1_1prad"]
    assert [m["name"] for m in doc["dataset"]["merged_from"]] == ["no1_step", "no2_sine"]
    cases = doc["dataset"]["cases"]
    assert any(c.startswith("f50_step") for c in cases) and any(c.startswith("f50_sine") for c in cases)


def test_dataset_factors_weigh_each_dataset_in_proportion() -> None:
    """``weights: no1_step=4,no2_sine=1``: the steps weigh 4/5 of J, the sines 1/5; equal factors
    are ``dataset``; a dataset left out, a name fitted with nothing (``exact``, the fit's check
    over all its cases) or a factor <= 0 is an error naming the rule."""
    from cosim.dataset.store import load_dataset, merge_datasets
    from cosim.fitting.loss import case_weights
    from tests.conftest import REPO

    ds = merge_datasets([load_dataset(REPO / "data" / "no1_step.h5"), load_dataset(REPO / "data" / "no2_sine.h5")])
    cases = ds.select(0.5)
    steps = np.array([c.kind == "step" for c in cases])
    w = case_weights(cases, "no1_step=4,no2_sine=1")
    assert w.sum() == pytest.approx(30) and w[steps].sum() == pytest.approx(4 * w[~steps].sum())
    np.testing.assert_allclose(case_weights(cases, "no1_step=2.5,no2_sine=2.5"), case_weights(cases, "dataset"))
    case_weights(cases, "no1_step=1,no2_sine=1,other=1")  # a dataset with no case at this fill
    for bad in ("no1_step=1", "no1_step=1,no2_sine=0", "no1_step=1,no2_sine", "=1,no2_sine=1"):
        with pytest.raises(ValueError, match="weights: got"):
            case_weights(cases, bad)
    with pytest.raises(ValueError, match="one for each dataset"):
        case_weights(cases, "no1_step=1,no2_sine=1,other=1", exact=True)


def test_dataset_weights_make_each_dataset_weigh_alike() -> None:
    """``weights: dataset``: No.1's 5 steps and No.2's 25 sines at 50 % each weigh half of J
    (weights sum to the number of cases); J is the weighted sum of the unweighted per-case
    losses, and the least-squares residuals square-sum to it."""
    from cosim.dataset.store import load_dataset, merge_datasets
    from cosim.fitting.loss import CaseBatch, case_weights
    from cosim.pendulum.defaults import default_params
    from tests.conftest import REPO

    ds = merge_datasets([load_dataset(REPO / "data" / "no1_step.h5"), load_dataset(REPO / "data" / "no2_sine.h5")])
    cases = ds.select(0.5)
    w = case_weights(cases, "dataset")
    steps = np.array([c.kind == "step" for c in cases])
    assert steps.sum() == 5 and (~steps).sum() == 25
    assert w.sum() == pytest.approx(30) and w[steps].sum() == pytest.approx(w[~steps].sum())
    np.testing.assert_array_equal(case_weights(cases, "case"), np.ones(30))
    with pytest.raises(ValueError, match="weights"):
        case_weights(cases, "kind")
    tank = ds.tank
    P = default_params("sp", tank, 0.5).kernel_vector(tank, 0.5)[None, :]
    batch = CaseBatch.build(cases, tank.liquid_mass_kg(0.5) * tank.g_mps2, 2, "dataset")
    per = batch.case_losses("sp", P)[0].sum(axis=1)
    assert batch.losses("sp", P)[0] == pytest.approx(float(per @ w), rel=1e-12)
    assert float(np.sum(batch.residuals("sp", P) ** 2)) == pytest.approx(float(per @ w), rel=1e-9)
    plain = CaseBatch.build(cases, tank.liquid_mass_kg(0.5) * tank.g_mps2, 2)
    assert plain.losses("sp", P)[0] == pytest.approx(float(per.sum()), rel=1e-12)


def test_datasets_of_different_tanks_are_not_merged(tmp_path: Path) -> None:
    import dataclasses

    from cosim.dataset.store import DatasetError, load_dataset, merge_datasets
    from tests.conftest import REPO

    a = load_dataset(REPO / "data" / "no1_step.h5")
    with pytest.raises(DatasetError, match="case names"):
        merge_datasets([a, a])
    other = dataclasses.replace(a, tank=EllipticalTank(1.0, 0.9, 11.0), cases=[])
    with pytest.raises(DatasetError, match="another tank"):
        merge_datasets([a, other])


def test_a_long_restart_reports_its_generations(truth_dataset: Dataset, capsys: pytest.CaptureFixture[str]) -> None:
    """A restart can take minutes: with ``generations`` it reports every tenth of them."""
    cases = truth_dataset.select(0.5, "step")
    fit_model("sp", truth_dataset.tank, 0.5, cases, GASettings(restarts=1, popsize=3, maxiter=10, polish=False),
              workers=1, generations=True)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "generation" in ln]
    assert lines and lines[-1].startswith("fit sp fill 0.5: restart 1/1 generation")


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_the_memory_law_searches_a_gain_per_dof_and_one_onset_and_time(kind: str) -> None:
    """``damping: memory`` is the breaking law plus a memory gain km per DOF and one onset wm and
    time constant tm per model; a point maps to a parameter set that carries them and back."""
    sp = search_space(kind, TANK, 0.5, "memory")
    dofs = (1,) if kind in ("sp", "tp") else (1, 2)
    assert set(search_space(kind, TANK, 0.5, "breaking").names) < set(sp.names)
    assert {f"km{i}_s" for i in dofs} | {"wm_radps", "tm_s"} == set(sp.names) - set(
        search_space(kind, TANK, 0.5, "breaking").names)
    x = sp.coords(default_params(kind, TANK, 0.5))
    x[sp.names.index("km1_s")], x[sp.names.index("wm_radps")], x[sp.names.index("tm_s")] = 3.5, 1.2, 4.5
    p = sp.params(x)
    assert (p.km1_s, p.wm_radps, p.tm_s) == (3.5, 1.2, 4.5) and p.has_memory
    np.testing.assert_allclose(sp.coords(p), x, rtol=1e-9, atol=1e-12)


def test_a_memory_model_scores_zero_on_the_data_it_generated(tmp_path: Path) -> None:
    """The co-simulation backend (which generates datasets) and the fit's batched simulation step
    a memory-damped DMTP alike: its loss on its own dataset is zero, and the same model without
    memory scores worse."""
    import dataclasses

    from tests.fitting.conftest import dmtp_dataset

    truth = dataclasses.replace(truth_params(), km1_s=4.0, km2_s=1.0, wm_radps=0.2, tm_s=3.0)
    ds = dmtp_dataset(tmp_path, "memory_dmtp", truth, [4], [2])
    J, _ = loss_of("dmtp", truth, ds.tank, 0.5, ds.cases)
    J_off, _ = loss_of("dmtp", dataclasses.replace(truth, km1_s=0.0, km2_s=0.0), ds.tank, 0.5, ds.cases)
    assert J < 1e-12 and J_off > 1e-3


def test_a_fit_can_start_from_an_earlier_fit(truth_dataset: Dataset, tmp_path: Path) -> None:
    """``--start DIR``: each restart's initial population holds the earlier fit's point in place
    of the defaults, so a richer law fitted from a simpler one does at least as well (here after
    one generation); the start is recorded; a directory without the kind's fit at the fill is
    refused, naming --start (exit 2)."""
    from cosim.cli import main

    first, second = tmp_path / "linear", tmp_path / "memory"
    common = ["--model", "tp", "--restarts", "1", "--popsize", "3", "--workers", "1", "--quiet"]
    assert main(["fit", str(truth_dataset.path), *common, "--maxiter", "6", "--out", str(first)]) == 0
    assert main(["fit", str(truth_dataset.path), *common, "--maxiter", "1", "--damping", "memory",
                 "--start", str(first), "--out", str(second)]) == 0
    a, b = (yaml.safe_load((d / "tp" / "fill_50.yaml").read_text()) for d in (first, second))
    assert b["loss"] <= a["loss"] < a["default_loss"]
    assert b["settings"]["start"] == str(first) and b["settings"]["damping"] == "memory"
    assert f"starting from the fit in `{first}` (`--start`)." in (second / "fit_report.md").read_text()
    assert main(["fit", str(truth_dataset.path), *common, "--model", "sp", "--start", str(first),
                 "--out", str(tmp_path / "x")]) == 2
