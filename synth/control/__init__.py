"""Learning control of point-to-point movements (the paper's Section 4): model (3), its terms
compiled for the integrator, the test-control families, shooting and the learner, and
``rotosynth solve``'s spec and report. The floor every other part of :mod:`synth` stands on."""

from pipeline.core.lazy import lazy_names

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "CONTROLS": ".learner",
    "FAMILIES": ".learner",
    "DofGoal": ".learner",
    "Infeasible": ".learner",
    "Movement": ".learner",
    "Solution": ".learner",
    "fixed_time": ".learner",
    "solve_energy_optimal": ".learner",
    "solve_time_optimal": ".learner",
    "time_optimal": ".learner",
    "ReducedModel": ".model",
    "model_from_json": ".model",
    "Simulator": ".simulate",
    "gravity_coefficient": ".anthropometry",
    "gravity_terms": ".anthropometry",
    "primitive_movements": ".primitives",
    "phase_dynamics": ".gait_models",
    "SpecError": ".spec",
    "read_spec": ".spec",
    "plot_solution": ".report",
    "solution_document": ".report",
}

__all__ = list(_LAZY)


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
