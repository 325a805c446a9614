"""What ``rotosynth solve`` writes: the solution as JSON, and an optional plot."""

from __future__ import annotations

from .learner import Solution


def solution_document(sol: Solution, *, samples: int = 101) -> dict:
    """The ``OUT.json`` content of DESIGN.md (plus the objective, family and T_min)."""
    t, q, _, u = sol.sample(samples)
    params = sol.params()
    return {
        "T_s": sol.T_s,
        "energy": sol.energy,
        "work": sol.work,
        "final_state_error": sol.final_state_error,
        "solve_time_s": sol.solve_time_s,
        "objective": sol.objective,
        "control": sol.family,
        "T_min_s": sol.T_min_s,
        "simulations": sol.evaluations,
        **({"pause_ratio": sol.extra["pause_ratio"]} if "pause_ratio" in sol.extra else {}),
        **({"candidates": sol.extra["candidates"]} if "candidates" in sol.extra else {}),
        "dofs": {
            name: {
                "params": params[name],
                "t_s": t.tolist(),
                "q": q[:, i].tolist(),
                "u": u[:, i].tolist(),
            }
            for i, name in enumerate(sol.movement.model.dofs)
        },
    }


def plot_solution(sol: Solution, path) -> None:
    """Angles and controls against time, one row per DOF, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, q, _, u = sol.sample(401)
    n = sol.movement.model.n_dof
    fig, axes = plt.subplots(n, 2, figsize=(9, 2.2 * n + 0.6), squeeze=False, sharex=True)
    for i, name in enumerate(sol.movement.model.dofs):
        g = sol.movement.goals[i]
        axes[i, 0].plot(t, q[:, i], color="tab:blue")
        axes[i, 0].plot([0, sol.T_s], [g.q0, g.qf], "o", color="k", ms=4)
        axes[i, 0].set_ylabel(f"{name}\nq")
        axes[i, 1].plot(t, u[:, i], color="tab:red")
        axes[i, 1].axhline(g.u_max, color="0.6", lw=0.8, ls="--")
        axes[i, 1].axhline(-g.u_max, color="0.6", lw=0.8, ls="--")
        axes[i, 1].set_ylabel("u")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(
        f"{sol.objective}-optimal {sol.family}: T = {sol.T_s:.4g} s, energy = {sol.energy:.4g}"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["plot_solution", "solution_document"]
