"""The shipped OpenFOAM datasets (data/) and the fits made from them (data/fits/).

These check the CFD against physics and linear theory, and re-evaluate the shipped fitted
parameter files on the shipped data (nothing here reads a stored loss)."""

from __future__ import annotations

import math

import pytest

from cosim.analysis.spectrum import free_sloshing_frequency
from cosim.dataset.store import Dataset, load_dataset
from cosim.fitting.errormap import load_fitted
from cosim.fitting.ga import loss_of
from cosim.pendulum.defaults import modes
from tests.conftest import REPO

DATA = REPO / "data"
FITS = DATA / "fits" / "no1_step"
FILLS = [0.25, 0.40, 0.50, 0.60, 0.75, 0.90]


def _fit_at_50(name: str):  # type: ignore[no-untyped-def]
    """The DMTP of ``data/fits/<name>/dmtp/fill_50.yaml``."""
    from cosim.pendulum.params import params_from_dict
    from cosim.pendulum.params_file import read_params_file

    return params_from_dict("dmtp", read_params_file(DATA / "fits" / name / "dmtp" / "fill_50.yaml", "x", "dmtp", 0.5))


def _mean_E(params, cases, tank, fill: float = 0.5) -> float:  # type: ignore[no-untyped-def]
    """Mean E = sqrt(J_c) of the model ``params`` (any kind) at ``fill`` over ``cases``."""
    import numpy as np

    _, per = loss_of(params.kind, params, tank, fill, cases)
    return float(np.mean(np.sqrt(per.sum(axis=1))))


def _free_phase_fy_rms(params, tank) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """(model, CFD) Fy RMS [N] in the free phase (t >= 11.5 s) of the one-way CFD DLC at 50 %,
    the DMTP ``params`` driven by the truth's own kinematics from rest."""
    import numpy as np

    from cosim.dataset.store import CaseData
    from cosim.fitting.loss import CaseBatch
    from cosim.observe.truth import read_truth

    truth = read_truth(DATA / "truth" / "f50_dlc.h5")
    dlc = CaseData("dlc", 0.5, "scenario", 0.0, 0.0, truth.t_s - truth.t_s[0], truth.u, truth.loads,
                   np.zeros(truth.t_s.size))
    fy = CaseBatch.build([dlc], tank.liquid_mass_kg(0.5) * tank.g_mps2).simulate(
        "dmtp", params.kernel_vector(tank, 0.5)[None, :])[:, 0, 0, 0]
    free = dlc.t_s >= 11.5
    return float(np.sqrt(np.mean(fy[free] ** 2))), float(np.sqrt(np.mean(truth.loads[free, 0] ** 2)))


@pytest.fixture(scope="module")
def no1() -> Dataset:
    return load_dataset(DATA / "no1_step.h5")


@pytest.fixture(scope="module")
def no2() -> Dataset:
    return load_dataset(DATA / "no2_sine.h5")


def test_datasets_are_complete_and_say_how_they_were_made(no1: Dataset, no2: Dataset) -> None:
    for ds, n in ((no1, 30), (no2, 150)):
        assert ds.meta["status"] == "complete" and len(ds.cases) == n and ds.fills == FILLS
        assert ds.fluid["backend"] == "openfoam" and ds.fluid["cell_size_m"] == 0.04
        assert "dataset generate" in ds.meta["spec_yaml"] and ds.meta["versions"]["slosh-cosim"]
        assert (ds.tank.a_m, ds.tank.b_m, ds.tank.length_m) == (1.24, 0.90, 11.0)


def test_cfd_statics(no1: Dataset, no2: Dataset) -> None:
    """At rest the walls carry the weight of the liquid and of the air above it (1 kg/m^3, up to
    0.3 % at 25 %); under a step the lateral force oscillates about -m a (the 10 s mean is off by
    at most a few % because the window holds a non-whole number of periods)."""
    import math

    tank = no1.tank
    rho_gas = float(no1.fluid.get("rho_gas_kgpm3", 1.0))
    for c in no1.cases + no2.cases:
        m = tank.liquid_mass_kg(c.fill)
        m_gas = rho_gas * (1.0 - c.fill) * math.pi * tank.a_m * tank.b_m * tank.length_m
        assert c.loads[0, 1] == pytest.approx(-(m + m_gas) * tank.g_mps2, rel=2e-4)
        assert abs(c.loads[0, 0]) < 1e-3 * m and abs(c.loads[0, 2]) < 1e-3 * m
    for c in no1.cases:
        m = no1.tank.liquid_mass_kg(c.fill)
        assert c.loads[:, 0].mean() == pytest.approx(-m * c.amplitude_mps2, rel=0.03)


@pytest.mark.parametrize("fill", FILLS)
def test_cfd_free_sloshing_frequency_matches_the_modal_solver(no1: Dataset, fill: float) -> None:
    """Small amplitude (1 m/s^2 step): within 3 % of the linear first mode (issue 8's bound)."""
    c = no1.case(f"f{round(fill * 100)}_step_a1")
    f_cfd, zeta = free_sloshing_frequency(c.t_s, c.loads[:, 0])
    f_lin = modes(no1.tank, fill).modes[0].freq_Hz
    assert f_cfd == pytest.approx(f_lin, rel=0.03)
    assert 0.0 < zeta < 0.05


@pytest.mark.parametrize("fill", [0.25, 0.40, 0.50, 0.60])
def test_fitted_dmtp_beats_sp_and_tp_at_low_and_medium_fills(no1: Dataset, fill: float) -> None:
    """The seed's finding (section 4.1), on our CFD: re-evaluated from the shipped files."""
    J = {}
    for kind in ("sp", "tp", "dmtp"):
        params = load_fitted(FITS, kind, fill)
        assert params is not None, f"{FITS}/{kind} has no fit at fill {fill}"
        J[kind], _ = loss_of(kind, params, no1.tank, fill, no1.select(fill, "step"))
    assert J["dmtp"] < J["sp"] and J["dmtp"] < J["tp"]


@pytest.mark.parametrize("fill", [0.25, 0.50])
def test_refining_the_mesh_converges_towards_linear_theory(no1: Dataset, fill: float) -> None:
    """20 mm vs 40 mm at small amplitude: closer to the modal solver (within 0.5 %), less damped."""
    fine = load_dataset(DATA / "resolution_20mm.h5")
    name = f"f{round(fill * 100)}_step_a1"
    f_lin = modes(no1.tank, fill).modes[0].freq_Hz
    f40, z40 = free_sloshing_frequency(no1.case(name).t_s, no1.case(name).loads[:, 0])
    f20, z20 = free_sloshing_frequency(fine.case(name).t_s, fine.case(name).loads[:, 0])
    assert abs(f20 / f_lin - 1) < abs(f40 / f_lin - 1) and f20 == pytest.approx(f_lin, rel=5e-3)
    assert z20 < z40
    assert fine.fluid["cell_size_m"] == 0.02


def test_joint_quadratic_damping_fit_holds_steps_and_resonance(no1: Dataset, no2: Dataset) -> None:
    """data/fits/no1_no2_f50_quadratic: the DMTP fitted at 50 % on No.1's steps and No.2's sines
    together with quadratic damping. Re-evaluated here: at resonance (T = 2 s) its mean E is
    within the issue's 1.0, and over all 30 cases it beats the step-only and sine-only fits
    (each of which fails the other excitation: T = 2 s E 4.1, steps E 0.45)."""
    def mean_E(params, cases) -> float:  # type: ignore[no-untyped-def]
        return _mean_E(params, cases, no1.tank)

    joint = _fit_at_50("no1_no2_f50_quadratic")
    assert joint.d1_1prad > 0 and joint.d2_1prad > 0
    steps_only, sines_only = load_fitted(FITS, "dmtp", 0.5), load_fitted(DATA / "fits" / "no2_sine_f50", "dmtp", 0.5)
    resonance = [c for c in no2.select(0.5) if c.period_s == 2.0]
    assert mean_E(joint, resonance) <= 1.0 < mean_E(sines_only, resonance) < mean_E(steps_only, resonance)
    every = no1.select(0.5) + no2.select(0.5)
    assert mean_E(joint, every) < min(mean_E(steps_only, every), mean_E(sines_only, every))


def test_weighing_the_datasets_alike_improves_the_steps_and_keeps_resonance(no1: Dataset, no2: Dataset) -> None:
    """data/fits/no1_no2_f50_weighted (``--weights dataset``): against the fit where every case
    weighs alike (No.2's 25 sines then outweigh No.1's 5 steps), lower mean E on the steps and on
    the sines; at resonance (T = 2 s) mean E within the issue's 1.0; in the free phase of the
    one-way CFD DLC (t >= 11.5 s) its Fy RMS within the issue's 1.2 x the CFD's."""
    def mean_E(params, cases) -> float:  # type: ignore[no-untyped-def]
        return _mean_E(params, cases, no1.tank)

    weighted, alike = _fit_at_50("no1_no2_f50_weighted"), _fit_at_50("no1_no2_f50_quadratic")
    steps, sines = no1.select(0.5), no2.select(0.5)
    assert mean_E(weighted, steps) < mean_E(alike, steps)
    assert mean_E(weighted, sines) < mean_E(alike, sines)
    assert mean_E(weighted, [c for c in sines if c.period_s == 2.0]) <= 1.0
    model_rms, cfd_rms = _free_phase_fy_rms(weighted, no1.tank)
    assert model_rms <= 1.2 * cfd_rms


def test_breaking_damping_holds_the_steps_and_resonance_in_one_dmtp(no1: Dataset, no2: Dataset) -> None:
    """data/fits/no1_no2_f50_breaking (``--damping breaking --weights no1_step=10,no2_sine=1``):
    one DMTP at 50 % on No.1's steps and No.2's sines with mean E 0.105 on the steps and 1.05 at
    resonance (T = 2 s), where with quadratic damping the best compromise was 0.241 / 0.86 and a
    step-fitted DMTP rings to 4.1 there. Re-evaluated here: it beats the quadratic-damping
    weighted fit on the steps by more than half while staying within 1.25 x of its resonance E;
    beats the step fit at resonance by 3.9x at about its step E (within 1.15 x); its
    breaking is what does it (the same parameters without it: resonance several times worse);
    and in the free phase of the one-way CFD DLC (t >= 11.5 s) its Fy RMS stays within 1.2 x
    the CFD's. (The issue's 0.1 / 1.0 together is not reached: 5 % off on both.)"""
    import dataclasses

    def mean_E(params, cases) -> float:  # type: ignore[no-untyped-def]
        return _mean_E(params, cases, no1.tank)

    brk, weighted = _fit_at_50("no1_no2_f50_breaking"), _fit_at_50("no1_no2_f50_weighted")
    steps_only = load_fitted(FITS, "dmtp", 0.5)
    assert brk.kb1_1prad > 0 and brk.wb1_radps > 0
    steps, resonance = no1.select(0.5), [c for c in no2.select(0.5) if c.period_s == 2.0]
    E_steps, E_res = mean_E(brk, steps), mean_E(brk, resonance)
    assert E_steps < 0.5 * mean_E(weighted, steps) and E_res < 1.25 * mean_E(weighted, resonance)
    assert E_steps < 1.15 * mean_E(steps_only, steps) and 3.5 * E_res < mean_E(steps_only, resonance)
    assert 3 * E_res < mean_E(dataclasses.replace(brk, kb1_1prad=0.0, kb2_1prad=0.0), resonance)
    assert E_steps == pytest.approx(0.105, abs=0.003) and E_res == pytest.approx(1.047, abs=0.01)
    model_rms, cfd_rms = _free_phase_fy_rms(brk, no1.tank)
    assert model_rms <= 1.2 * cfd_rms


def test_memory_damping_takes_resonance_to_1_at_the_step_fit_of_breaking_damping(no1: Dataset, no2: Dataset) -> None:
    """data/fits/no1_no2_f50_memory (``--damping memory --weights no1_step=11,no2_sine=1 --start
    data/fits/no1_no2_f50_breaking``): the DMTP at 50 % with its mode-1 damping raised by a
    breaking intensity with a memory of ~2 s reaches mean E 0.101 on No.1's steps and 1.000 at
    resonance (T = 2 s), where breaking damping alone stays at 0.105 / 1.047: better on both.
    Its memory is what holds resonance (the same parameters with the memory gains off: 1.45 at
    T = 2 s, the steps unchanged, as a memory that only builds up under sustained sloshing
    should); its free phase in the one-way CFD DLC stays within 1.2 x the CFD's Fy RMS. (The
    issue's 0.1 / 1.0 together: 1.3 % off on the steps.)"""
    import dataclasses

    def mean_E(params, cases) -> float:  # type: ignore[no-untyped-def]
        return _mean_E(params, cases, no1.tank)

    mem, brk = _fit_at_50("no1_no2_f50_memory"), _fit_at_50("no1_no2_f50_breaking")
    assert mem.has_memory and 1.0 < mem.tm_s < 5.0
    steps, resonance = no1.select(0.5), [c for c in no2.select(0.5) if c.period_s == 2.0]
    E_steps, E_res = mean_E(mem, steps), mean_E(mem, resonance)
    assert E_steps < mean_E(brk, steps) and E_res < mean_E(brk, resonance)
    assert E_steps == pytest.approx(0.1013, abs=0.001) and E_res == pytest.approx(0.9999, abs=0.003)
    off = dataclasses.replace(mem, km1_s=0.0, km2_s=0.0)
    assert mean_E(off, steps) == pytest.approx(E_steps, rel=0.01) and mean_E(off, resonance) > 1.4 * E_res
    model_rms, cfd_rms = _free_phase_fy_rms(mem, no1.tank)
    assert model_rms <= 1.2 * cfd_rms


def test_the_hardened_sp_follows_the_steps_frequency_rise(no1: Dataset, no2: Dataset) -> None:
    """data/fits/no1_step_hardened: the SP fitted on No.1's steps with the hardening
    (``slosh-cosim fit data/no1_step.h5 --model sp --hardening``). The CFD's free-sloshing
    frequency rises with the step; a trammel follows that by its geometry, a single pendulum
    cannot, and with a fitted kh it does:

    - its mean E on the steps beats the linear step fit's at every fill from 25 to 60 % (by at
      least a fifth at 25-50 %) and is never worse, and so does its family at the held-out fills
      of data/no1_heldout.h5 (at 33-55 % by at least a tenth);
    - its small-swing frequency lands within 1 % of the liquid's linear f1 at 40-75 %, where the
      linear fit had to sit 1.6-2.2 % above it to average over the amplitudes;
    - kh falls with fill as the liquid's frequency rise about a tilted surface does
      (:mod:`cosim.physics.modal_tilted`, lambda_1(alpha) ~ 1 + beta alpha^2): at 25-50 % it is within
      15 % of ``(8 beta + 1) / 3``, the kh whose rise with the swing, (3 kh - 1) A^2 / 16,
      equals the tilted liquid's, beta A^2 / 2, at a tilt A equal to the swing (as after a step
      from rest);
    - the price: under No.2's resonant sines (T = 2 s) it rings at least 1.5 x more than the
      linear step fit at 25-60 % (its frequency is now the liquid's, its damping a step fit's)."""
    import numpy as np

    from cosim.physics.modal_tilted import TILT_GRID_RAD, tilt_factor_table
    hard_dir = DATA / "fits" / "no1_step_hardened"
    tank = no1.tank

    def mean_E(p, cases, fill: float) -> float:  # type: ignore[no-untyped-def]
        return _mean_E(p, cases, tank, fill)

    for fill in (0.25, 0.4, 0.5, 0.6, 0.75, 0.9):
        lin, hard = load_fitted(FITS, "sp", fill), load_fitted(hard_dir, "sp", fill)
        E_lin, E_hard = mean_E(lin, no1.select(fill), fill), mean_E(hard, no1.select(fill), fill)
        assert E_hard <= 1.001 * E_lin, fill
        if fill <= 0.6:
            assert E_hard < (0.8 if fill <= 0.5 else 0.95) * E_lin, fill
            res = [c for c in no2.select(fill) if c.period_s == 2.0]
            assert mean_E(hard, res, fill) > 1.5 * mean_E(lin, res, fill), fill
        if 0.4 <= fill <= 0.75:
            f1 = modes(tank, fill, 1).modes[0].freq_Hz
            assert abs(math.sqrt(tank.g_mps2 / hard.L_m) / (2 * math.pi) / f1 - 1) < 0.01, fill
        if fill <= 0.5:
            table = np.array(tilt_factor_table(tank.a_m, tank.b_m, tank.depth_from_fill(fill)))
            beta = np.polyfit(np.array(TILT_GRID_RAD[:5]) ** 2, table[:5], 2)[-2]
            assert hard.kh_1prad2 == pytest.approx((8 * beta + 1) / 3, rel=0.15), fill
    khs = [load_fitted(hard_dir, "sp", f).kh_1prad2 for f in (0.25, 0.4, 0.5, 0.6, 0.75)]
    assert all(a > b for a, b in zip(khs, khs[1:], strict=False))
    held = load_dataset(DATA / "no1_heldout.h5")
    for fill in held.fills:
        E_lin = mean_E(load_fitted(FITS, "sp", fill), held.select(fill), fill)
        E_hard = mean_E(load_fitted(hard_dir, "sp", fill), held.select(fill), fill)
        assert E_hard <= (0.9 if fill <= 0.55 else 1.02) * E_lin, fill


def test_the_modal_liquid_holds_at_every_fill_without_fitting(no1: Dataset) -> None:
    """The ``modal`` backend's liquid (linear theory: first two modes over the exact quasi-static
    liquid, the tilted frequency law, 2 % damping; nothing fitted) on the CFD steps at the six
    fitted fills of No.1 and the five held-out ones: closer to the CFD than the geometry-based
    defaults of every pendulum kind at every fill, and the tilted frequency law closer than
    constant frequencies at every fill (the CFD-fitted families stay closer still)."""
    import numpy as np

    from cosim.dataset.store import load_dataset
    from cosim.fitting.loss import case_loss_of
    from cosim.pendulum.models import make_model
    from cosim.physics.modal_model import ModalOptions, ModalSloshModel

    heldout = load_dataset(DATA / "no1_heldout.h5")
    for ds in (no1, heldout):
        for fill in ds.fills:
            cases = ds.select(fill, "step")

            def mean_E(model, cases=cases) -> float:  # type: ignore[no-untyped-def]
                return float(np.mean([math.sqrt(case_loss_of(model, c).sum()) for c in cases]))

            tilted = mean_E(ModalSloshModel(ds.tank, fill, ModalOptions(2, 0.02, 1.0, "tilted-cg", "tilted")))
            fixed = mean_E(ModalSloshModel(ds.tank, fill, ModalOptions(2, 0.02, 1.0, "tilted-cg", "fixed")))
            for kind in ("sp", "tp", "dmtp", "tpsp"):
                _, per = loss_of(kind, make_model(kind, ds.tank, fill).params, ds.tank, fill, cases)
                default = float(np.mean(np.sqrt(per.sum(axis=1))))
                assert tilted < default, (fill, kind, tilted, default)
            assert tilted < fixed, (fill, tilted, fixed)
