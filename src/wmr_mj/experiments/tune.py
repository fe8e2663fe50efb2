"""Tuning: a seeded Optuna study over a controller's parameters, judged on members it never saw.

**Members.** Tuning member ``j`` of a scenario is its ensemble member
``TUNING_OFFSET + j`` (:func:`tuning_members`): member ``k``'s draws depend on the scenario's
seed and ``k`` alone, and every ensemble ``compare``, a suite or a sweep judges on has members
``0 .. n-1`` with ``n <= MAX_MEMBERS < TUNING_OFFSET``, so no judging member (the nominal
member 0 included) is ever a tuning member. ``wmr-mj run SCENARIO --member 1000003``
rebuilds tuning member 3.

**Objective.** Per training scenario, a statistic (``objective_stat``: the mean by default,
the largest value, or the CVaR, the mean of the worst share ALPHA) of the objective metric
over its tuning members, divided by the same statistic of the controller with its parameters
as loaded (the scenario's, after ``--params`` and ``--set``: the *baseline*) on the same
members; then the mean over the scenarios (a family's tuning draws are its members,
:mod:`.training`). 1.0 is the loaded parameters; lower is better. A trial with a
diverged member, or a non-finite objective on one, is infeasible: with TPE it is told to
Optuna with its value and a violated constraint (``Trial.set_constraint``), so TPE ranks it
behind every feasible trial; CMA-ES and random search have no constraints, so there it is
told as FAILED (CMA-ES then learns nothing from it). A combination of values the scenario
checks refuse (each bound alone was checked first) is told as FAILED too. Neither is ever
the best trial.

**Trial 0** is the parameters as loaded when they are one point of the space (the same in
every scenario and inside every range), so the best trial is never worse than them on the
tuning members (objective 1.0).

**Generations.** Trials are asked :data:`GENERATION` at a time, their members run as one
job on an engine (batches of one scenario's members across the generation's trials), then
told in trial order. The sampler is reseeded each generation from ``(seed, generation)``,
so a study depends on its command alone: not on the workers, the engine, or an interruption
(``resume``: the asked trials of an interrupted generation stay RUNNING with their
parameters and are run and told on resume; a generation cut short while being asked is
marked FAILED and asked again).

**Judging.** After the search the best parameters and the loaded ones run on the judging
members (``compare``'s ensemble, members ``0 .. judge_members-1``) and are compared with the
paired statistics of :mod:`.results` (``held_out``: a compare JSON of controllers
``"tuned"`` and ``"default"``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..scenario import Scenario
from . import study as study_mod
from .chunk import Chunk, simulate_chunk
from .engine import CHUNK, Engine, LocalEngine, check_memory, chunks
from .ensemble import MAX_MEMBERS
from .results import SUMMARY_METRICS, compare_results
from .space import Dimension, check_space, loaded_point, parse_space
from .training import TUNING_OFFSET, Target, judging_set, nominal, tuning_set
from .tune_defaults import GENERATION, JUDGE_MEMBERS, SAMPLERS
from .tune_report import held_out_line

assert TUNING_OFFSET > MAX_MEMBERS


def tuning_members(scenario: Scenario, members: int) -> list[Scenario]:
    """The tuning members of ``scenario``: its members ``TUNING_OFFSET + j``, ``j < members``."""
    return tuning_set(scenario, members)


@dataclass
class TuneResult:
    """What :func:`tune` returns.

    Attributes:
        json: the study JSON of ``docs/formats.md``.
        study: the Optuna study (for plots).
        best_params: the best trial's tuned keys -> values (empty if no trial is feasible).
        held_out_line: one line: whether tuning helped on the judging members.
    """

    json: dict[str, Any]
    study: Any
    best_params: dict[str, Any]
    held_out_line: str


def _run(
    scenarios: Sequence[Scenario],
    controller: str,
    engine: Engine,
    chunk: int,
    tick: Callable[[int], None],
) -> list[dict[str, Any]]:
    """Every scenario's metrics, run in fixed chunks of consecutive scenarios."""
    jobs = [
        Chunk(scenarios=tuple(scenarios[i] for i in part), controllers=controller)
        for part in chunks(len(scenarios), chunk)
    ]
    check_memory([j.scenarios for j in jobs], engine)
    done = engine.map(simulate_chunk, jobs, lambda i, _r: tick(len(jobs[i].scenarios)))
    return [dict(m.metrics) for part in done for m in part]


def tune(
    scenarios: Sequence[str],
    controller: str,
    *,
    families: Sequence[str] = (),
    space: Sequence[str] | Mapping[str, str] | None = None,
    trials: int = 64,
    members: int = 8,
    sampler: str = "tpe",
    seed: int = 0,
    objective: str = "rms_position_error_m",
    objective_stat: str = "mean",
    overrides: Mapping[str, Any] | None = None,
    engine: Engine | None = None,
    storage: str | None = None,
    resume: bool = False,
    judge_members: int = JUDGE_MEMBERS,
    generation: int = GENERATION,
    chunk: int = CHUNK,
    progress: Callable[[float], None] | None = None,
) -> TuneResult:
    """Tune ``controller`` on the tuning members of ``scenarios``; judge on the held-out ones.

    Args:
        scenarios: training scenarios (paths or bundled names), each with its own name.
        families: training families (paths or bundled names): their tuning draws train,
            their draws ``0 .. judge_members-1`` judge.
        controller: the registered controller tuned.
        space: ``["KEY=SPEC", ...]`` or ``{KEY: SPEC}`` (:mod:`.space`); None: the
            controller's declared ``TUNABLE`` space.
        trials: trials in the study (with ``resume``: in all, those already told included).
        members: tuning members a scenario.
        sampler: ``"tpe"``, ``"cmaes"`` or ``"random"``.
        seed: the sampler's seed.
        objective: the metric minimised (one of the summarised metrics).
        objective_stat: how a scenario's members are summarised: ``"mean"``, ``"max"`` or
            ``"cvar:ALPHA"`` (the mean of the worst share ALPHA), see
            :func:`.study.summarize`.
        overrides: dotted keys applied to every scenario first (``--params``, ``--set``).
        engine: where the members run (default: :class:`LocalEngine` on every core).
        storage: an Optuna storage URL (``sqlite:///study.db``); None: in memory.
        resume: continue the study stored under the same name (same settings) in ``storage``.
        judge_members: judging members a scenario (0: no judging).
        generation: trials asked and run at once.
        chunk: members a unit of work.
        progress: called with the fraction done (0..1).

    Returns:
        The :class:`TuneResult`.

    Raises:
        InputError: bad input of any kind, found before anything runs.
    """
    from optuna.trial import TrialState

    start = time.perf_counter()
    overrides = dict(overrides or {})
    _check_args(sampler, objective, trials, members, judge_members, generation, seed)
    study_mod.check_stat(objective_stat)
    targets = [Target(r) for r in scenarios] + [Target(f, family=True) for f in families]
    if not targets:
        raise InputError("tune: expected at least one SCENARIO or --family")
    dims = parse_space(space, controller)
    loaded_targets = [t.load(overrides) for t in targets]
    base = [nominal(x) for x in loaded_targets]
    names = [s.name for s in base]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise InputError(
                f"{targets[i].ref}: name {name!r} is also the name of another SCENARIO"
            )
    check_space(dims, [t.base_ref() for t in targets], overrides)
    if resume and storage is None:
        raise InputError("--resume: needs --storage (or an output beside which the study lives)")
    engine = engine or LocalEngine()
    settings = {
        "controller": controller,
        "scenarios": list(scenarios),
        **({"families": list(families)} if families else {}),
        "space": {d.key: d.spec for d in dims},
        "members": members,
        "sampler": sampler,
        "seed": seed,
        "objective": objective,
        "objective_stat": objective_stat,
        "overrides": {k: repr(v) for k, v in overrides.items()},
        "generation": generation,
    }
    st = study_mod.open_study(storage, f"{controller}@{'+'.join(names)}", resume, settings)
    distributions = {d.key: d.distribution() for d in dims}
    start_point = loaded_point(base, dims)
    trial_runs = len(base) * members
    left = max(0, trials - len(study_mod.told(st)))
    total = trial_runs * (left + ("baseline" not in st.user_attrs)) + 2 * judge_members * len(base)
    finished = 0

    def tick(n: int) -> None:
        nonlocal finished
        finished += n
        if progress is not None:
            progress(finished / max(total, 1))

    if "baseline" not in st.user_attrs:
        group = [m for x in loaded_targets for m in tuning_set(x, members)]
        runs = _run(group, controller, engine, chunk, tick)
        baseline = {}
        for j, name in enumerate(names):
            part = runs[j * members : (j + 1) * members]
            mean, bad = study_mod.means(part, objective)
            value, _ = study_mod.summarize(part, objective, objective_stat)
            baseline[name] = {"mean": mean, "value": value, "infeasible_members": bad}
        st.set_user_attr("baseline", baseline)
    baseline = st.user_attrs["baseline"]
    for name in names:
        if not (np.isfinite(baseline[name]["value"]) and baseline[name]["value"] > 0):
            raise InputError(
                f"{name}: {objective_stat} of {objective} of {controller} as loaded is "
                f"{baseline[name]['value']!r} on the tuning members; the objective is normalised "
                "by it, so expected a number > 0"
            )

    def evaluate(batch: list[Any]) -> None:
        """Run a generation's trials as one job, then tell them in trial order."""
        loaded: dict[int, list[list[Scenario]]] = {}
        refused: dict[int, str] = {}
        for i, trial in enumerate(batch):
            try:
                with_trial = {**overrides, **trial.params}
                loaded[i] = [tuning_set(t.load(with_trial), members) for t in targets]
            except InputError as exc:
                refused[i] = str(exc)
        jobs: list[Scenario] = []
        for j in range(len(base)):  # one scenario's members of every trial side by side
            for i in loaded:
                jobs.extend(loaded[i][j])
        tick(len(refused) * trial_runs)
        runs = iter(_run(jobs, controller, engine, chunk, tick))
        per: dict[tuple[int, int], list[dict[str, Any]]] = {}
        for j in range(len(base)):
            for i in loaded:
                per[(i, j)] = [next(runs) for _ in range(members)]
        for i, trial in enumerate(batch):
            if i in refused:
                study_mod.tell(st, trial, sampler, None, 0, refused[i])
                continue
            ratios, bad = {}, 0
            for j, name in enumerate(names):
                value, b = study_mod.summarize(per[(i, j)], objective, objective_stat)
                ratios[name], bad = value / baseline[name]["value"], bad + b
            study_mod.tell(st, trial, sampler, ratios, bad)

    while True:
        waiting = study_mod.pending(st)
        if waiting:
            evaluate(waiting)
            continue
        done = study_mod.told(st)
        if len(done) >= trials:
            break
        g = max((t.user_attrs["generation"] for t in done), default=-1) + 1
        size = min(generation, trials - len(done))
        st.sampler = study_mod.sampler(sampler, seed, g, generation)
        if g == 0 and start_point and not st.get_trials(states=(TrialState.WAITING,)):
            st.enqueue_trial(start_point)  # trial 0: the parameters as loaded (objective 1.0)
        batch = []
        for i in range(size):
            trial = st.ask(distributions)
            trial.set_user_attr("generation", g)
            trial.set_user_attr("generation_size", size)
            trial.set_user_attr("index", len(done) + i)
            batch.append(trial)
        evaluate(batch)
    return _finish(
        st,
        targets,
        loaded_targets,
        base,
        dims,
        controller,
        overrides,
        settings,
        engine,
        chunk,
        judge_members,
        tick,
        start,
    )


def _check_args(
    sampler: str,
    objective: str,
    trials: int,
    members: int,
    judge_members: int,
    generation: int,
    seed: int,
) -> None:
    if sampler not in SAMPLERS:
        raise InputError(f"--sampler {sampler!r}: expected one of: {', '.join(SAMPLERS)}")
    if objective not in SUMMARY_METRICS:
        raise InputError(
            f"--objective {objective!r}: expected one of: {', '.join(SUMMARY_METRICS)}"
        )
    for flag, value, least in (
        ("--trials", trials, 1),
        ("--members", members, 1),
        ("--judge-members", judge_members, 0),
        ("--generation", generation, 1),
        ("--seed", seed, 0),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise InputError(f"{flag}: expected an integer >= {least}, got {value!r}")
    for flag, value in (("--members", members), ("--judge-members", judge_members)):
        if value > MAX_MEMBERS:
            raise InputError(f"{flag}: expected at most {MAX_MEMBERS}, got {value}")


def _finish(
    study: Any,
    targets: Sequence[Target],
    loaded: Sequence[Any],
    base: Sequence[Scenario],
    dims: Sequence[Dimension],
    controller: str,
    overrides: Mapping[str, Any],
    settings: Mapping[str, Any],
    engine: Engine,
    chunk: int,
    judge_members: int,
    tick: Callable[[int], None],
    start: float,
) -> TuneResult:
    """The study JSON, the best trial, and the judging of the best against the loaded."""
    from optuna.trial import TrialState

    objective = settings["objective"]
    told = sorted(study_mod.told(study), key=lambda t: t.user_attrs["index"])
    rows = []
    for t in told:
        attrs = t.user_attrs
        complete = t.state == TrialState.COMPLETE
        row = {
            "number": attrs["index"],
            "params": {d.key: t.params[d.key] for d in dims if d.key in t.params},
            "objective": t.value if complete else attrs.get("objective"),
            "feasible": complete and attrs.get("infeasible_members", 0) == 0,
            "infeasible_members": attrs.get("infeasible_members"),
            "ratios": attrs.get("ratios"),
        }
        if "refused" in attrs:
            row["refused"] = attrs["refused"]
        rows.append(row)
    feasible = [r for r in rows if r["feasible"]]
    best = min(feasible, key=lambda r: (r["objective"], r["number"])) if feasible else None
    held_out, line = None, "held out: no feasible trial, nothing to judge"
    if best is not None and judge_members:
        names = [s.name for s in base]
        # The loaded parameters as the best trial: the tuned runs would be the default runs.
        same = best["params"] == loaded_point(base, dims)
        tuned = [] if same else [t.load({**overrides, **best["params"]}) for t in targets]
        groups = [judging_set(x, judge_members) for x in [*tuned, *loaded]]
        runs = _run([m for g in groups for m in g], controller, engine, chunk, tick)
        n, k = judge_members, len(tuned)
        metrics = {}
        for j, name in enumerate(names):
            default = runs[(k + j) * n : (k + j + 1) * n]
            metrics[name] = {"tuned": default if same else runs[j * n : (j + 1) * n]}
            metrics[name]["default"] = default
        held_out = compare_results(metrics)
        line = held_out_line(held_out, objective)
        if same:
            line = (
                "held out: no trial beat the parameters as loaded on the tuning members; the "
                f"best is trial {best['number']}, those parameters (tuned = default)"
            )
    elif best is not None:
        line = "held out: not judged (--judge-members 0)"
    data = {
        "controller": controller,
        "scenarios": [t.ref for t in targets if not t.family],
        **({"families": [t.ref for t in targets if t.family]} if settings.get("families") else {}),
        "objective": objective,
        "objective_stat": settings["objective_stat"],
        "space": {d.key: d.spec for d in dims},
        "sampler": settings["sampler"],
        "seed": settings["seed"],
        "members": settings["members"],
        "judge_members": judge_members,
        "generation": settings["generation"],
        "tuning_members": [TUNING_OFFSET, TUNING_OFFSET + settings["members"] - 1],
        "baseline": study.user_attrs["baseline"],
        "trials": rows,
        "best": None if best is None else {k: best[k] for k in ("number", "params", "objective")},
        "held_out_line": line,
        "held_out": held_out,
        "wall_s": time.perf_counter() - start,
    }
    return TuneResult(data, study, dict(best["params"]) if best else {}, line)
