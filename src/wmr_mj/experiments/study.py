"""The Optuna side of tuning: the stored study, seeded samplers, and telling a trial.

A study is opened in an Optuna storage under a name made of the controller and the
scenarios, with the command's settings as a study attribute, so ``--resume`` refuses a study
made by another command. Each generation gets a fresh sampler seeded from ``(seed,
generation)`` (:func:`sampler`): a resumed study asks what the uninterrupted one would have.

How a trial is told (:func:`tell`): feasible trials with their objective; infeasible ones
(a diverged or non-finite member) with TPE as a completed trial whose constraint
``infeasible_members`` is violated (``Trial.set_constraint``: TPE ranks it behind every
feasible one), with CMA-ES and random search (no constraints) as FAILED; a combination the
scenario checks refuse as FAILED with the reason in ``refused``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import InputError


def sampler(kind: str, seed: int, generation: int, size: int) -> Any:
    """The sampler of one generation, seeded from ``(seed, generation)``.

    Args:
        kind: one of :data:`~wmr_mj.experiments.tune_defaults.SAMPLERS`.
        seed: the study's seed.
        generation: the generation's index.
        size: trials a generation (TPE's random start-up trials; CMA-ES's population).
    """
    import optuna

    s = int(np.random.SeedSequence([seed, generation]).generate_state(1)[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if kind == "tpe":
            return optuna.samplers.TPESampler(seed=s, n_startup_trials=size, multivariate=True)
        if kind == "cmaes":
            return optuna.samplers.CmaEsSampler(
                seed=s,
                popsize=size,
                n_startup_trials=0,
                independent_sampler=optuna.samplers.RandomSampler(seed=s),
                warn_independent_sampling=False,
            )
    return optuna.samplers.RandomSampler(seed=s)


def open_study(storage: str | None, name: str, resume: bool, settings: dict[str, Any]) -> Any:
    """Create the study, or with ``resume`` load it (same settings) if it exists.

    Raises:
        InputError: the storage cannot be opened, holds the study already (without
            ``resume``), or holds it with other settings.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        existing = optuna.get_all_study_names(storage) if storage else []
    except Exception as exc:  # an unreachable or malformed storage URL
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"--storage {storage}: cannot open ({first})") from None
    if name in existing and not resume:
        raise InputError(
            f"--storage {storage}: holds study {name!r} already; expected --resume to continue "
            "it, or another --storage"
        )
    study = optuna.create_study(
        storage=storage, study_name=name, direction="minimize", load_if_exists=True
    )
    stored = study.user_attrs.get("settings")
    if stored is None:
        study.set_user_attr("settings", settings)
    elif stored != settings:
        diff = sorted(k for k in settings if stored.get(k) != settings[k])
        raise InputError(
            f"--resume: the study {name!r} in {storage} was made with other settings "
            f"({', '.join(diff)} differ); expected the same command"
        )
    return study


def told(study: Any) -> list[Any]:
    """The finished trials that count, in trial order (not those of a discarded ask)."""
    trials = study.get_trials(deepcopy=False)
    return [t for t in trials if t.state.is_finished() and not t.user_attrs.get("discarded")]


def pending(study: Any) -> list[Any]:
    """The RUNNING trials of an interrupted generation, as live trials; [] if none.

    A generation cut short while it was being asked is discarded (told FAILED, marked
    ``discarded``) and [] returned, so it is asked again from its seed.
    """
    import optuna

    running = [t for t in study.get_trials(deepcopy=False) if t.state.name == "RUNNING"]
    if not running:
        return []
    attrs = running[0].user_attrs
    complete = all("index" in t.user_attrs for t in running)
    if complete:
        g = attrs["generation"]
        asked = [
            t
            for t in study.get_trials(deepcopy=False)
            if t.user_attrs.get("generation") == g and not t.user_attrs.get("discarded")
        ]
        complete = len(asked) == attrs["generation_size"]
    live = [optuna.trial.Trial(study, t._trial_id) for t in running]
    if complete:
        return live
    for trial in live:
        trial.set_user_attr("discarded", True)
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
    return []


def means(metrics: Sequence[Mapping[str, Any]], objective: str) -> tuple[float, int]:
    """Mean of ``objective`` over finite members, and the number of infeasible members."""
    values = np.array([np.nan if m[objective] is None else float(m[objective]) for m in metrics])
    bad = sum(
        bool(m["diverged"]) or not np.isfinite(v) for m, v in zip(metrics, values, strict=True)
    )
    finite = values[np.isfinite(values)]
    return (float(np.mean(finite)) if finite.size else float("nan")), int(bad)


STATS = ("mean", "cvar:ALPHA", "max")
"""How ``--objective-stat`` summarises the members' values (ALPHA in (0, 1])."""


def check_stat(stat: str) -> str:
    """``stat`` if it is ``mean``, ``max`` or ``cvar:ALPHA`` with ``0 < ALPHA <= 1``.

    Raises:
        InputError: anything else, naming ``--objective-stat``.
    """
    if stat in ("mean", "max"):
        return stat
    head, _, alpha = stat.partition(":")
    try:
        ok = head == "cvar" and 0.0 < float(alpha) <= 1.0
    except ValueError:
        ok = False
    if not ok:
        raise InputError(
            f"--objective-stat {stat!r}: expected mean, max or cvar:ALPHA with 0 < ALPHA <= 1 "
            "(cvar:0.2: the mean of the worst 20 % of the members)"
        )
    return stat


def summarize(metrics: Sequence[Mapping[str, Any]], objective: str, stat: str) -> tuple[float, int]:
    """``stat`` of ``objective`` over the finite members, and the number of infeasible members.

    ``mean`` is :func:`means`; ``max`` the largest value; ``cvar:ALPHA`` the mean of the
    ``ceil(ALPHA n)`` largest of the ``n`` finite values (the worst share ALPHA, since lower
    is better; at least one value).
    """
    mean, bad = means(metrics, objective)
    if stat == "mean":
        return mean, bad
    values = np.array([np.nan if m[objective] is None else float(m[objective]) for m in metrics])
    finite = np.sort(values[np.isfinite(values)])[::-1]
    if not finite.size:
        return float("nan"), bad
    if stat == "max":
        return float(finite[0]), bad
    # - 1e-9: 0.2 x 10 is 2.0000000000000004 in floats, and the worst 2 of 10 are meant
    tail = max(1, math.ceil(float(stat.partition(":")[2]) * finite.size - 1e-9))
    return float(np.mean(finite[:tail])), bad


def tell(
    study: Any,
    trial: Any,
    kind: str,
    ratios: Mapping[str, float] | None,
    bad: int,
    refused: str | None = None,
) -> None:
    """Tell one evaluated trial (see the module docstring).

    Args:
        study: the study.
        trial: the live trial.
        kind: the sampler's kind.
        ratios: per scenario, the trial's mean over the baseline's (None when refused).
        bad: infeasible members over every scenario.
        refused: why the scenario checks refused the trial's values, or None.
    """
    from optuna.trial import TrialState

    if refused is not None or ratios is None:
        trial.set_user_attr("refused", refused or "refused")
        study.tell(trial, state=TrialState.FAIL)
        return
    value = float(np.mean(list(ratios.values())))
    trial.set_user_attr("ratios", dict(ratios))
    trial.set_user_attr("infeasible_members", bad)
    if kind == "tpe":
        with warnings.catch_warnings():  # set before an interruption: the same value again
            warnings.filterwarnings("ignore", message=".*constraint.*already set")
            trial.set_constraint("infeasible_members", float(bad))  # <= 0: feasible
    if not np.isfinite(value):
        study.tell(trial, state=TrialState.FAIL)
    elif bad and kind != "tpe":
        trial.set_user_attr("objective", value)
        study.tell(trial, state=TrialState.FAIL)
    else:
        study.tell(trial, value)
