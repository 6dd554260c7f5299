import numpy as np
import pytest

from workbench.config import Config
from workbench.core.control.reference_names import reference_by_name
from workbench.core.control.references import (
    BUILTIN_REFERENCES,
    JUMP_OFFSET_M,
    builtin_reference,
    load_reference_csv,
)
from workbench.errors import InputError


@pytest.mark.parametrize("name", BUILTIN_REFERENCES)
def test_builtins_respect_robot_limits(name):
    cfg = Config()
    ref = builtin_reference(name, cfg)
    assert len(ref) > 100
    assert np.all(np.diff(ref.t_s) > 0)
    assert ref.v_mps.max() <= cfg.robot.v_max_mps
    assert np.max(np.abs(ref.v_mps * ref.kappa_1pm)) <= cfg.robot.w_max_radps
    assert ref.v_mps[0] == 0 and ref.v_mps[-1] == 0


def test_curve_turns_ninety_degrees_and_jump_steps_sideways():
    curve = builtin_reference("curve")
    assert curve.psi_rad[-1] == pytest.approx(np.pi / 2, abs=0.02)
    jump = builtin_reference("jump")
    steps = np.abs(np.diff(jump.y_m))
    assert steps.max() == pytest.approx(JUMP_OFFSET_M)
    assert np.sum(steps > 0.1) == 1


def _write(tmp_path, text):
    p = tmp_path / "ref.csv"
    p.write_text(text)
    return p


def test_csv_roundtrip(tmp_path):
    ref = builtin_reference("s-curve")
    rows = "\n".join(",".join(f"{v:.9g}" for v in r) for r in ref.as_array())
    p = _write(tmp_path, "t,x,y,psi,v,kappa\n" + rows + "\n")
    back = load_reference_csv(p)
    np.testing.assert_allclose(back.as_array(), ref.as_array(), rtol=1e-8, atol=1e-8)
    assert len(reference_by_name(str(p))) == len(ref)


@pytest.mark.parametrize(
    "text, message",
    [
        ("t,x,y,psi,v,kappa\n0,0,0,0,1,0\n", "at least 2"),
        ("t,x,y,psi,v,kappa\n0,0,0,0,1,0\n1,nan,0,0,1,0\n", "NaN"),
        ("t,x,y,psi,v,kappa\n0,0,0,0,1,0\n0,1,0,0,1,0\n", "increase"),
        ("t,x,y,psi,v\n0,0,0,0,1\n1,1,0,0,1\n", "missing column"),
        ("t,x,y,psi,v,kappa\n0,0,0,0,1,0\n1,abc,0,0,1,0\n", "number"),
    ],
)
def test_csv_bad_input(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        load_reference_csv(_write(tmp_path, text))


def test_unknown_reference():
    with pytest.raises(InputError, match="unknown reference"):
        reference_by_name("zigzag")
    with pytest.raises(InputError, match="not found"):
        reference_by_name("missing.csv")
