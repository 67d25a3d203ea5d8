"""Fitted model families over fill (cosim.pendulum.family, slosh-cosim family): exact at the
fits, the coordinates' inverse, smooth tracking of the liquid between fills, clear errors, use
from a scenario, and the score on the held-out CFD fills (data/no1_heldout.h5)."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from cosim.cli import main as cli_main
from cosim.common.errors import ParameterError
from cosim.dataset.store import load_dataset
from cosim.fitting.errormap import load_fitted
from cosim.fitting.ga import loss_of
from cosim.fitting.space import FIT_KINDS
from cosim.pendulum.defaults import default_params, linear_frequencies_Hz, modes
from cosim.pendulum.family import coordinates, params_at
from cosim.pendulum.params_file import ParamsFileError, read_params_file
from cosim.physics.tank import EllipticalTank
from tests.conftest import REPO

TANK = EllipticalTank()
FITS = REPO / "data" / "fits" / "no1_step"
FITTED = [0.25, 0.40, 0.50, 0.60, 0.75, 0.90]
HELD_OUT = [0.33, 0.45, 0.55, 0.67, 0.82]


@pytest.fixture(scope="module")
def fits(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the shipped No.1 fits with their families made by the CLI."""
    d = tmp_path_factory.mktemp("fits") / "no1_step"
    for kind in FIT_KINDS:
        (d / kind).mkdir(parents=True)
        for f in (FITS / kind).glob("fill_*.yaml"):
            shutil.copy(f, d / kind / f.name)
    assert cli_main(["family", str(d)]) == 0
    return d


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_family_is_the_fit_at_every_fitted_fill(fits: Path, kind: str) -> None:
    fam = fits / kind / "family.yaml"
    for fill in FITTED:
        got = read_params_file(fam, "x", kind, fill)
        want = read_params_file(fits / kind / f"fill_{round(fill * 100)}.yaml", "x", kind, fill)
        for name, v in want.items():
            assert got[name] == pytest.approx(v, rel=1e-9, abs=1e-12), (kind, fill, name)


@pytest.mark.parametrize("kind", FIT_KINDS)
@pytest.mark.parametrize("fill", [0.3, 0.5, 0.8])
def test_coordinates_invert(kind: str, fill: float) -> None:
    p = default_params(kind, TANK, fill)
    back = params_at(kind, coordinates(p, TANK, fill), TANK, fill, p)
    for name, v in p.as_dict().items():
        if name != "z0_m" and v is not None:  # a family member places its fixed mass as fits do
            assert getattr(back, name) == pytest.approx(v, rel=1e-9, abs=1e-12), (kind, fill, name)
    assert back.z0_m is None


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_a_family_carries_breaking_damping_with_its_onset_as_an_amplitude(kind: str) -> None:
    """Fits with breaking damping at 40 and 60 %: the family's coordinates invert to them at
    those fills, and between them the onset rate is the (interpolated) onset amplitude times
    the liquid's own frequency there; families of fits without it carry no such coordinates."""
    import dataclasses

    from cosim.pendulum.family import BREAKING, build_family, family_params

    def with_breaking(fill: float, kb: float, amp: float) -> object:
        p = default_params(kind, TANK, fill)
        w = [2 * np.pi * m.freq_Hz for m in modes(TANK, fill, 2).modes]
        brk = {f"kb{i}_1prad": kb * i for i in (1, 2)} | {f"wb{i}_radps": amp * w[i - 1] for i in (1, 2)}
        return dataclasses.replace(p, **{k: v for k, v in brk.items() if hasattr(p, k)})

    fits = [(0.4, with_breaking(0.4, 0.5, 0.2), "a"), (0.6, with_breaking(0.6, 0.7, 0.2), "b")]
    family = build_family(kind, TANK, fits)  # type: ignore[arg-type]
    assert set(BREAKING[kind]) <= set(family["coordinates"])
    for fill, fit, _ in fits:
        got = family_params(kind, family, fill, "test")
        for name in ("kb1_1prad", "wb1_radps"):
            assert getattr(got, name) == pytest.approx(getattr(fit, name), rel=1e-9)
    mid = family_params(kind, family, 0.5, "test")
    assert mid.wb1_radps == pytest.approx(0.2 * 2 * np.pi * modes(TANK, 0.5, 1).modes[0].freq_Hz, rel=1e-9)
    assert 0.5 < mid.kb1_1prad < 0.7
    plain = build_family(kind, TANK, [(f, default_params(kind, TANK, f), "x") for f in (0.4, 0.6)])
    assert not set(BREAKING[kind]) & set(plain["coordinates"])


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_a_family_carries_the_hardening(kind: str) -> None:
    """Fits with hardening at 40 and 60 %: the family inverts to them there and interpolates
    between; families of fits without it carry no such coordinate and give members without it."""
    import dataclasses

    from cosim.pendulum.family import HARDENING, build_family, family_params

    fits = [(f, dataclasses.replace(default_params(kind, TANK, f), kh_1prad2=kh), "x")
            for f, kh in ((0.4, 1.0), (0.6, 3.0))]
    family = build_family(kind, TANK, fits)  # type: ignore[arg-type]
    assert set(HARDENING) <= set(family["coordinates"])
    for fill, fit, _ in fits:
        assert family_params(kind, family, fill, "test").kh_1prad2 == pytest.approx(fit.kh_1prad2, rel=1e-9)
    assert 1.0 < family_params(kind, family, 0.5, "test").kh_1prad2 < 3.0
    plain = build_family(kind, TANK, [(f, default_params(kind, TANK, f), "x") for f in (0.4, 0.6)])
    assert not set(HARDENING) & set(plain["coordinates"])
    assert family_params(kind, plain, 0.5, "test").kh_1prad2 == 0.0


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_a_family_carries_memory_damping_with_its_time_in_periods(kind: str) -> None:
    """Fits with memory damping at 40 and 60 %, the same onset amplitude and time constant in
    periods of the liquid's mode 1: the family inverts to them there, and between them the
    onset rate and time constant are those amplitude and periods at the liquid's frequency
    there; families of fits without it carry none, and a joint refinement of memory damping
    refuses them."""
    import dataclasses

    from cosim.fitting.joint import refine_jointly
    from cosim.pendulum.family import MEMORY, build_family, family_params

    def with_memory(fill: float, km: float) -> object:
        w1 = 2 * np.pi * modes(TANK, fill, 1).modes[0].freq_Hz
        return dataclasses.replace(default_params(kind, TANK, fill), km1_s=km, wm_radps=0.3 * w1,
                                   tm_s=1.5 * 2 * np.pi / w1)

    fits = [(0.4, with_memory(0.4, 2.0), "a"), (0.6, with_memory(0.6, 3.0), "b")]
    family = build_family(kind, TANK, fits)  # type: ignore[arg-type]
    assert set(MEMORY[kind]) <= set(family["coordinates"])
    for fill, fit, _ in fits:
        got = family_params(kind, family, fill, "test")
        for name in ("km1_s", "wm_radps", "tm_s"):
            assert getattr(got, name) == pytest.approx(getattr(fit, name), rel=1e-9)
    mid = family_params(kind, family, 0.5, "test")
    w1 = 2 * np.pi * modes(TANK, 0.5, 1).modes[0].freq_Hz
    assert mid.wm_radps == pytest.approx(0.3 * w1, rel=1e-9) and mid.tm_s == pytest.approx(3 * np.pi / w1, rel=1e-9)
    assert 2.0 < mid.km1_s < 3.0 and mid.has_memory
    plain = build_family(kind, TANK, [(f, default_params(kind, TANK, f), "x") for f in (0.4, 0.6)])
    assert not set(MEMORY[kind]) & set(plain["coordinates"])
    assert not family_params(kind, plain, 0.5, "test").has_memory
    with pytest.raises(ValueError, match="no memory damping to refine"):
        refine_jointly(kind, plain, load_dataset(REPO / "data" / "no1_step.h5"), degree=1, damping="memory")


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_family_tracks_the_liquid_between_fits(fits: Path, kind: str) -> None:
    """Between two fits the member's first frequency, as a ratio to the liquid's at that fill,
    lies between the two fits' ratios (PCHIP does not overshoot): a model fitted at 40 % no
    longer rings at 40 %'s frequency at 45 %."""
    fam = fits / kind / "family.yaml"

    def ratio(fill: float) -> float:
        p = load_fitted(fits, kind, fill)
        return min(linear_frequencies_Hz(kind, p, TANK.g_mps2)) / modes(TANK, fill, 1).modes[0].freq_Hz

    assert fam.is_file()
    for lo, hi in zip(FITTED[:-1], FITTED[1:], strict=True):
        mid = round(0.5 * (lo + hi), 3)
        r_lo, r_hi, r_mid = ratio(lo), ratio(hi), ratio(mid)
        assert min(r_lo, r_hi) - 1e-9 <= r_mid <= max(r_lo, r_hi) + 1e-9, (kind, mid, r_lo, r_mid, r_hi)


def test_family_refuses_what_it_cannot_answer(fits: Path) -> None:
    fam = fits / "dmtp" / "family.yaml"
    with pytest.raises(ParamsFileError, match=r"0.25 <= fill <= 0.9.*does not extrapolate"):
        read_params_file(fam, "fluid.params_file", "dmtp", 0.95)
    with pytest.raises(ParamsFileError, match="needs the scenario's fill"):
        read_params_file(fam, "fluid.params_file", "dmtp")
    with pytest.raises(ParamsFileError, match="holds dmtp parameters, not tp"):
        read_params_file(fam, "fluid.params_file", "tp", 0.5)


def test_family_cli_needs_two_fits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "sp").mkdir()
    shutil.copy(FITS / "sp" / "fill_50.yaml", tmp_path / "sp" / "fill_50.yaml")
    assert cli_main(["family", str(tmp_path), "--model", "sp"]) == 2
    assert "two fills at least" in capsys.readouterr().err


def test_scenario_runs_a_family_at_an_unfitted_fill(fits: Path, tmp_path: Path) -> None:
    """fluid.params_file and observer.model_params_files take a family; the run's liquid is the
    member at the scenario's fill (45 %: no fit there): the same loads as that member given as
    fluid.params."""
    import json

    from cosim.api import RunOptions, run_scenario
    from cosim.run.record import read_timeseries

    family = fits / "dmtp" / "family.yaml"
    member = read_params_file(family, "x", "dmtp", 0.45)
    body = """name: family
stop_time_s: 1.0
tank: {{fill: 0.45}}
manoeuvre: {{type: step_steer, speed_kmh: 60, steering_wheel_deg: 40, start_s: 0.2, ramp_s: 0.3}}
fluid: {{backend: dmtp, {fluid}}}
observer:
  model_params_files: {{dmtp: {family}}}
  run: [{{name: open-loop-dmtp}}]
"""
    loads = []
    for name, fluid in (("family", f"params_file: {family}"), ("member", f"params: {json.dumps(member)}")):
        sc = tmp_path / f"{name}.yaml"
        sc.write_text(body.format(fluid=fluid, family=family))
        res = run_scenario(sc, RunOptions(out_dir=tmp_path / name, plot=False))
        assert res.status == "complete", res.message
        loads.append(read_timeseries(tmp_path / name)["liquid_Mx_Nm"])
    assert np.max(np.abs(loads[0])) > 1e3
    np.testing.assert_array_equal(loads[0], loads[1])


def test_validate_names_the_family_range(fits: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = tmp_path / "high.yaml"
    sc.write_text(f"""name: high
stop_time_s: 1.0
tank: {{fill: 0.95}}
fluid: {{backend: dmtp, params_file: {fits / 'dmtp' / 'family.yaml'}}}
""")
    assert cli_main(["validate", str(sc)]) == 2
    err = capsys.readouterr().err
    assert f"{sc}:4: fluid.params_file" in err and "0.25 <= fill <= 0.9" in err and "Traceback" not in err


def _mean_E(kind: str, params, ds, fill: float) -> float:  # type: ignore[no-untyped-def]
    _, per = loss_of(kind, params, ds.tank, fill, ds.select(fill))
    return float(np.mean(np.sqrt(per.sum(axis=1))))


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_shipped_family_holds_on_held_out_cfd_fills(kind: str) -> None:
    """data/no1_heldout.h5: No.1's steps at 33/45/55/67/82 %, never fitted on. The shipped family
    (slosh-cosim family --dataset data/no1_step.h5) scores a mean E within 1.2 x the mean in-sample
    E of the two neighbouring fits, and beats the nearest fit used as is and the defaults."""
    no1, held = load_dataset(REPO / "data" / "no1_step.h5"), load_dataset(REPO / "data" / "no1_heldout.h5")
    assert held.fills == HELD_OUT and held.meta["status"] == "complete"
    for fill in HELD_OUT:
        lo, hi = max(f for f in FITTED if f < fill), min(f for f in FITTED if f > fill)
        E_in = 0.5 * (_mean_E(kind, load_fitted(FITS, kind, lo), no1, lo) +
                      _mean_E(kind, load_fitted(FITS, kind, hi), no1, hi))
        E_family = _mean_E(kind, load_fitted(FITS, kind, fill), held, fill)
        assert E_family <= 1.2 * E_in, (kind, fill, E_family, E_in)
        assert E_family < _mean_E(kind, default_params(kind, TANK, fill), held, fill), (kind, fill)
        nearest = load_fitted(FITS, kind, min((lo, hi), key=lambda f: abs(f - fill)))
        try:
            E_nearest = _mean_E(kind, nearest, held, fill)
        except ValueError:  # a fit's masses or geometry may not even fit the tank at another fill
            E_nearest = float("inf")
        assert E_family < E_nearest, (kind, fill)


def test_continuation_puts_the_tpsp_fits_on_one_branch(tmp_path: Path) -> None:
    """The TPSP fitted to No.1 changes branch between 60 and 75 % (its trammel's damping ratio
    jumps from 0.9 % to 21 % of critical); continued from 60 %, the 75 % member stays on the
    low-damping branch at an E within 1.2 x the global fit's, and the fit files are untouched."""
    import yaml

    d = tmp_path / "fits"
    shutil.copytree(FITS / "tpsp", d / "tpsp", ignore=shutil.ignore_patterns("*.png", "family.yaml"))
    before = (d / "tpsp" / "fill_75.yaml").read_text()
    assert cli_main(["family", str(d), "--model", "tpsp"]) == 0
    plain = yaml.safe_load((d / "tpsp" / "family.yaml").read_text())["family"]
    assert any(j.startswith("0.6 -> 0.75") for j in plain["branch_jumps"])
    assert cli_main(["family", str(d), "--model", "tpsp", "--dataset", str(REPO / "data" / "no1_step.h5")]) == 0
    fam = yaml.safe_load((d / "tpsp" / "family.yaml").read_text())["family"]
    cont = fam["continuation"]
    assert 0.75 in cont["fills"]
    i = fam["fills"].index(0.75)
    assert cont["E_used"][i] <= 1.2 * cont["E_global"][i]
    assert fam["coordinates"]["zeta1"][i] < 0.1 < plain["coordinates"]["zeta1"][i]
    assert (d / "tpsp" / "fill_75.yaml").read_text() == before


def _sine_scores(kind: str, fits: Path) -> list[tuple[float, float, float, float, float]]:
    """Per held-out fill of data/no2_heldout.h5 (No.2's sines, A = 1, 3, 5 m/s^2; T = 6, 4, 2 s,
    never fitted on): (fill, mean E of the family in ``fits`` there, the mean over the two
    neighbouring fits of their mean E on No.2's same conditions at their fills, the step-fitted
    family's and the defaults' mean E there)."""
    no2, held = load_dataset(REPO / "data" / "no2_sine.h5"), load_dataset(REPO / "data" / "no2_heldout.h5")
    assert held.fills == HELD_OUT and held.meta["status"] == "complete" and len(held.cases) == 45
    conditions = {(c.amplitude_mps2, c.period_s) for c in held.cases}

    def mean_E(params, cases, fill: float) -> float:  # type: ignore[no-untyped-def]
        _, per = loss_of(kind, params, held.tank, fill, cases)
        return float(np.mean(np.sqrt(per.sum(axis=1))))

    out = []
    for fill in HELD_OUT:
        lo, hi = max(f for f in FITTED if f < fill), min(f for f in FITTED if f > fill)
        E_nb = float(np.mean([mean_E(load_fitted(fits, kind, f), [c for c in no2.select(f) if
                                                                  (c.amplitude_mps2, c.period_s) in conditions], f)
                              for f in (lo, hi)]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # members held inside the tank (test below)
            E_family = mean_E(load_fitted(fits, kind, fill), held.select(fill), fill)
        out.append((fill, E_family, E_nb, mean_E(load_fitted(FITS, kind, fill), held.select(fill), fill),
                    mean_E(default_params(kind, TANK, fill), held.select(fill), fill)))
    return out


@pytest.mark.parametrize("kind", FIT_KINDS)
def test_shipped_family_holds_under_sines_at_held_out_fills(kind: str) -> None:
    """The shipped (step-fitted) family under the held-out sines is within 1.2 x the mean E of
    its two neighbouring fits on No.2's same conditions: it generalises over fill under sines as
    well as the fits themselves do (how good step fits are under sines, near resonance, is
    another matter: the README's table)."""
    for fill, E_family, E_nb, _, _ in _sine_scores(kind, FITS):
        assert E_family <= 1.2 * E_nb, (kind, fill, E_family, E_nb)


FITS_NO2 = REPO / "data" / "fits" / "no2_sine"
NO2_FAMILY_KINDS = sorted(k for k in FIT_KINDS if (FITS_NO2 / k / "family.yaml").is_file())
"""Kinds with a sine-fitted family shipped (data/fits/no2_sine: fitted on No.2's sines at
every fill, `slosh-cosim family --dataset data/no2_sine.h5`)."""


@pytest.mark.parametrize("kind", NO2_FAMILY_KINDS)
def test_sine_fitted_family_holds_on_held_out_sines(kind: str) -> None:
    """The family fitted on No.2's sines, on the held-out sines: within 1.2 x the mean in-sample
    E of its two neighbouring sine fits on the same conditions, and below the step-fitted family
    and the defaults there."""
    for fill, E_family, E_in, E_step_family, E_defaults in _sine_scores(kind, FITS_NO2):
        assert E_family <= 1.2 * E_in, (kind, fill, E_family, E_in)
        assert E_family < E_step_family and E_family < E_defaults, (kind, fill)


def test_a_family_member_past_the_tank_is_held_inside_it() -> None:
    """The sine-fitted SP sits with its bob on the tank's bottom at 40 and 50 %; the coordinates
    interpolated at 45 % put it a little below. The family gives the member nearest to them that
    fits (on the way to the nearest fit), says so, and is exact at the fits."""
    from cosim.common.yamlio import load_yaml
    from cosim.pendulum.family import family_params

    fam = load_yaml((FITS_NO2 / "sp" / "family.yaml").read_text())["family"]
    from scipy.interpolate import PchipInterpolator

    x = {n: float(PchipInterpolator(fam["fills"], v)(0.45)) for n, v in fam["coordinates"].items()}
    with pytest.raises(ParameterError, match="inside the tank"):  # the family's interpolation as it is
        params_at("sp", x, TANK, 0.45).kernel_vector(TANK, 0.45)
    with pytest.warns(UserWarning, match="would not fit the tank; held inside it"):
        p = family_params("sp", fam, 0.45, "no2 sp family")
    p.kernel_vector(TANK, 0.45)  # fits
    assert p.H_m - p.L_m == pytest.approx(-TANK.b_m, abs=0.02)  # on the bottom, as its neighbours
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        at_fit = family_params("sp", fam, 0.5, "no2 sp family")
    assert at_fit.L_m == pytest.approx(read_params_file(FITS_NO2 / "sp" / "fill_50.yaml", "fit")["L_m"], rel=1e-9)
