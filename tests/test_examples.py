"""The examples run and reproduce their numbers (pinned regression values, each with
an independent check where one exists)."""


import numpy as np
import pytest

import fipy_granular as fg
from examples import fig_perco, fig_segregation_case_c, fig_segregation_diff_shape


def test_fig_segregation_diff_shape(tmp_path):
    out = fig_segregation_diff_shape.run(tmp_path)
    assert (tmp_path / "fig_segregation_diff_shape.png").stat().st_size > 10000
    assert out["eta"] == pytest.approx(0.1501, abs=1e-4)
    assert out["phi_r_L"] > out["phi_m_L"]  # segregation already at the pour point
    # pinned (steady_fill, exact form, 1000 points; tolerance: ODE rtol 1e-12)
    assert out["phi_r_L"] == pytest.approx(0.53437, abs=1e-5)
    assert out["phi_r(x=0.1L)"] == pytest.approx(0.45423, abs=1e-5)
    assert out["phi_r(x=0.5L)"] == pytest.approx(0.51025, abs=1e-5)
    # at x = L the leading order differs from the exact form by O(d / (psi L))
    assert abs(out["phi_r_L_leading"] - out["phi_r_L"]) < 1e-2


def test_fig_segregation_case_c(tmp_path):
    out = fig_segregation_case_c.run(tmp_path)
    assert (tmp_path / "fig_segregation_case_c.png").stat().st_size > 10000
    assert out["eta"] == pytest.approx(0.29, abs=2e-3)
    assert out["eta_local_deep"] == pytest.approx(out["eta"], rel=1e-3)
    # a fit over the bottom tenth sees an effective exponent below eta (pinned)
    assert out["eta_fit_bottom_tenth"] == pytest.approx(0.2272, abs=1e-3)
    assert out["eta_fit_bottom_tenth"] < out["eta"]


def test_fig_perco(tmp_path):
    out = fig_perco.run(tmp_path)
    for name in ("fig_perco_a_complete_segregation.png", "fig_perco_b_stratification.png"):
        assert (tmp_path / name).stat().st_size > 10000
    assert out["front_width"] < 25.0 and out["phi_pour"] > 0.95 and out["phi_wall"] < 0.05
    assert out["layer_pairs"] >= 4 and out["min_swing"] > 0.5
    assert out["wavelength"] == pytest.approx(11.7, abs=0.6)  # pinned, +- one deposit cell


def test_segregation_strength(tmp_path):
    from examples import segregation_strength
    rows = segregation_strength.run(tmp_path)
    for case in ("A", "B"):
        eta = [r["eta"] for r in rows if r["case"] == case]
        spread = [r["spread"] for r in rows if r["case"] == case]
        assert np.all(np.diff(eta) > 0) and np.all(np.diff(spread) > 0)
    # the 6-degree roughness difference is the paper's case B
    b6 = [r for r in rows if r["case"] == "B" and r["difference_deg"] == 6.0][0]
    assert b6["eta"] == pytest.approx(fg.power_law_exponent(fg.presets.case_b()), rel=1e-12)


def test_regime_map_corners(tmp_path):
    """A reduced map: the three regimes where the full map (README) puts them."""
    from examples import regime_map
    out = regime_map.run(tmp_path, workdir=tmp_path / "sweep", diffs=[-8.0, 12.0],
                         lams=[0.0, 12.0, 40.0])
    reg = out["regimes"]
    assert reg[0, 0] == "continuous segregation" and reg[1, 0] == "continuous segregation"
    assert reg[0, 2] == "complete segregation"
    assert reg[1, 1] == "stratification"
    assert (tmp_path / "regime_map.png").exists() and (tmp_path / "regime_map.csv").exists()
