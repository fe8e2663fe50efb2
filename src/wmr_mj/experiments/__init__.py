"""Experiments: ensembles of perturbed scenarios, engines that run them, their statistics.

Library code only (no argparse): ``ensemble`` expands a scenario into its members,
``engine`` maps work over processes, ``statistics`` summarises members and pairs of
controllers, ``results`` builds the compare JSON, ``suites`` loads and checks the gates,
``report`` writes the tables. This package's ``__init__`` imports nothing, so that
``wmr_mj.scenario`` can import :class:`~wmr_mj.experiments.ensemble.EnsembleParams`
without a cycle.
"""
