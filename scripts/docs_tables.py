"""Tables of the documentation site generated from the code, so that they cannot drift.

Used by the MkDocs hook ``scripts/docs_hooks.py``; each function returns markdown.

- :func:`scenario_keys`: every scenario key with its type, default, unit and check. Types and
  defaults come from the frozen dataclasses the loader fills, units and meanings from their
  Google docstrings (``Attributes:``), and the checks from the loader itself: each key is
  given a few bad values through ``overrides`` and the ``expected ...`` of every message that
  names that key is listed, with the relations of :data:`wmr_mj.config.checks.CHECKS`.
- :func:`bundled_scenarios`, :func:`controller_table`: ``wmr-mj list`` as tables.
- :func:`cli_help`: the ``--help`` of every ``wmr-mj`` subcommand.
"""

from __future__ import annotations

import contextlib
import dataclasses
import inspect
import io
import math
import os
import re
import types
import typing
import warnings
from collections.abc import Iterator
from typing import Any

FILE = "scenario.toml"
_MESSAGE = re.compile(rf"^{re.escape(FILE)}: (?P<key>[^:]+): expected (?P<what>.*), got .*$", re.S)
_TYPE_ONLY = re.compile(
    r"^(a number|an integer|true or false|a string|a list|a table|a list of \d+ items|"
    r"a finite number|a number of magnitude <= .*)$"
)
_UNIT_WORDS = {"1", "m", "s", "kg", "N", "rad", "Hz", "deg", "counts", "W", "J"}


def _hint_name(hint: Any) -> str:
    """The TOML type a field takes, in words."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return " or ".join(_hint_name(a) for a in options) + " (optional)"
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_hint_name(args[0])}"
        return "[" + ", ".join(_hint_name(a) for a in args) + "]"
    if dataclasses.is_dataclass(hint):
        return "table"
    return {float: "number", int: "integer", bool: "bool", str: "string"}.get(hint, "any")


def _toml(value: Any) -> str:
    """A default as TOML would spell it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value is None:
        return "(none)"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if dataclasses.is_dataclass(value):
        return "{...}"
    return repr(value)


def attribute_docs(cls: type) -> dict[str, str]:
    """Field name -> its text in the ``Attributes:`` section of ``cls``'s docstring (and bases)."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        doc = inspect.cleandoc(klass.__dict__.get("__doc__") or "")
        if "Attributes:" not in doc:
            continue
        body = doc.split("Attributes:", 1)[1]
        names: list[str] = []
        for line in body.splitlines():
            if line and not line.startswith(" "):
                break  # the next section
            m = re.match(r"^    ([A-Za-z_][\w, ]*?):\s(.*)$", line)
            if m:
                names = [n.strip() for n in m.group(1).split(",")]
                for n in names:
                    out[n] = m.group(2).strip()
            elif line.strip() and names:
                for n in names:
                    out[n] += " " + line.strip()
    return out


def split_unit(text: str) -> tuple[str, str]:
    """``(meaning, unit)`` of an attribute's text: the unit ends the first clause.

    ``"wheel radius, m."`` gives ``("wheel radius.", "m")``; ``"yaw rate, rad/s (radius v /
    omega)."`` gives ``("yaw rate (radius v / omega).", "rad/s")``; text without one, ``""``.
    """
    text = text.strip()
    depth, end = 0, len(text)
    for k, ch in enumerate(text):
        depth += {"(": 1, "[": 1, ")": -1, "]": -1}.get(ch, 0)
        nxt = text[k + 1 : k + 2]
        if depth == 0 and ch in ".;:" and nxt in ("", " "):
            end = k
            break
    first, rest = text[:end], text[end:]
    head, comma, tail = first.rpartition(", ")
    m = re.match(r"^([^()]*?)(\s*\(.*\))?$", tail)
    unit, paren = (m.group(1), m.group(2) or "") if m else ("", "")
    words = unit.split()
    if comma and words and all(_unit_word(w) for w in words):
        return (head + paren + rest).strip(), unit.strip()
    return text, ""


def _unit_word(word: str) -> bool:
    if word in ("-", "dimensionless", "and", "per"):
        return True
    parts = [p for p in re.split(r"[/*()]", word) if p]
    return bool(parts) and all(re.sub(r"\^-?\d+$", "", p) in _UNIT_WORDS for p in parts)


_ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc):`~?([^`<]*?)(?:\s*<[^>]*>)?`")


def markdown(text: str) -> str:
    """A docstring's reStructuredText roles and literals as markdown, safe in a table cell."""
    text = _ROLE.sub(lambda m: f"`{m.group(1).split('.')[-1]}`", text)
    text = re.sub(r"\bdocs/([\w-]+)\.md\b", r"[\1](\1.md)", text)
    return text.replace("``", "`").replace("|", "\\|").replace("\n", " ")


def _probes(hint: Any) -> list[Any]:
    """Values likely to break a range check of a field of type ``hint``."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return [None, *[p for a in options for p in _probes(a)]]
    if hint is float:
        return [-1.0, 0.0, 1e-9, 0.0015, 0.5, 2.0, 1e11]  # 0.0015: not whole physics steps
    if hint is int:
        return [-1, 0, 2**31]  # 2**31: past the C int MuJoCo keeps its counts in
    if hint is str:
        return ["?"]
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            inner = _probes(args[0])
            return [[], [inner[0]]] if inner else [[]]
        if all(a is float for a in args):
            n = len(args)
            return [[2.0] + [1.0] * (n - 1), [-1.0] * n, [0.0] * n, [1e-9] * n]
    return []


def _expected(overrides: dict[str, Any], key: str) -> Iterator[str]:
    """``expected`` of the loader's message when ``overrides`` names ``key`` (none if it loads)."""
    from wmr_mj.errors import InputError
    from wmr_mj.scenario import from_dict

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a probe may set keys its settings ignore
            from_dict({}, FILE, overrides)
    except (TypeError, ValueError, ArithmeticError):
        return  # not a check: the loader itself fails (a bug to report, not a table row)
    except InputError as exc:
        m = _MESSAGE.match(str(exc))
        if m and (m["key"] == key or m["key"].startswith(key + "[")):
            what = m["what"]
            if not _TYPE_ONLY.match(what):
                yield what


def _relations() -> dict[str, list[str]]:
    """Dotted key (``*``: every controller) -> the loader's cross-field checks, at the defaults."""
    try:
        from wmr_mj.config import checks
        from wmr_mj.scenario import from_dict
    except ImportError:
        return {}
    table = getattr(checks, "CHECKS", ())
    base = from_dict({}, FILE)
    out: dict[str, list[str]] = {}
    for check in table:
        if not isinstance(check, checks.Check):
            continue  # a Rule raises its own message: the probes of each key find it
        text = check.expected
        if callable(text):
            try:
                _, value, owner = next(checks.lookup(base, check.key))
                text = text(checks.Ctx(value, owner, base))
            except (StopIteration, ArithmeticError, AttributeError, TypeError):
                continue
        out.setdefault(check.key, []).append(str(text))
    return out


def _shape(what: str) -> str:
    """A check's text with its numbers blanked: the same check at another value."""
    return re.sub(r"[-+]?\d[\d.e+-]*", "#", what)


def _table_rows(
    cls: type,
    where: str,
    default: Any,
    relations: dict[str, list[str]],
    bases: list[dict[str, Any]],
    skip: frozenset[str] = frozenset(),
) -> list[str]:
    """The rows of table ``where`` (dotted) filled by dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    docs = attribute_docs(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init or f.name in skip:
            continue
        key = f"{where}.{f.name}" if where else f.name
        hint = hints[f.name]
        star = re.sub(r"^controller\.[^.]+\.", "controller.*.", key)
        found = list(dict.fromkeys(relations.get(key, []) + relations.get(star, [])))
        shapes = {_shape(w) for w in found}
        for base, probe in [(b, p) for b in bases for p in _probes(hint)]:
            overrides = dict(base)
            if "[0]." in key:  # a list of tables: a valid item with this field changed
                head, field = key.split("[0].")
                item = dict(overrides.pop(head)[0])
                item[field] = probe
                overrides[head] = [item]
            else:
                overrides[key] = probe
            for what in _expected(overrides, key):
                if _shape(what) not in shapes:  # the same check, seen at another value
                    shapes.add(_shape(what))
                    found.append(what)
        meaning, unit = split_unit(docs.get(f.name, ""))
        value = getattr(default, f.name) if default is not None else f.default
        cells = [
            f"`{key}`",
            _hint_name(hint),
            f"`{_toml(value)}`" if value is not dataclasses.MISSING else "",
            unit,
            markdown("; ".join(found)) or "-",
            markdown(meaning),
        ]
        rows.append("| " + " | ".join(cells) + " |")
    return rows


def _section(
    title: str,
    cls: type,
    where: str,
    default: Any,
    relations: dict[str, list[str]],
    bases: list[dict[str, Any]] | None = None,
    skip: frozenset[str] = frozenset(),
) -> str:
    head = "| key | type | default | unit | check | meaning |\n|---|---|---|---|---|---|"
    rows = _table_rows(cls, where, default, relations, bases or [{}], skip)
    return f"### {title}\n\n{head}\n" + "\n".join(rows) + "\n"


_TOP_LEVEL = {"name", "description", "duration", "seed", "eval_window", "divergence_error",
              "settling_threshold"}  # fmt: skip
_NOT_TOML = {"source", "true_robot", "member"}


def scenario_keys() -> str:
    """Every key of a scenario file, table by table (``--set`` takes the same dotted keys)."""
    from wmr_mj import controllers
    from wmr_mj.config.ensemble import EnsembleParams
    from wmr_mj.plants.ideal import IdealPlantParams
    from wmr_mj.plants.mujoco import MujocoParams
    from wmr_mj.plants.terrain import Patch, Terrain
    from wmr_mj.reference import ReferenceParams
    from wmr_mj.scenario import PlantConfig, Scenario, from_dict
    from wmr_mj.sensors import SensorParams
    from wmr_mj.types import Pose, RobotParams

    s = from_dict({}, FILE)
    tables = {"plant", "robot", "terrain", "reference", "initial", "controller", "sensors",
              "ensemble"}  # fmt: skip
    covered = _TOP_LEVEL | tables | _NOT_TOML
    missing = [f.name for f in dataclasses.fields(Scenario) if f.name not in covered]
    if missing:
        raise RuntimeError(f"scripts/docs_tables.py: Scenario fields not documented: {missing}")
    rel = _relations()
    top = dataclasses.make_dataclass(
        "Top",
        [(f.name, f.type, f) for f in dataclasses.fields(Scenario) if f.name in _TOP_LEVEL],
    )
    top.__doc__ = Scenario.__doc__
    top.__annotations__ = {k: typing.get_type_hints(Scenario)[k] for k in _TOP_LEVEL}
    ideal = from_dict({"plant": {"kind": "ideal"}}, FILE)
    circle = {"shape": "circle", "center": [0.0, 0.0], "radius": 1.0}
    rect = {"shape": "rect", "x": [0.0, 1.0], "y": [0.0, 1.0]}
    strip = {"shape": "strip", "y": [0.0, 1.0]}
    parts = [
        _section("Top level", top, "", s, rel),
        _section(
            "`[plant]`", PlantConfig, "plant", s.plant, rel, skip=frozenset({"mujoco", "ideal"})
        ),
        _section("`[plant.mujoco]`", MujocoParams, "plant.mujoco", s.plant.mujoco, rel),
        _section(
            '`[plant.ideal]` (with `plant.kind = "ideal"`)',
            IdealPlantParams,
            "plant.ideal",
            ideal.plant.ideal,
            rel,
            [{"plant.kind": "ideal"}],
        ),
        _section("`[robot]`", RobotParams, "robot", s.robot, rel),
        _section("`[terrain]`", Terrain, "terrain", s.terrain, rel),
        _section(
            "`[[terrain.patches]]`",
            Patch,
            "terrain.patches[0]",
            None,
            rel,
            [{"terrain.patches": [item]} for item in (rect, circle, strip)],
        ),
        _section("`[reference]`", ReferenceParams, "reference", s.reference, rel),
        _section("`[initial]`", Pose, "initial", s.initial, rel),
        "### `[controller]`\n\n| key | type | default | unit | check | meaning |\n"
        "|---|---|---|---|---|---|\n"
        f'| `controller.kind` | string | `"{s.controller.kind}"` | | one of: '
        f"{', '.join(controllers())} | the controller `wmr-mj run` uses |\n",
    ]
    for name, spec in controllers().items():
        parts.append(
            _section(f"`[controller.{name}]`", spec.params_cls, f"controller.{name}",
                     s.controller.params[name], rel)
        )  # fmt: skip
    parts += [
        _section("`[sensors]`", SensorParams, "sensors", s.sensors, rel),
        _section("`[ensemble]`", EnsembleParams, "ensemble", s.ensemble, rel),
    ]
    return "\n".join(parts)


def bundled_scenarios() -> str:
    """The bundled scenarios and what each shows."""
    from wmr_mj.scenario import describe_all

    rows = [f"| `{n}` | {d} |" for n, d in describe_all()]
    return "| scenario | what it shows |\n|---|---|\n" + "\n".join(rows) + "\n"


def controller_table() -> str:
    """The registered controllers and what each is."""
    from wmr_mj import controllers

    rows = [f"| `{n}` | {spec.description} |" for n, spec in controllers().items()]
    return "| controller | what it is |\n|---|---|\n" + "\n".join(rows) + "\n"


def cli_help() -> str:
    """``wmr-mj --help`` and every subcommand's, as the parser prints them."""
    import argparse

    from wmr_mj.cli.main import make_parser

    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width
    parser = make_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    parts = [f"```text\n{_help(parser)}```\n"]
    for name, child in sub.choices.items():
        parts.append(f"### `wmr-mj {name}`\n\n```text\n{_help(child)}```\n")
    return "\n".join(parts)


def _help(parser: Any) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        parser.print_help()
    return buf.getvalue()


def gate(e: Any) -> str:
    """An expectation of a suite as a condition in words."""
    metric = f"`{e.metric}`"
    if e.rate_max is not None:
        return f"share of members diverged <= {e.rate_max:g}"
    if e.max is not None:
        return f"{e.stat} of {metric} <= {e.max:g}"
    if e.win_rate_min is not None:
        return f"beats `{e.baseline}` on {metric} on >= {e.win_rate_min:g} of the members"
    bound = f"{e.diff_max:g}"
    if e.diff_rel:
        share = f"{abs(e.diff_rel):g} x mean(`{e.baseline}`)"
        sign = "" if e.diff_rel > 0 else "-"
        bound = f"{sign}{share}" if not e.diff_max else f"{bound} {sign or '+'} {share}"
    return (
        f"upper end of the 95 % interval of mean(`{e.controller}` - `{e.baseline}`) of "
        f"{metric} <= {bound}"
    )


def suite_names() -> list[str]:
    """The suites of the bundled suites file, in its order."""
    import tomllib

    from wmr_mj.experiments.suites import suites_file

    return list(tomllib.loads(suites_file().read_text(encoding="utf-8")))


def suite_gates() -> str:
    """Every bundled suite's scenarios, controllers and expectations with their reasons."""
    from wmr_mj.experiments.suites import load_suite

    parts = []
    for name in suite_names():
        suite = load_suite(name)
        rows = [
            f"| `{e.scenario}` | `{e.controller}` | {markdown(gate(e))} | {markdown(e.why)} |"
            for e in suite.expectations
        ]
        parts.append(
            f"### Suite `{name}`\n\n{suite.description}\n\n"
            f"Scenarios: {', '.join(f'`{s}`' for s in suite.scenarios)}; controllers: "
            f"{', '.join(f'`{c}`' for c in suite.controllers)}; {suite.members} members.\n\n"
            "| scenario | controller | gate | why |\n|---|---|---|---|\n" + "\n".join(rows) + "\n"
        )
    return "\n".join(parts)
