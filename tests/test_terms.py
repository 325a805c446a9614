"""The restricted term language of model.json and solve specs."""

import numpy as np
import pytest

from pipeline.core.terms import TermError, evaluate_rhs, parse_term


def test_terms_evaluate_like_numpy():
    q = np.linspace(-2, 2, 7)
    v = np.linspace(1, 3, 7)
    t = parse_term("sin(thigh_r - shank_r)*shank_r_dot**2")
    assert t.variables == {"thigh_r", "shank_r", "shank_r_dot"}
    got = t({"thigh_r": q, "shank_r": 0.5 * q, "shank_r_dot": v})
    assert np.allclose(got, np.sin(0.5 * q) * v**2)
    assert parse_term("-2.5 + abs(u_thigh_r) / 2")({"u_thigh_r": -3.0}) == pytest.approx(-1.0)
    assert parse_term("sign(knee_l_ddot)")({"knee_l_ddot": np.array([-2, 0, 3])}).tolist() == [
        -1,
        0,
        1,
    ]


@pytest.mark.parametrize(
    "bad",
    [
        "__import__('os').system('true')",
        "thigh_r.real",
        "open('x')",
        "exp(thigh_r)",
        "thigh_r if 1 else 0",
        "[thigh_r]",
        "lambda: 1",
        "thigh_r @ shank_r",
        "'text'",
        "thigh_r == 1",
        "sin(thigh_r, 2)",
        "",
        "1 +",
        "True",
        "x" * 600,
    ],
)
def test_anything_outside_the_language_is_rejected(bad):
    with pytest.raises(TermError):
        parse_term(bad)


def test_allowed_names_and_rhs():
    with pytest.raises(TermError, match="unknown variable"):
        parse_term("cos(knee_l)", allowed={"thigh_r"})
    vals = {"thigh_r": np.array([0.0, 1.0]), "u_thigh_r": np.array([2.0, 2.0])}
    rhs = [("cos(thigh_r)", -3.0), ("u_thigh_r", 1.0)]
    assert np.allclose(evaluate_rhs(rhs, vals), -3 * np.cos(vals["thigh_r"]) + 2)
