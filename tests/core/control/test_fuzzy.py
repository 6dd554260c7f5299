import numpy as np
import pytest

from workbench.core.control import fuzzy

CENTRE = dict(zip(fuzzy.LABELS, fuzzy.CENTRES))
# Table 2 of the paper, typed in again here: rows ec_n NB..PB, columns e_n NB..PB
PAPER_TABLE2 = """
PB PB PM PM ZO
PB PM PM ZO ZO
PM PM ZO NM NM
ZO ZO NM NM NB
ZO NM NM NB NB
"""


def test_reproduces_table2_at_label_centres():
    rows = [line.split() for line in PAPER_TABLE2.strip().splitlines()]
    ec, e = np.meshgrid(fuzzy.CENTRES, fuzzy.CENTRES, indexing="ij")
    out = fuzzy.infer(e.ravel(), ec.ravel()).reshape(5, 5)
    expected = np.array([[CENTRE[lab] for lab in row] for row in rows])
    np.testing.assert_allclose(out, expected, atol=1e-12)


def test_output_bounded_and_inputs_clipped():
    rng = np.random.default_rng(0)
    e = rng.uniform(-3, 3, 1000)
    ec = rng.uniform(-3, 3, 1000)
    out = fuzzy.infer(e, ec)
    assert np.all(out >= -1) and np.all(out <= 1)
    np.testing.assert_allclose(fuzzy.infer(np.array([5.0]), np.array([-7.0])), fuzzy.infer(np.array([1.0]), np.array([-1.0])))


def test_interpolates_between_centres():
    # halfway between ZO/ZO (ZO) and e=NM/ec=ZO (PM): weighted average gives half of PM
    assert fuzzy.infer(np.array([-0.25]), np.array([0.0]))[0] == pytest.approx(0.25)


def test_sign_convention_growing_error_increases_gain():
    e_n, ec_n = fuzzy.gain_scheduler_inputs(np.array([0.3, 0.0, 0.05]), np.array([1.0, 0.0, -1.0]), 0.3, 1.0)
    dl = fuzzy.infer(e_n, ec_n)
    assert dl[0] > 0.5  # large and growing -> increase
    assert dl[1] == pytest.approx(0.0)  # none, steady -> hold
    assert dl[2] < 0  # small and shrinking -> relax


def test_centred_mapping_relaxes_when_steady_and_raises_when_large():
    e_n, ec_n = fuzzy.gain_scheduler_inputs(np.array([0.0, 0.15, 0.3, 0.3]), np.array([0.0, 0.0, 0.0, 1.0]), 0.3, 1.0,
                                            centred=True)
    np.testing.assert_allclose(e_n, [1.0, 0.0, -1.0, -1.0])
    dl = fuzzy.infer(e_n, ec_n)
    assert dl[0] == pytest.approx(-0.5)  # no error, steady: NM (relax below the PSO value)
    assert dl[1] == pytest.approx(0.0)  # half the scale, steady: hold
    assert dl[2] == pytest.approx(0.5)  # large, steady: PM (raise)
    assert dl[3] == pytest.approx(1.0)  # large and growing: PB
