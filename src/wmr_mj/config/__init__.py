"""Scenario configuration: TOML schema, the checks run at load, the scale guards.

:mod:`.tomlfile` reads a TOML file, :mod:`.schema` maps TOML onto dataclasses,
:mod:`.checks` is the one table of checks, :mod:`.scale` the cost estimates,
:mod:`.ensemble` the ``[ensemble]`` table; the scenario itself is :mod:`wmr_mj.scenario`.
"""
