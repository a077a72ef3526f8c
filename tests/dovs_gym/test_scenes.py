"""Scene files: every kind of bad file is refused with a message that names the file, scene, obstacle and field;
the loader is safe and bounded; scenes round-trip; circles and clockwise polygons become what the docs say."""

from __future__ import annotations

import copy
import json
import math
import re
import typing
from collections.abc import Callable
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from numpy.typing import NDArray

import dovs_gym
from dovs_gym.crowd import OrcaSettings
from dovs_gym.geometry import point_polygon_distance, polygons_overlap
from dovs_gym.motion import CrowdMotion, LinearMotion, MotionSpec, StaticMotion, UnicycleMotion, WaypointMotion
from dovs_gym.scenarios import MAX_VERTICES, SCENARIOS, SPEED_LIMIT, ScenarioConfig, Scene, generate_scene
from dovs_gym.scenes import (
    AT_END,
    MAX_CIRCLE_RADIUS,
    MAX_FILE_BYTES,
    MAX_OBSTACLES,
    MAX_SCENES,
    MOTION_TYPES,
    check_scene_file,
    circle_polygon,
    load_scenes,
    scene_to_mapping,
    schema,
)

EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "scenes").glob("*.*"))
SQUARE = [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]


def base_scene() -> dict[str, Any]:
    """Return a valid scene with one obstacle of every motion: obstacles[0] static ... [4] crowd."""
    return copy.deepcopy(SCENE)


SCENE: dict[str, Any] = {
    "robot": {"start": [0.0, 0.0, 0.0]},
    "goal": [8.0, 0.0],
    "time_limit": 30.0,
    "arena": [-2.0, -5.0, 10.0, 5.0],
    "crowd": {"robot_visible": False},
    "obstacles": [
        {"shape": {"circle": 0.3}, "position": [3.0, 2.0], "motion": {"type": "static"}},
        {"shape": {"polygon": SQUARE}, "position": [4.0, -2.0], "motion": {"type": "linear", "velocity": [0, 0.5]}},
        {
            "shape": {"circle": 0.2},
            "position": [5.0, 3.0],
            "motion": {"type": "unicycle", "speed": 0.6, "heading": 1.0, "turn_rate": 0.3, "bounce": True},
        },
        {
            "shape": {"circle": 0.2},
            "motion": {"type": "waypoints", "points": [[6.0, -3.0], [6.0, 3.0]], "speed": 0.5, "at_end": "reverse"},
        },
        {
            "shape": {"circle": 0.3},
            "position": [9.0, 1.0],
            "motion": {"type": "crowd", "goal": [0.0, 1.0], "preferred_speed": 0.8},
        },
    ],
}


DELETE = object()


def edit(path: str, value: Any = DELETE) -> Callable[[dict[str, Any]], None]:
    """Return an edit of a scene that sets (or deletes) the field at a dotted ``path`` (list indices as numbers)."""
    keys: list[Any] = [int(part) if part.isdigit() else part for part in path.split(".")]

    def apply(scene: dict[str, Any]) -> None:
        node: Any = scene
        for key in keys[:-1]:
            node = node[key]
        if value is DELETE:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value

    return apply


def crowd_goals(goals: list[Any]) -> Callable[[dict[str, Any]], None]:
    """Return an edit that gives the crowd agent (obstacles[4]) ``goals`` in place of its goal."""

    def apply(scene: dict[str, Any]) -> None:
        motion = scene["obstacles"][4]["motion"]
        del motion["goal"]
        motion["goals"] = goals

    return apply


NAN, INF = float("nan"), float("inf")
# (edit, the field the message names, a fragment of the message)
BAD: dict[str, tuple[Callable[[dict[str, Any]], None], str, str]] = {
    # missing fields
    "missing goal": (edit("goal"), "goal", "required field is missing"),
    "missing obstacles": (edit("obstacles"), "obstacles", "required field is missing"),
    "missing start": (edit("robot.start"), "robot.start", "required field is missing"),
    "missing shape": (edit("obstacles.0.shape"), "obstacles[0].shape", "required field is missing"),
    "missing motion": (edit("obstacles.0.motion"), "obstacles[0].motion", "required field is missing"),
    "missing position": (edit("obstacles.1.position"), "obstacles[1].position", "required field is missing"),
    "missing motion type": (edit("obstacles.0.motion.type"), "obstacles[0].motion.type", "required field"),
    "missing velocity": (edit("obstacles.1.motion.velocity"), "obstacles[1].motion.velocity", "required field"),
    "missing turn_rate": (edit("obstacles.2.motion.turn_rate"), "obstacles[2].motion.turn_rate", "required field"),
    "missing waypoint speed": (edit("obstacles.3.motion.speed"), "obstacles[3].motion.speed", "required field"),
    "missing crowd goal": (edit("obstacles.4.motion.goal"), "obstacles[4].motion", "exactly one of goal"),
    "missing preferred_speed": (
        edit("obstacles.4.motion.preferred_speed"),
        "obstacles[4].motion.preferred_speed",
        "required",
    ),
    # unknown fields (typos)
    "unknown scene field": (edit("gaol", [1, 0]), "gaol", "unknown field"),
    "unknown robot field": (edit("robot.pose", [0, 0, 0]), "robot.pose", "unknown field"),
    "unknown obstacle field": (edit("obstacles.0.postion", [1, 1]), "obstacles[0].postion", "unknown field"),
    "unknown motion field": (edit("obstacles.1.motion.speed", 1.0), "obstacles[1].motion.speed", "unknown field"),
    "unknown shape field": (edit("obstacles.0.shape.radius", 1.0), "obstacles[0].shape.radius", "unknown field"),
    "unknown crowd field": (edit("crowd.neighbour_dist", 5.0), "crowd.neighbour_dist", "unknown field"),
    "unknown motion type": (edit("obstacles.0.motion.type", "teleport"), "obstacles[0].motion.type", "unknown motion"),
    # wrong types
    "goal a string": (edit("goal", "far away"), "goal", "must be [x, y]"),
    "goal of three": (edit("goal", [1, 2, 3]), "goal", "must be [x, y]"),
    "start of two": (edit("robot.start", [0, 0]), "robot.start", "must be [x, y, theta]"),
    "obstacles a mapping": (edit("obstacles", {"a": 1}), "obstacles", "must be a list"),
    "obstacle a list": (edit("obstacles.0", [1, 2]), "obstacles[0]", "must be a mapping"),
    "motion a string": (edit("obstacles.0.motion", "static"), "obstacles[0].motion", "must be a mapping"),
    "speed a string": (edit("obstacles.2.motion.speed", "fast"), "obstacles[2].motion.speed", "finite number"),
    "bool as a number": (edit("obstacles.2.motion.heading", True), "obstacles[2].motion.heading", "finite number"),
    "bool as a coordinate": (edit("obstacles.0.position", [1.0, False]), "obstacles[0].position[1]", "finite number"),
    "bounce a string": (edit("obstacles.2.motion.bounce", "yes"), "obstacles[2].motion.bounce", "true or false"),
    "max_neighbors not an integer": (edit("crowd.max_neighbors", 2.5), "crowd.max_neighbors", "an integer"),
    "robot_visible a number": (edit("crowd.robot_visible", 1), "crowd.robot_visible", "true or false"),
    "at_end unknown": (edit("obstacles.3.motion.at_end", "bounce"), "obstacles[3].motion.at_end", "loop, reverse"),
    # NaN and inf
    "speed nan": (edit("obstacles.2.motion.speed", NAN), "obstacles[2].motion.speed", "finite number >= 0"),
    "turn rate too fast": (edit("obstacles.2.motion.turn_rate", -12.0), "obstacles[2].motion.turn_rate", ">= -10"),
    "bouncer outside the arena": (
        edit("obstacles.2.position", [10.5, 4.8]),
        "obstacles[2].position",
        "inside the arena",
    ),
    "goal inf": (edit("goal", [INF, 0.0]), "goal[0]", "finite number"),
    "start nan": (edit("robot.start", [0.0, 0.0, NAN]), "robot.start[2]", "finite number"),
    "time_limit inf": (edit("time_limit", INF), "time_limit", "finite number > 0"),
    "velocity nan": (edit("obstacles.1.motion.velocity", [NAN, 0.0]), "obstacles[1].motion.velocity[0]", "finite"),
    "turn_rate -inf": (edit("obstacles.2.motion.turn_rate", -INF), "obstacles[2].motion.turn_rate", "finite"),
    "vertex nan": (edit("obstacles.1.shape.polygon.2", [NAN, 0.3]), "obstacles[1].shape.polygon[2][0]", "finite"),
    "circle nan": (edit("obstacles.0.shape.circle", NAN), "obstacles[0].shape.circle", "finite number > 0"),
    "waypoint nan": (edit("obstacles.3.motion.points.1", [6.0, NAN]), "obstacles[3].motion.points[1][1]", "finite"),
    "arena inf": (edit("arena", [-2.0, -5.0, INF, 5.0]), "arena[2]", "finite number"),
    "neighbor_dist nan": (edit("crowd.neighbor_dist", NAN), "crowd.neighbor_dist", "finite number > 0"),
    # shapes
    "polygon not convex": (
        edit("obstacles.1.shape.polygon", [[-0.3, -0.3], [0.3, -0.3], [0.0, 0.0], [0.3, 0.3], [-0.3, 0.3]]),
        "obstacles[1].shape.polygon",
        "must be convex",
    ),
    "polygon a star": (
        edit("obstacles.1.shape.polygon", [[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5]),
        "obstacles[1].shape.polygon",
        "must be convex",
    ),
    "polygon with edges crossing": (
        edit("obstacles.1.shape.polygon", [[0, 0], [0.6, 0.6], [0.6, 0], [0, 0.3]]),
        "obstacles[1].shape.polygon",
        "must be convex",
    ),
    "polygon with three on a line": (
        edit("obstacles.1.shape.polygon", [[-0.3, -0.3], [0.0, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]),
        "obstacles[1].shape.polygon",
        "no three on a line",
    ),
    "polygon of zero area": (
        edit("obstacles.1.shape.polygon", [[0, 0], [0.2, 0.2], [0.4, 0.4]]),
        "obstacles[1].shape.polygon",
        "encloses no area",
    ),
    "polygon repeating a vertex": (
        edit("obstacles.1.shape.polygon", [[0, 0], [0.4, 0], [0.4, 0], [0, 0.4]]),
        "obstacles[1].shape.polygon",
        "vertex 1 repeats",
    ),
    "polygon of too many vertices": (
        edit("obstacles.1.shape.polygon", [*circle_polygon(0.3).tolist(), [0.3, 0.0]]),
        "obstacles[1].shape.polygon",
        f"holds 9 vertices, more than the limit of {MAX_VERTICES} (MAX_VERTICES)",
    ),
    "polygon of two vertices": (
        edit("obstacles.1.shape.polygon", [[0, 0], [0.4, 0]]),
        "obstacles[1].shape.polygon",
        "at least 3 vertices",
    ),
    "polygon too wide": (
        edit("obstacles.1.shape.polygon", [[-12, -0.2], [12, -0.2], [12, 0.2], [-12, 0.2]]),
        "obstacles[1].shape.polygon",
        "MAX_SHAPE_WIDTH",
    ),
    "polygon far from its position": (
        edit("obstacles.1.shape.polygon", [[24.0, 0.0], [25.0, 0.0], [25.0, 1.0]]),
        "obstacles[1].shape.polygon",
        "MAX_SHAPE_WIDTH",
    ),
    "circle and polygon": (edit("obstacles.0.shape.polygon", SQUARE), "obstacles[0].shape", "exactly one of"),
    "no shape given": (edit("obstacles.0.shape.circle"), "obstacles[0].shape", "exactly one of"),
    "circle negative": (edit("obstacles.0.shape.circle", -0.3), "obstacles[0].shape.circle", "> 0"),
    "circle too wide": (edit("obstacles.0.shape.circle", 9.5), "obstacles[0].shape.circle", "<= 9.2387"),
    # on the robot at the start
    "obstacle on the robot": (edit("obstacles.0.position", [0.5, 0.2]), "obstacles[0].position", "robot's start"),
    "waypoints start on the robot": (
        edit("obstacles.3.motion.points.0", [0.2, -0.4]),
        "obstacles[3].motion.points[0]",
        "robot's radius, 0.3 m",
    ),
    "obstacle on a moved start": (
        edit("robot.start", [3.0, 1.5, 0.0]),
        "obstacles[0].position",
        "from the robot's start (3, 1.5)",
    ),
    # motions
    "waypoints of one point": (
        edit("obstacles.3.motion.points", [[6.0, -3.0]]),
        "obstacles[3].motion.points",
        "at least 2 points",
    ),
    "waypoint position elsewhere": (
        edit("obstacles.3.position", [6.0, 3.0]),
        "obstacles[3].position",
        "starts at its first point",
    ),
    "waypoint speed zero": (edit("obstacles.3.motion.speed", 0.0), "obstacles[3].motion.speed", "> 0"),
    "crowd goal and goals": (
        edit("obstacles.4.motion.goals", [[0.0, 1.0]]),
        "obstacles[4].motion",
        "exactly one of goal",
    ),
    "crowd goals empty": (
        crowd_goals([]),
        "obstacles[4].motion.goals",
        "must hold at least 1 goals, got 0",
    ),
    "negative unicycle speed": (edit("obstacles.2.motion.speed", -0.1), "obstacles[2].motion.speed", ">= 0"),
    "bounce without an arena": (edit("arena"), "obstacles[2].motion.bounce", "needs the scene's arena"),
    # speeds above SPEED_LIMIT
    "linear too fast": (edit("obstacles.1.motion.velocity", [4.0, 4.0]), "obstacles[1].motion.velocity", "SPEED_LIMIT"),
    "unicycle too fast": (edit("obstacles.2.motion.speed", 5.5), "obstacles[2].motion.speed", f"<= {SPEED_LIMIT:g}"),
    "waypoints too fast": (edit("obstacles.3.motion.speed", 7.0), "obstacles[3].motion.speed", f"<= {SPEED_LIMIT:g}"),
    "crowd too fast": (edit("obstacles.4.motion.preferred_speed", 6.0), "obstacles[4].motion.preferred_speed", "<= 5"),
    # the scene
    "arena empty in x": (edit("arena", [5.0, -5.0, 5.0, 5.0]), "arena", "xmin < xmax"),
    "arena upside down": (edit("arena", [-2.0, 5.0, 10.0, -5.0]), "arena", "ymin < ymax"),
    "arena of three": (edit("arena", [0, 0, 1]), "arena", "[xmin, ymin, xmax, ymax]"),
    "time_limit zero": (edit("time_limit", 0), "time_limit", "> 0"),
    "time_limit negative": (edit("time_limit", -5.0), "time_limit", "> 0"),
    "crowd settings a list": (edit("crowd", [1]), "crowd", "must be a mapping"),
    "time_horizon zero": (edit("crowd.time_horizon", 0.0), "crowd.time_horizon", "> 0"),
    "max_neighbors negative": (edit("crowd.max_neighbors", -1), "crowd.max_neighbors", "from 0 to"),
    "max_neighbors past RVO2's": (edit("crowd.max_neighbors", 10**20), "crowd.max_neighbors", "to 2147483647"),
    "arrival_time negative": (edit("crowd.arrival_time", -1.0), "crowd.arrival_time", ">= 0"),
    "waypoints of no length": (
        edit("obstacles.3.motion.points", [[6.0, 3.0], [6.0, 3.0]]),
        "obstacles[3].motion.points",
        "the route has no length",
    ),
}


def write(tmp_path: Path, content: Any, suffix: str) -> Path:
    path = tmp_path / f"scene{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(content))
    else:
        path.write_text(yaml.safe_dump(content))
    return path


def load_bad(tmp_path: Path, content: dict[str, Any], form: str) -> tuple[str, str]:
    """Return the message of the error of loading ``content`` as ``form``, and the name it should start with."""
    source: Any = content if form == "mapping" else write(tmp_path, content, form)
    with pytest.raises(ValueError) as raised:
        load_scenes(source)
    return str(raised.value), "<mapping>" if form == "mapping" else str(source)


def test_the_base_scene_is_valid() -> None:
    (scene,) = load_scenes(base_scene())
    assert [o.model.kind for o in scene.obstacles] == list(MOTION_TYPES)


@pytest.mark.parametrize("form", [".yml", ".json", "mapping"])
@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_scene_names_the_file_the_obstacle_and_the_field(tmp_path: Path, case: str, form: str) -> None:
    change, field, fragment = BAD[case]
    content = base_scene()
    change(content)
    message, name = load_bad(tmp_path, content, form)
    assert message.startswith(f"{name}: {field}: "), message
    assert fragment in message


@pytest.mark.parametrize("case", ["speed nan", "unknown motion field", "obstacle on the robot", "missing goal"])
def test_a_bad_scene_in_a_suite_names_the_scene_too(tmp_path: Path, case: str) -> None:
    change, field, fragment = BAD[case]
    bad = base_scene()
    change(bad)
    message, name = load_bad(tmp_path, {"scenes": [base_scene(), base_scene(), bad]}, ".yml")
    assert message.startswith(f"{name}: scenes[2].{field}: "), message
    assert fragment in message


@pytest.mark.parametrize(
    ("content", "field", "fragment"),
    [
        ({"scenes": []}, "scenes", "must hold at least 1 scenes, got 0"),
        ({"scenes": base_scene()}, "scenes", "must be a list of scenes"),
        ({"scenes": [base_scene()], "goal": [1, 0]}, "goal", "unknown field (allowed here: scenes)"),
        ({"scenes": [base_scene(), 3]}, "scenes[1]", "must be a mapping"),
    ],
)
def test_a_bad_suite_is_refused(tmp_path: Path, content: dict[str, Any], field: str, fragment: str) -> None:
    message, name = load_bad(tmp_path, content, ".yml")
    assert message.startswith(f"{name}: {field}: "), message
    assert fragment in message


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "holds nothing"),
        ("- 1\n- 2\n", "must be a mapping: one scene"),
        ("goal: [1, 0\n", "not valid YAML"),
        ("goal: [1, 0]\ngoal: [2, 0]\nobstacles: []\n", "the key 'goal' appears twice"),
        ("---\ngoal: [1, 0]\n---\ngoal: [2, 0]\n", "expected a single document"),
        ("[" * 100_000, "not valid YAML"),
    ],
)
def test_a_file_that_is_not_a_scene_is_refused(tmp_path: Path, text: str, fragment: str) -> None:
    path = tmp_path / "scene.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"^" + str(path).replace("\\", "\\\\") + ": ") as raised:
        load_scenes(path)
    assert fragment in str(raised.value)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('{"goal": [1, 0], "goal": [2, 0], "obstacles": []}', "the key 'goal' appears twice"),
        ('{"goal": [1, 0],}', "not valid JSON"),
        ("[" * 100_000, "nested too deeply"),
        ('{"goal": [NaN, 0], "obstacles": []}', "goal[0]: must be a finite number, got nan"),
    ],
)
def test_a_json_file_that_is_not_a_scene_is_refused(tmp_path: Path, text: str, fragment: str) -> None:
    path = tmp_path / "scene.json"
    path.write_text(text)
    with pytest.raises(ValueError) as raised:
        load_scenes(path)
    assert str(raised.value).startswith(f"{path}: ")
    assert fragment in str(raised.value)


def test_an_unknown_suffix_or_a_missing_file_is_refused(tmp_path: Path) -> None:
    text = tmp_path / "scene.txt"
    text.write_text(yaml.safe_dump(base_scene()))
    with pytest.raises(ValueError, match=r"scene\.txt: unknown file type '\.txt'"):
        load_scenes(text)
    with pytest.raises(ValueError, match=r"absent\.yml: cannot read the file"):
        load_scenes(tmp_path / "absent.yml")


@pytest.mark.parametrize(
    "tag",
    [
        '!!python/object/apply:os.system ["touch {marker}"]',
        '!!python/object/apply:builtins.open ["{marker}", "w"]',
        '!!python/object/new:subprocess.Popen [["touch", "{marker}"]]',
        "!!python/name:os.system",
    ],
)
def test_the_safe_loader_refuses_python_tags_and_runs_nothing(tmp_path: Path, tag: str) -> None:
    marker = tmp_path / "ran"
    path = tmp_path / "evil.yml"
    path.write_text(f"goal: {tag.format(marker=marker)}\nobstacles: []\n")
    with pytest.raises(ValueError, match=r"evil\.yml: not valid YAML: could not determine a constructor"):
        load_scenes(path)
    assert not marker.exists()


def test_a_file_past_the_size_limit_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "huge.yml"
    path.write_bytes(b"# padding\n" * (MAX_FILE_BYTES // 10) + b"x")
    with pytest.raises(ValueError, match=rf"huge\.yml: the file is larger than the limit of {MAX_FILE_BYTES} bytes"):
        load_scenes(path)


def test_too_many_scenes_or_obstacles_are_refused(tmp_path: Path) -> None:
    empty = {"goal": [1.0, 0.0], "obstacles": []}
    assert len(load_scenes({"scenes": [empty] * MAX_SCENES})) == MAX_SCENES
    message, name = load_bad(tmp_path, {"scenes": [empty] * (MAX_SCENES + 1)}, ".yml")
    assert message == f"{name}: scenes: holds {MAX_SCENES + 1} scenes, more than the limit of {MAX_SCENES} (MAX_SCENES)"
    pillar = {"shape": {"circle": 0.1}, "position": [5.0, 5.0], "motion": {"type": "static"}}
    many = {"goal": [1.0, 0.0], "obstacles": [pillar] * MAX_OBSTACLES}
    assert len(load_scenes(many)[0].obstacles) == MAX_OBSTACLES
    many["obstacles"] = [pillar] * (MAX_OBSTACLES + 1)
    message, name = load_bad(tmp_path, {"scenes": [empty, many]}, ".json")
    assert message.startswith(f"{name}: scenes[1].obstacles: holds {MAX_OBSTACLES + 1} obstacles, more than")
    assert "MAX_OBSTACLES" in message


@pytest.mark.parametrize(
    "text",
    [
        # Nine levels of nine aliases: 9^9 (387 million) values from a few hundred bytes.
        "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
        + "".join(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9)),
        "goal: &loop [1, *loop]\nobstacles: []\n",
    ],
    ids=["billion laughs", "a list inside itself"],
)
def test_alias_bombs_are_refused(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bomb.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"bomb\.yml: more than \d+ values \(MAX_VALUES\) once YAML aliases"):
        load_scenes(path)


def test_aliases_and_merge_keys_within_the_limits_are_read(tmp_path: Path) -> None:
    path = tmp_path / "aliases.yml"
    path.write_text(
        "goal: [6, 0]\n"
        "obstacles:\n"
        "  - &pillar {shape: {circle: 0.3}, position: [2, 2], motion: {type: static}}\n"
        "  - {<<: *pillar, position: [2, -2]}\n"
    )
    (scene,) = load_scenes(path)
    assert [o.position.tolist() for o in scene.obstacles] == [[2.0, 2.0], [2.0, -2.0]]
    np.testing.assert_array_equal(scene.obstacles[0].vertices, scene.obstacles[1].vertices)


def test_the_robot_radius_sets_how_close_an_obstacle_may_start() -> None:
    content = base_scene()
    edit("obstacles.0.position", [0.0, 0.6])(content)  # the circle's edge is 0.3 m from the start
    load_scenes(content, robot_radius=0.29)
    with pytest.raises(ValueError, match=r"obstacles\[0\]\.position: the obstacle is 0\.3 m from the robot's start"):
        load_scenes(content, robot_radius=0.31)
    for bad in (0.0, -1.0, math.nan, math.inf, True):
        with pytest.raises(ValueError, match="robot_radius must be a finite number > 0"):
            load_scenes(base_scene(), robot_radius=bad)


def test_the_loaded_scene_holds_what_the_file_says() -> None:
    content = base_scene()
    content["crowd"] = asdict(OrcaSettings(neighbor_dist=4.0, max_neighbors=3, time_horizon=2.0, robot_visible=True))
    content["obstacles"][4]["motion"] = {"type": "crowd", "goals": [[0.0, 1.0], [0.0, -1.0]], "preferred_speed": 0.8}
    content["obstacles"][2]["motion"].pop("bounce")
    del content["obstacles"][3]["motion"]["at_end"]
    (scene,) = load_scenes(content)
    assert scene.start == (0.0, 0.0, 0.0) and scene.goal == (8.0, 0.0)
    assert scene.arena == (-2.0, -5.0, 10.0, 5.0) and scene.time_limit == 30.0
    assert scene.crowd == OrcaSettings(neighbor_dist=4.0, max_neighbors=3, time_horizon=2.0, robot_visible=True)
    static, linear, unicycle, waypoints, crowd = scene.obstacles
    assert static.motion == StaticMotion() and static.velocity.tolist() == [0.0, 0.0]
    assert linear.motion == LinearMotion((0.0, 0.5)) and linear.velocity.tolist() == [0.0, 0.5]
    np.testing.assert_array_equal(linear.vertices, SQUARE)
    assert unicycle.motion == UnicycleMotion(speed=0.6, heading=1.0, turn_rate=0.3, bounce=False)
    np.testing.assert_allclose(unicycle.velocity, 0.6 * np.array([math.cos(1.0), math.sin(1.0)]))
    assert waypoints.motion == WaypointMotion(points=((6.0, -3.0), (6.0, 3.0)), speed=0.5, at_end="loop")
    assert waypoints.position.tolist() == [6.0, -3.0] and waypoints.velocity.tolist() == [0.0, 0.5]
    assert crowd.motion == CrowdMotion(goals=((0.0, 1.0), (0.0, -1.0)), preferred_speed=0.8)
    # Defaults: a scene without robot, time limit, arena or crowd settings.
    minimal = load_scenes({"goal": [3, 4], "obstacles": []})[0]
    assert minimal == Scene((0.0, 0.0, 0.0), (3.0, 4.0), ())


@pytest.mark.parametrize("radius", [0.05, 0.3, 2.0])
def test_a_circle_becomes_the_octagon_that_contains_it(radius: float) -> None:
    content = {
        "goal": [9, 0],
        "obstacles": [{"shape": {"circle": radius}, "position": [5, 0], "motion": {"type": "static"}}],
    }
    vertices = load_scenes(content)[0].obstacles[0].vertices
    assert vertices.shape == (8, 2)
    angles = np.arctan2(vertices[:, 1], vertices[:, 0])
    np.testing.assert_allclose(np.unwrap(angles), math.pi / 8 + np.arange(8) * math.pi / 4)  # CCW from pi/8
    np.testing.assert_allclose(np.hypot(*vertices.T), radius / math.cos(math.pi / 8))
    # Every edge is tangent to the circle: its distance from the centre is the radius.
    edges = np.roll(vertices, -1, axis=0) - vertices
    heights = (edges[:, 0] * -vertices[:, 1] - edges[:, 1] * -vertices[:, 0]) / np.hypot(*edges.T)
    np.testing.assert_allclose(heights, radius, rtol=1e-12)
    around = np.linspace(0.0, 2.0 * math.pi, 721)
    circle = radius * np.stack([np.cos(around), np.sin(around)], axis=1)
    assert point_polygon_distance(circle, vertices[None]).max() <= 1e-12 * radius


def test_a_clockwise_polygon_is_reversed() -> None:
    clockwise = [[0.5, 0.0], [0.1, -0.4], [-0.4, -0.2], [-0.4, 0.2], [0.1, 0.4]]

    def loaded(polygon: list[list[float]]) -> NDArray[np.float64]:
        obstacle = {"shape": {"polygon": polygon}, "position": [4, 0], "motion": {"type": "static"}}
        return load_scenes({"goal": [9, 0], "obstacles": [obstacle]})[0].obstacles[0].vertices

    vertices = loaded(clockwise)
    np.testing.assert_array_equal(vertices, clockwise[::-1])
    x, y = vertices.T
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0.0
    np.testing.assert_array_equal(loaded(clockwise[::-1]), vertices)  # already counter-clockwise: kept as given


def assert_same_scenes(a: tuple[Scene, ...], b: tuple[Scene, ...]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x.start, x.goal, x.arena, x.time_limit, x.crowd) == (y.start, y.goal, y.arena, y.time_limit, y.crowd)
        assert len(x.obstacles) == len(y.obstacles)
        for p, q in zip(x.obstacles, y.obstacles, strict=True):
            np.testing.assert_array_equal(p.vertices, q.vertices)
            np.testing.assert_array_equal(p.position, q.position)
            np.testing.assert_array_equal(p.velocity, q.velocity)
            assert p.model == q.model


def round_trips(scenes: tuple[Scene, ...], tmp_path: Path) -> None:
    """Check that each scene comes back float for float through a mapping, a YAML file and a JSON file."""
    suite = {"scenes": [scene_to_mapping(scene) for scene in scenes]}
    assert_same_scenes(load_scenes(suite), scenes)
    assert_same_scenes(load_scenes(write(tmp_path, suite, ".yml")), scenes)
    assert_same_scenes(load_scenes(write(tmp_path, suite, ".json")), scenes)
    assert_same_scenes(tuple(load_scenes(scene_to_mapping(scene))[0] for scene in scenes), scenes)


@pytest.mark.parametrize("path", EXAMPLES, ids=[path.name for path in EXAMPLES])
def test_every_example_round_trips(path: Path, tmp_path: Path) -> None:
    round_trips(load_scenes(path), tmp_path)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_generated_scenes_round_trip(name: str, tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    round_trips(tuple(generate_scene(name, rng, ScenarioConfig()) for _ in range(3)), tmp_path)


def test_a_circle_is_written_back_as_its_polygon() -> None:
    (scene,) = load_scenes(base_scene())
    written = scene_to_mapping(scene)["obstacles"][0]
    assert written["shape"] == {"polygon": scene.obstacles[0].vertices.tolist()}
    assert written["motion"] == {"type": "static"}
    assert "position" not in scene_to_mapping(scene)["obstacles"][3]  # a waypoint obstacle starts at its first point


def test_the_examples_cover_every_motion_and_a_suite() -> None:
    assert {path.suffix for path in EXAMPLES} >= {".yml", ".json"}
    kinds = {o.model.kind for path in EXAMPLES for scene in load_scenes(path) for o in scene.obstacles}
    assert kinds == set(MOTION_TYPES)
    assert max(len(load_scenes(path)) for path in EXAMPLES) >= 3


@pytest.mark.parametrize("path", EXAMPLES, ids=[path.name for path in EXAMPLES])
def test_every_example_starts_clear(path: Path) -> None:
    """No example obstacle overlaps another or comes within the robot's radius of the start or the goal."""
    for scene in load_scenes(path):
        polygons = [o.polygon_at(0.0) for o in scene.obstacles]
        for i, polygon in enumerate(polygons):
            assert point_polygon_distance(np.array(scene.start[:2]), polygon) > 0.5, f"obstacle {i} near the start"
            assert point_polygon_distance(np.array(scene.goal), polygon) > 0.3, f"obstacle {i} covers the goal"
            assert not any(polygons_overlap(polygon, other, gap=0.05) for other in polygons[i + 1 :])


def test_check_scene_file_summarises_the_file(tmp_path: Path) -> None:
    suite = next(path for path in EXAMPLES if path.name == "suite.yml")
    assert check_scene_file(suite) == f"{suite}: 3 scenes, 2-3 obstacles (static 2, linear 4, unicycle 1)"
    one = write(tmp_path, base_scene(), ".yml")
    summary = f"{one}: 1 scene, 5 obstacles (static 1, linear 1, unicycle 1, waypoints 1, crowd 1)"
    assert check_scene_file(one) == summary
    empty = write(tmp_path, {"goal": [1, 0], "obstacles": []}, ".json")
    assert check_scene_file(empty) == f"{empty}: 1 scene, 0 obstacles"
    bad = base_scene()
    edit("obstacles.2.motion.speed", NAN)(bad)
    with pytest.raises(ValueError, match=r"obstacles\[2\]\.motion\.speed: must be a finite number >= 0"):
        check_scene_file(write(tmp_path, bad, ".yml"))


def test_a_goal_at_the_start_is_refused_by_the_check_as_by_the_env(tmp_path: Path) -> None:
    """The env refuses a goal within its goal_radius of the start (the episode would end at once): the check
    does too, and both name the file and the scene."""
    scenes = [{"goal": [5, 0], "obstacles": []}, {"goal": [0.1, 0], "obstacles": []}]
    suite = write(tmp_path, {"scenes": scenes}, ".yml")
    message = rf"^{re.escape(str(suite))}: scene 2 of 2: the goal is 0.1 m from the start"
    with pytest.raises(ValueError, match=message):
        check_scene_file(suite)
    with pytest.raises(ValueError, match=message):
        gym.make(dovs_gym.ENV_ID, scenario=str(suite))


def test_a_mapping_nested_too_deeply_is_a_scene_error() -> None:
    nested: list[Any] = []
    for _ in range(100_000):
        nested = [nested]
    with pytest.raises(ValueError, match=r"^<mapping>: nested too deeply"):
        load_scenes({"goal": [5, 0], "obstacles": nested})


def test_a_number_past_pythons_limits_is_a_scene_error(tmp_path: Path) -> None:
    path = tmp_path / "huge.yml"
    path.write_text("goal: [1" + "0" * 5000 + ", 0]\nobstacles: []\n")
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}: not a number Python reads"):
        load_scenes(str(path))


# --- the schema -------------------------------------------------------------------------------------------------


def test_the_schema_matches_the_loader() -> None:
    document = schema()
    assert document["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    defs = document["$defs"]
    motions = [option["properties"]["type"]["const"] for option in defs["motion"]["oneOf"]]
    assert motions == list(MOTION_TYPES)
    assert [next(f.default for f in fields(kind) if f.name == "kind") for kind in typing.get_args(MotionSpec)] == list(
        MOTION_TYPES
    )
    waypoints = defs["motion"]["oneOf"][MOTION_TYPES.index("waypoints")]
    assert waypoints["properties"]["at_end"]["enum"] == list(AT_END)
    assert defs["suite"]["properties"]["scenes"]["maxItems"] == MAX_SCENES
    assert defs["scene"]["properties"]["obstacles"]["maxItems"] == MAX_OBSTACLES
    polygon, circle = defs["shape"]["oneOf"]
    assert polygon["properties"]["polygon"]["maxItems"] == MAX_VERTICES
    assert circle["properties"]["circle"]["maximum"] == MAX_CIRCLE_RADIUS
    assert defs["speed"]["maximum"] == SPEED_LIMIT
    assert list(defs["scene"]["properties"]["crowd"]["properties"]) == [f.name for f in fields(OrcaSettings)]


def test_every_example_and_written_scene_fits_the_schema() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(schema())
    jsonschema.Draft202012Validator.check_schema(schema())
    for path in EXAMPLES:
        text = path.read_text()
        validator.validate(json.loads(text) if path.suffix == ".json" else yaml.safe_load(text))
    validator.validate(base_scene())
    rng = np.random.default_rng(3)
    validator.validate(
        {"scenes": [scene_to_mapping(generate_scene(name, rng, ScenarioConfig())) for name in SCENARIOS]}
    )
    for case in ("unknown motion field", "missing motion", "polygon of too many vertices", "unknown motion type"):
        content = copy.deepcopy(base_scene())
        BAD[case][0](content)
        assert not validator.is_valid(content), case


def test_a_mapping_may_hold_numpy_arrays() -> None:
    content = {
        "goal": np.array([3.0, 0.0]),
        "obstacles": [
            {
                "shape": {"polygon": np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])},
                "position": np.array([2.0, 2.0]),
                "motion": {"type": "linear", "velocity": np.array([0.1, np.float64(0.0)])},
            }
        ],
    }
    (scene,) = load_scenes(content)
    assert scene.goal == (3.0, 0.0) and scene.obstacles[0].motion == LinearMotion((0.1, 0.0))


def test_yaml_reads_numbers_as_yaml_1_2_and_json_do(tmp_path: Path) -> None:
    path = tmp_path / "exponents.yml"
    obstacle = "{shape: {circle: 2.5e-1}, position: [4, 1], motion: {type: static}}"
    path.write_text(f"goal: [8e0, 0]\ntime_limit: 5e1\nobstacles:\n  - {obstacle}\n")
    (scene,) = load_scenes(path)
    assert (scene.goal, scene.time_limit) == ((8.0, 0.0), 50.0)


@pytest.mark.parametrize(
    ("text", "read"),
    [
        ("010", 10),
        ("0o17", 15),
        ("0x1F", 31),
        ("-3", -3),
        ("1.", 1.0),
        (".5", 0.5),
        ("True", True),
        ("1:30", "1:30"),
        ("1_000", "1_000"),
        ("yes", "yes"),
        ("off", "off"),
    ],
)
def test_yaml_reads_integers_and_booleans_as_yaml_1_2_does(text: str, read: object) -> None:
    from dovs_gym.scenes import _parse_yaml

    value = _parse_yaml(f"a: {text}")["a"]
    assert value == read and type(value) is type(read)


def test_explicit_tags_take_yaml_1_2_scalars_and_refuse_others_as_bad_yaml(tmp_path: Path) -> None:
    from dovs_gym.scenes import _parse_yaml

    assert _parse_yaml("a: !!int 0x1F")["a"] == 31
    assert [_parse_yaml(f"a: {text}")["a"] for text in ("!!float 3", "-.Inf", "!!bool False")] == [
        3.0,
        -math.inf,
        False,
    ]
    path = tmp_path / "scene.yml"
    refused = [("int", "0b101", "integer"), ("int", "0x", "integer"), ("int", "1_000", "integer")]
    refused += [
        ("float", "abc", "float"),
        ("float", "1_0", "float"),
        ("bool", "yes", "boolean"),
        ("bool", "maybe", "boolean"),
    ]
    for tag, text, kind in refused:
        path.write_text(f"goal: [8, 0]\ntime_limit: !!{tag} {text}\n")
        with pytest.raises(ValueError, match=f"not valid YAML: '{text}' is no YAML 1.2 {kind}"):
            load_scenes(path)


def test_a_yaml_1_1_boolean_is_refused_where_a_flag_is_asked(tmp_path: Path) -> None:
    path = tmp_path / "bounce.yml"
    motion = "{type: unicycle, speed: 0.5, heading: 0, turn_rate: 0.1, bounce: yes}"
    obstacle = f"{{shape: {{circle: 0.2}}, position: [4, 1], motion: {motion}}}"
    path.write_text(f"goal: [8, 0]\narena: [-1, -4, 9, 4]\nobstacles:\n  - {obstacle}\n")
    with pytest.raises(ValueError, match="bounce: must be true or false, got 'yes'"):
        load_scenes(path)
