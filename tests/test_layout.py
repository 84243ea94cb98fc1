"""Layout files: built-ins, the TOML round trip, loading through gym.make, and each rejection."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest

import abocd_gym  # noqa: F401
from abocd_gym.layout import Layout, LayoutError, builtin_layouts, dumps, load, loads, save

BASE = """
name = "mini"
colours = ["plain", "red", "green", "blue"]

[arena]
lo = [0.0, 0.0]
hi = [2.0, 2.0]

[tiles]
origin = [0.0, 0.0]
size = [1.0, 1.0]
legend = { "." = "plain", R = "red", G = "green", B = "blue" }
rows = ["RG", "B."]

[[region]]
name = "rock"
proposition = "obstacle"
lo = [1.5, 1.5]
hi = [2.0, 2.0]

[[region]]
name = "p"
proposition = "pickup"
lo = [0.0, 0.0]
hi = [0.5, 0.5]

[[region]]
name = "d"
proposition = "dropoff"
lo = [1.5, 0.0]
hi = [2.0, 0.5]

[start]
lo = [0.9, 0.9]
hi = [1.1, 1.1]
heading = [0.0, 0.1]
"""


def test_builtin_layouts_load_and_round_trip() -> None:
    names = builtin_layouts()
    assert {"tiles4x4", "point3x3", "point4x4"} <= set(names)
    for name in names:
        lay = load(name)
        assert isinstance(lay, Layout)
        again = loads(dumps(lay))
        assert again == lay


def test_round_trip_through_a_file_and_gym_make(tmp_path) -> None:
    lay = loads(BASE)
    assert lay.grid.rows == ("RG", "B.")
    # bottom row first: "B." is the bottom row, so the first coloured tile is blue at (0, 0)
    assert lay.coloured_tiles[0][1] == lay.colours.index("blue")
    assert len(lay.sensor_tiles) == 4 and lay.sensor_tiles[1][1] == 0  # the plain tile
    path = tmp_path / "mini.toml"
    save(lay, path)
    assert load(path) == lay
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("ABoCD-Tiles-v0", layout=str(path))
    p = env.unwrapped.control_problem
    assert p.predicates["pickup"][0].hi == (0.5, 0.5)
    assert env.observation_space.n == 4
    obs, info = env.reset(seed=0)
    assert 0.9 <= info["state"][0] <= 1.1 and 0.0 <= info["state"][2] <= 0.1


def test_edited_defaults_reach_the_environment(tmp_path) -> None:
    text = (
        BASE + '\n[robot]\nmodel = "point"\nspeed = 0.5\ntau = 0.5\n\n[task]\nspec = "G F pickup"\n'
    )
    path = tmp_path / "p.toml"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("ABoCD-Tiles-v0", layout=str(path)).unwrapped
    assert env.model == "point" and env.tau == 0.5 and env.formula == "G F pickup"
    assert env.control_problem.inputs[0] == (0.5, 0.5)


def edit(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new, 1)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        # overlapping definitions
        (
            BASE + '\n[[tile]]\nname = "patch"\ncolour = "red"\nlo = [0.5, 0.5]\nhi = [1.5, 1.5]\n',
            "tile 'patch' overlaps tile 'tiles.rows",
        ),
        (
            BASE
            + '\n[[region]]\nname = "p2"\nproposition = "dropoff"\n'
            + "lo = [0.25, 0.25]\nhi = [1.0, 1.0]\n",
            "region 'p2' .*overlaps region 'p'",
        ),
        (edit('name = "d"', 'name = "p"'), "region name 'p' is used twice"),
        # regions outside the arena
        (
            edit("lo = [1.5, 0.0]\nhi = [2.0, 0.5]", "lo = [1.5, 0.0]\nhi = [2.5, 0.5]"),
            "region 'd' .*outside the arena",
        ),
        (
            BASE + '\n[[tile]]\nname = "far"\ncolour = "red"\nlo = [3.0, 3.0]\nhi = [4.0, 4.0]\n',
            "tile 'far' .*outside the arena",
        ),
        # unknown colours
        (edit('B = "blue"', 'B = "blu"'), "unknown colour 'blu'"),
        (
            BASE + '\n[[tile]]\nname = "x"\ncolour = "pink"\nlo = [0.0, 0.0]\nhi = [0.1, 0.1]\n',
            "tile 'x' has unknown colour 'pink'",
        ),
        (
            edit('rows = ["RG", "B."]', 'rows = ["RG", "BX"]'),
            r"tiles.rows\[1\]\[1\] uses symbol 'X'",
        ),
        (edit('rows = ["RG", "B."]', 'rows = ["RG", "B"]'), r"tiles.rows\[1\] has 1 tiles"),
        # a start region inside an obstacle
        (
            edit("lo = [0.9, 0.9]\nhi = [1.1, 1.1]", "lo = [1.6, 1.6]\nhi = [1.7, 1.7]"),
            "start region .*touches obstacle 'rock'",
        ),
        (
            edit("lo = [0.9, 0.9]\nhi = [1.1, 1.1]", "lo = [1.9, 1.9]\nhi = [2.1, 2.1]"),
            "start region .*outside the arena",
        ),
        (edit("heading = [0.0, 0.1]", "heading = [0.0, 4.0]"), "start.heading"),
        # malformed entries
        (
            edit('[[region]]\nname = "rock"', '[[region]]\nname = "rock"\ncolour = "red"'),
            "unknown key.*region 'rock'",
        ),
        (BASE + "\n[robot]\nspeeed = 1.0\n", "unknown key robot.speeed"),
        (BASE + '\n[robot]\ntau = "fast"\n', "robot.tau"),
        (edit('name = "mini"', 'name = "mini"\nfloor = 1'), "unknown top-level key.*'floor'"),
        (
            edit(
                'colours = ["plain", "red", "green", "blue"]', 'colours = ["plain", "red", "red"]'
            ),
            "colours lists 'red' more than once",
        ),
        (
            edit("lo = [1.5, 1.5]\nhi = [2.0, 2.0]", "lo = [1.5, 1.5]\nhi = [1.0, 2.0]"),
            "region 'rock'.*lo > hi",
        ),
        (edit('proposition = "pickup"', 'proposition = "pick up"'), "invalid proposition name"),
        # zero width: a line the sensor could read but no cell of the abstraction would
        (
            BASE + '\n[[tile]]\nname = "line"\ncolour = "red"\nlo = [0.2, 1.0]\nhi = [0.8, 1.0]\n',
            "tile 'line' has zero width",
        ),
        (
            edit("lo = [1.5, 0.0]\nhi = [2.0, 0.5]", "lo = [1.5, 0.0]\nhi = [1.5, 0.5]"),
            "region 'd' has zero width",
        ),
        # non-finite numbers
        (BASE + "\n[robot]\nspeed = nan\n", "robot.speed = nan is not a finite number"),
        (BASE + "\n[robot]\ndisturbance = [0.01, inf]\n", "robot.disturbance .*not finite"),
        (BASE + "\n[sensor]\nepsilon = -inf\n", "sensor.epsilon = -inf is not a finite"),
        (edit("hi = [2.0, 2.0]\n\n[tiles]", "hi = [2.0, inf]\n\n[tiles]"), "arena.*non-finite"),
        ("name = 'x'\n[arena\n", "not valid TOML"),
    ],
)
def test_invalid_layouts_are_rejected_naming_the_entry(text: str, match: str) -> None:
    with pytest.raises(LayoutError, match=match):
        loads(text)


def test_missing_files_and_names_are_reported(tmp_path) -> None:
    with pytest.raises(LayoutError, match="no layout file 'nosuchlayout'"):
        load("nosuchlayout")
    with pytest.raises(LayoutError, match="does not exist"):
        load(tmp_path / "absent.toml")
    with pytest.raises(LayoutError, match="is a directory, not a layout file"):
        load(tmp_path)
    with pytest.raises(LayoutError, match="no \\[start\\]"):
        loads('name = "x"\n[arena]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n')
