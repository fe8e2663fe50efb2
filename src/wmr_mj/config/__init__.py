"""Scenario configuration: TOML schema, key paths, the checks run at load, the scale guards.

:mod:`.tomlfile` reads a TOML file, :mod:`.schema` maps TOML onto dataclasses, :mod:`.keys`
names a value by key path, :mod:`.ignored` warns of keys the settings leave unused,
:mod:`.checks` is the one table of checks, :mod:`.scale` the cost estimates, :mod:`.ensemble`
the ``[ensemble]`` table; the scenario itself is :mod:`wmr_mj.scenario`.
"""
