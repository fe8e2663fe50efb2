"""Key paths: one syntax for --set, --params, --grid, --space, ensembles and with_overrides."""

from __future__ import annotations

import copy
import dataclasses
import tomllib
import warnings
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wmr_mj
from wmr_mj.cli.overrides import params_overlay, set_overrides
from wmr_mj.config.keys import KeyPath, apply_overrides, flatten, merge, parse_set, toml_key
from wmr_mj.errors import InputError, WmrWarning
from wmr_mj.experiments import grid, tune_report
from wmr_mj.experiments.space import check_space, loaded_point, parse_space
from wmr_mj.scenario import bundled_names, from_dict, load_scenario

PROPERTY = settings(max_examples=60, derandomize=True, database=None, deadline=None)

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,6}", fullmatch=True)
indices = st.integers(0, 12)
paths = st.builds(
    lambda head, rest: KeyPath((head, *rest)), names, st.lists(names | indices, max_size=6)
)
leaves = st.integers() | st.booleans() | st.text(max_size=4) | st.floats(allow_nan=False)


# ------------------------------------------------------------------------------ properties


@PROPERTY
@given(paths)
def test_parse_and_format_round_trip(path):
    text = str(path)
    assert KeyPath.parse(text) == path
    assert str(KeyPath.parse(text)) == text
    assert path.indexed == ("[" in text)


@st.composite
def tree_around(draw: Any, path: KeyPath) -> dict[str, Any]:
    """A tree holding ``path`` (tables and lists long enough), with siblings at every level."""

    def node(depth: int) -> Any:
        if depth == len(path.parts):
            return draw(leaves)
        part = path.parts[depth]
        if isinstance(part, int):
            out = [draw(leaves) for _ in range(part + 1 + draw(st.integers(0, 2)))]
        else:
            out = draw(st.dictionaries(names.filter(lambda n: n != part), leaves, max_size=2))
        out[part] = node(depth + 1)
        return out

    return node(0)


@PROPERTY
@given(st.data(), paths, leaves)
def test_set_then_get_changes_that_value_alone(data, path, value):
    tree = data.draw(tree_around(path))
    before = copy.deepcopy(tree)
    old = path.get(tree)
    path.set(tree, value)
    assert path.get(tree) == value
    path.set(tree, old)
    assert tree == before


@PROPERTY
@given(st.lists(names, min_size=1, max_size=5), leaves)
def test_setting_a_dotted_key_makes_the_tables_it_needs(parts, value):
    tree: dict[str, Any] = {}
    KeyPath(tuple(parts)).set(tree, value)
    assert KeyPath(tuple(parts)).get(tree) == value
    assert flatten(tree, "t") == {".".join(parts): value}


@settings(max_examples=25, derandomize=True, database=None, deadline=None)
@given(
    st.floats(0.0, 2.0),
    st.floats(0.5, 3.0),
    st.sampled_from(["wet_patch", "icy_patch", "split_mu"]),
)
def test_with_overrides_equals_loading_with_them(mu, x1, name):
    ov = {"terrain.patches[0].mu": mu, "terrain.patches[0].x[1]": x1, "initial.x": 0.01}

    def outcome(load: Any) -> Any:  # the scenario, or the one line refusing it
        try:
            return load()
        except InputError as exc:
            return str(exc)

    loaded = outcome(lambda: load_scenario(name, ov))
    assert outcome(lambda: load_scenario(name).with_overrides(ov)) == loaded
    assert isinstance(loaded, str) or loaded.terrain.patches[0].mu == mu


# ------------------------------------------------------------------------- one key path


def test_every_bundled_scenario_is_its_own_tables_overridden_with_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error", WmrWarning)
        for name in bundled_names():
            s = load_scenario(name)
            assert s.with_overrides({}) == s, name
    with pytest.warns(WmrWarning, match="ignored keys"):  # the tables hold every key
        assert from_dict(s.tables(), s.source) == s


def test_set_takes_list_items_and_changes_no_other():
    s = load_scenario("wet_patch", set_overrides(["terrain.patches[0].mu=0.1"]))
    nominal = load_scenario("wet_patch")
    assert s.terrain.patches == (dataclasses.replace(nominal.terrain.patches[0], mu=0.1),)
    assert dataclasses.replace(s, terrain=nominal.terrain) == nominal
    assert set_overrides(["eval_window[1]=3", "terrain.mu=0.5"]) == {
        "eval_window[1]": 3,
        "terrain.mu": 0.5,
    }


def test_getting_a_key_that_is_not_there_names_what_is():
    tables = load_scenario("wet_patch").tables()
    assert KeyPath.parse("terrain.patches[0].x[1]").get(tables) == 3.5
    with pytest.raises(
        InputError,
        match=r"^t: terrain.nope: terrain.nope is not set; expected one of: mu, patches",
    ):
        KeyPath.parse("terrain.nope").get(tables, "t")
    with pytest.raises(
        InputError, match=r"terrain.patches\[0\].x\[2\]: terrain.patches\[0\].x has 2"
    ):
        KeyPath.parse("terrain.patches[0].x[2]").get(tables)


def test_an_index_into_a_list_the_file_lacks_indexes_the_default():
    assert from_dict({}, "f", {"eval_window[1]": 4.0}).eval_window == (0.0, 4.0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            {"terrain.patches[1].mu": 0.1},
            r"terrain.patches has 1 element\(s\); expected an index below 1",
        ),
        ({"terrain[0]": 0.1}, r"terrain\[0\]: terrain is not a list \(a table\)"),
        ({"terrain.mu.x": 0.1}, "terrain.mu.x: terrain.mu is a value, not a table"),
        (
            {"terrain.patches.mu": 0.1},
            r"terrain.patches is a list, not a table; expected terrain.patches\[N\].mu",
        ),
        ({"robot.bogus[0]": 1}, "robot.bogus is not set and has no default list"),
        ({"terrain.patches[0].nope": 1}, r"terrain.patches\[0\].nope: unknown key"),
        (
            {"terrain.patches[-1].mu": 1},
            r"override 'terrain.patches\[-1\].mu': expected a dotted key",
        ),
        ({"terrain.patches[01].mu": 1}, "expected a dotted key like terrain.mu or terrain.patches"),
        ({3: 1}, "override 3: expected a dotted key"),
    ],
)
def test_a_bad_key_is_one_line_naming_file_key_and_expectation(overrides, message):
    for load in (
        lambda: load_scenario("wet_patch", overrides),
        lambda: load_scenario("wet_patch").with_overrides(overrides),
    ):
        with pytest.raises(InputError, match=message) as err:
            load()
        assert str(err.value).startswith("bundled:wet_patch: ") and "\n" not in str(err.value)


def test_later_overrides_apply_later():
    circle = {"shape": "circle", "mu": 0.2, "center": [2.0, 0.0], "radius": 1.0}
    ov = merge(
        {"terrain.patches[0].mu": 0.3, "terrain.patches": [circle]}, {"terrain.patches[0].mu": 0.4}
    )
    assert list(ov) == ["terrain.patches", "terrain.patches[0].mu"]
    tree: dict[str, Any] = {}
    apply_overrides(tree, ov, "f")
    assert tree == {"terrain": {"patches": [{**circle, "mu": 0.4}]}}


def test_with_overrides_is_checked_and_keeps_what_is_no_toml_key():
    s = load_scenario("wet_patch")
    m = wmr_mj.ensemble(s, 2)[1]
    longer = m.with_overrides({"duration": 12.0})
    assert (longer.duration, longer.member, longer.true_robot, longer.source) == (
        12.0,
        1,
        m.true_robot,
        m.source,
    )
    assert longer.terrain == m.terrain and longer.seed == m.seed
    with pytest.raises(
        InputError, match=r"^family draw 3: terrain.patches\[0\].mu: expected a number >= 0"
    ):
        s.with_overrides({"terrain.patches[0].mu": -1.0}, "family draw 3")
    with pytest.raises(InputError, match="member: unknown key"):
        s.with_overrides({"member": 2})
    with pytest.raises(TypeError, match="expected a mapping"):
        s.with_overrides([("terrain.mu", 0.3)])  # type: ignore[arg-type]


def test_with_overrides_warns_of_ignored_keys_it_sets_only():
    s = load_scenario("dry_circle")
    assert s.plant.mujoco.tire == "coulomb"
    with warnings.catch_warnings():
        warnings.simplefilter("error", WmrWarning)
        s.with_overrides({"terrain.mu": 0.5})  # the tables hold the tyre keys coulomb ignores
    with pytest.warns(WmrWarning, match="plant.mujoco.tire_slip_stiffness .unused with"):
        s.with_overrides({"plant.mujoco.tire_slip_stiffness": 10.0})


# ------------------------------------------------------------------- every way in


def test_parse_set_names_the_item():
    assert parse_set(" terrain.patches[2].x = [0, 1]") == ("terrain.patches[2].x", [0, 1])
    with pytest.raises(InputError, match=r"^--set 'terrain.patches\[\]': expected a dotted key"):
        parse_set("terrain.patches[]=1")


def test_grid_keys_are_key_paths():
    assert grid.parse_axis("eval_window[1]=2,3").key == "eval_window[1]"
    with pytest.raises(InputError, match="expected KEY=V1,V2"):
        grid.parse_axis("terrain.patches[a].mu=1")


def test_a_params_file_takes_quoted_key_paths(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(
        '"terrain.patches[0].mu" = 0.1\n[terrain]\n"patches[0]".label = "x"\nmu = 0.9\n'
    )
    ov = params_overlay(str(path))
    assert ov == {"terrain.patches[0].mu": 0.1, "terrain.patches[0].label": "x", "terrain.mu": 0.9}
    s = load_scenario("wet_patch", ov)
    assert (s.terrain.mu, s.terrain.patches[0].mu, s.terrain.patches[0].label) == (0.9, 0.1, "x")
    path.write_text('"terrain patches" = 1\n')
    with pytest.raises(
        InputError, match=r"^--params .*p.toml: 'terrain patches': expected a dotted key"
    ):
        params_overlay(str(path))


def test_a_tuned_list_item_is_a_space_dimension_and_an_overlay_key():
    (dim,) = parse_space(["terrain.patches[0].mu=0.05:0.3"], "paper")
    assert dim.key == "terrain.patches[0].mu"
    check_space([dim], ["wet_patch"], {})
    s = load_scenario("wet_patch")
    assert loaded_point([s], [dim]) == {dim.key: s.terrain.patches[0].mu}
    data = {
        "best": {
            "number": 0,
            "params": {dim.key: 0.2, "controller.paper.k1": 3.0},
            "objective": 0.9,
        },
        "trials": [{"feasible": True}],
        "held_out_line": "held out",
    }
    text = tune_report.overlay(data, "wmr-mj tune", "0")
    assert flatten(tomllib.loads(text), "o") == {dim.key: 0.2, "controller.paper.k1": 3.0}
    assert toml_key("terrain.mu") == "terrain.mu"
