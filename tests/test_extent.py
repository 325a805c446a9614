"""identify.extent: which identified terms carry to new postures (kinds, ensemble, sign)."""

from __future__ import annotations

import pytest

from identify.extent import mark_terms, term_kind


@pytest.mark.parametrize(
    ("dof", "term", "kind", "physical"),
    [
        ("thigh_l", "cos(thigh_l)*(9.81 + hip_y_ddot) - sin(thigh_l)*hip_x_ddot", "gravity", True),
        ("shank_r", "cos(shank_r)", "gravity", True),
        ("shank_r", "sin(shank_r)", "posture", False),
        ("thigh_r", "sin(shank_r)", "posture", False),
        ("foot_l", "foot_l_dot*abs(foot_l_dot)", "damping", False),
        ("foot_l", "1", "constant", False),
        ("shank_l", "sin(shank_l - thigh_l)*thigh_l_dot**2", "coupling", True),
        ("foot_r", "cos(foot_r - shank_r)*shank_r_ddot", "coupling", True),
        ("shank_l", "sin(shank_l - foot_l)*foot_l_dot**2", "coupling", False),  # its child
        ("thigh_r", "sin(thigh_r - trunk)*trunk_dot**2", "coupling", False),  # both at the hip
        ("trunk", "u_trunk", "control", True),
    ],
)
def test_term_kinds(dof, term, kind, physical):
    assert term_kind(dof, term) == (kind, physical)


def _entry(rhs, std, inclusion, role="swing"):
    return {"phase": "SS", "role": role, "rhs": rhs, "coef_std": std, "inclusion": inclusion}


def test_marks_from_ensemble_and_sign():
    rhs = [
        ["cos(shank_l)", -35.0],  # restoring, 7 sigma: extends
        ["sin(shank_l - thigh_l)*thigh_l_dot**2", -1.2],  # 1.9 sigma: not determined
        ["cos(shank_l - thigh_l)*thigh_l_ddot", -0.5],  # kept in 85 %: not
        ["shank_l_dot", -13.0],  # damping: a fit of the phase
        ["u_shank_l", 1.0],
    ]
    marks = mark_terms("shank_l", _entry(rhs, [5.0, 0.63, 0.1, 1.0, 0.0], [1, 1, 0.85, 1, 1]))
    assert [m.extends for m in marks] == [True, False, False, False, True]
    assert "sign not determined" in marks[1].why and "85 %" in marks[2].why
    # a swing shank whose gravity topples it contradicts rigid-body gravity; standing
    # on its distal end (the stance role) the same sign is right
    flipped = [["cos(shank_l)", 35.0], ["u_shank_l", 1.0]]
    assert not mark_terms("shank_l", _entry(flipped, [1.0, 0.0], [1, 1]))[0].extends
    assert mark_terms("shank_l", _entry(flipped, [1.0, 0.0], [1, 1], "stance"))[0].extends
    # an inertial coupling of the wrong sign does not extend
    pushed = [["sin(foot_r - shank_r)*shank_r_dot**2", 2.0], ["u_foot_r", 1.0]]
    assert "contradicts" in mark_terms("foot_r", _entry(pushed, [0.1, 0.0], [1, 1]))[0].why
