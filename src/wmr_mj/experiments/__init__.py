"""Experiments: ensembles of perturbed scenarios, engines that run them, their statistics.

Library code only (no argparse): ``ensemble`` expands a scenario into its members,
``engine`` maps work over processes, ``chunk`` is a unit of that work, ``comparison``
runs every member with every controller, ``statistics`` summarises members and pairs of
controllers, ``results`` builds the compare JSON, ``suites`` loads and checks the gates,
``report`` writes the tables. The ``[ensemble]`` table itself is configuration
(:mod:`wmr_mj.config.ensemble`).
"""
