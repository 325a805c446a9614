"""``rotosynth solve``: specs in, OUT.json out, bad specs and infeasible requests exit 2."""

import json
import math

import pytest

from pipeline.app.cli import main

SPEC = """
objective = "{objective}"
control = "{control}"
T_s = {T}
[dof.x]
q0 = 0.0
qf = 1.0
u_max = 4.0
f = "0"
[dof.thigh_r]
q0 = -1.5707963267948966
qf = -1.0
v0 = 0.1
vf = -0.2
u_max = 40.0
f = "9.81 * cos(thigh_r) + 0.3 * thigh_r_dot"
"""


def write(tmp_path, text):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "objective, control",
    [
        ("energy", "bang-slope-bang"),
        ("energy", "bang-pause-bang"),
        ("energy", "auto"),
        ("time", "bang-bang"),
    ],
)
def test_solve_writes_the_documented_json(tmp_path, objective, control):
    spec = write(tmp_path, SPEC.format(objective=objective, control=control, T=1.5))
    out = tmp_path / "res" / "out.json"
    assert main(["solve", str(spec), "-o", str(out), "--plot", str(tmp_path / "p.png")]) == 0
    doc = json.loads(out.read_text())
    for key in ("T_s", "energy", "final_state_error", "solve_time_s", "dofs"):
        assert key in doc
    assert doc["final_state_error"] <= 1e-6
    assert set(doc["dofs"]) == {"x", "thigh_r"}
    x = doc["dofs"]["x"]
    assert x["q"][0] == 0.0 and x["q"][-1] == pytest.approx(1.0, abs=1e-6)
    assert len(x["t_s"]) == len(x["u"]) == 101
    assert max(abs(v) for v in x["u"]) <= 4.0 + 1e-9
    if objective == "time":
        assert doc["T_s"] >= 1.0 - 1e-9  # x alone needs 2 sqrt(1 / 4) = 1 s
    else:
        assert doc["T_s"] == 1.5
    assert (tmp_path / "p.png").stat().st_size > 1000
    if control == "auto":  # the pendulum's optimum is an extremal, below its ramp's energy
        assert doc["dofs"]["thigh_r"]["params"]["family"] == "extremal"


@pytest.mark.parametrize(
    "text, match",
    [
        ("objective = 'energy'\nT_s = [1", "malformed TOML"),
        ("objective = 'fast'\n[dof.x]\nq0=0\nqf=1\nu_max=1", "objective"),
        ("T_s = 1.0\n[dof.x]\nq0=0\nqf=1", "u_max"),
        ("T_s = 1.0\n[dof.x]\nq0=0\nqf=1\nu_max=1\nf='__import__(\"os\")'", "only sin"),
        ("T_s = 1.0\n[dof.x]\nq0=0\nqf=1\nu_max=1\nf='cos(y)'", "unknown variable"),
        ("T_s = 1.0\n[dof.x]\nq0=0\nqf=nan\nu_max=1", "finite"),
        ("T_s = 1.0\nbogus = 2\n[dof.x]\nq0=0\nqf=1\nu_max=1", "unknown key"),
        ("T_s = 0.5\n[dof.x]\nq0=0\nqf=1\nu_max=1", "infeasible: DOF x"),
    ],
)
def test_bad_specs_exit_2_with_one_line(tmp_path, capsys, text, match):
    spec = write(tmp_path, text)
    out = tmp_path / "out.json"
    assert main(["solve", str(spec), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    assert not out.exists()


def test_infeasible_names_reachable_range(tmp_path, capsys):
    spec = write(
        tmp_path,
        f"""
objective = "time"
[dof.thigh_r]
q0 = {-math.pi / 2}
qf = 0.3
u_max = 5.0
f = "9.81 * cos(thigh_r)"
""",
    )
    assert main(["solve", str(spec), "-o", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "thigh_r" in err and "reachable" in err
