"""Scene files: one scene, or a suite of them, read as data from YAML or JSON and checked before anything is built.

A scene file gives the robot's start, the goal and every obstacle's shape and motion (`dovs_gym.motion`); the
format, every field with its units, and the limits are in ``docs/scenes.md``, and its JSON Schema ships beside
this module (`schema`). `load_scenes` returns `dovs_gym.scenarios.Scene` objects, `scene_to_mapping` writes one
back, and `check_scene_file` is what ``dovs-gym scene check FILE`` prints.

Files are data, never code: YAML is read with PyYAML's safe loader, so a tag that would build a Python object is
an error, not a call. Absurd files are refused before they fill memory: one larger than `MAX_FILE_BYTES`, a suite
of more than `MAX_SCENES` scenes, a scene of more than `MAX_OBSTACLES` obstacles, and content that YAML aliases
expand past `MAX_VALUES` values. Every fault is a `ValueError` that names the file (``<mapping>`` for a mapping),
the scene's index in a suite, the obstacle's index and the field::

    scene.yml: scenes[2].obstacles[3].motion.speed: must be a finite number >= 0 and <= 5, got nan
"""

from __future__ import annotations

import functools
import json
import math
import numbers
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import asdict, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dovs_gym.crowd import OrcaSettings
from dovs_gym.geometry import point_polygon_distance
from dovs_gym.motion import CrowdMotion, LinearMotion, MotionSpec, StaticMotion, UnicycleMotion, WaypointMotion
from dovs_gym.robot import is_finite_real
from dovs_gym.scenarios import (
    MAX_VERTICES,
    SPEED_LIMIT,
    TURN_RATE_LIMIT,
    Obstacle,
    Scene,
    require_goals_beyond_starts,
)

__all__ = [
    "CIRCLE_VERTICES",
    "MAX_CIRCLE_RADIUS",
    "MAX_FILE_BYTES",
    "MAX_OBSTACLES",
    "MAX_SCENES",
    "MAX_SHAPE_WIDTH",
    "MAX_VALUES",
    "MOTION_TYPES",
    "check_scene_file",
    "circle_polygon",
    "load_scenes",
    "scene_to_mapping",
    "schema",
]

FloatArray = NDArray[np.float64]

MAX_FILE_BYTES = 5_000_000
"""The largest scene file read [bytes]."""

MAX_SCENES = 1000
"""The most scenes a suite holds."""

MAX_OBSTACLES = 256
"""The most obstacles a scene holds."""

MAX_VALUES = MAX_FILE_BYTES
"""The most values (mappings, lists and scalars, counted where they are used) a file's content holds. Every value
of a file takes at least one byte, so only YAML aliases that repeat content can reach it (an alias bomb)."""

MAX_SHAPE_WIDTH = 20.0
"""The widest an obstacle's shape may be, and the farthest a vertex may lie from its reference point [m]."""
MAX_CIRCLE_RADIUS = 9.2387
"""The largest circle a shape may be [m]: its octagon (circumradius r / cos(pi/8)) is `MAX_SHAPE_WIDTH` wide."""

CIRCLE_VERTICES = 8
"""The vertex count of the regular polygon that stands for a circle (`circle_polygon`)."""

MOTION_TYPES = ("static", "linear", "unicycle", "waypoints", "crowd")
"""The values of an obstacle's ``motion.type``, in the order `check_scene_file` counts them."""

AT_END = ("loop", "reverse", "stop")
"""The values of a waypoint motion's ``at_end``."""

_SUFFIXES = {".yml": "yaml", ".yaml": "yaml", ".json": "json"}
_MAPPING_NAME = "<mapping>"
_TOLERANCE = 1e-9
"""The sine of the smallest turn a polygon's vertex may make (smaller is three vertices on a line)."""


class _FieldError(Exception):
    """A fault at ``path`` in a file's content; `load_scenes` adds the file's name."""

    def __init__(self, path: str, problem: str) -> None:
        super().__init__(path, problem)
        self.path = path
        self.problem = problem


# --- the public functions ---------------------------------------------------------------------------------------


def load_scenes(source: str | os.PathLike[str] | Mapping[str, Any], *, robot_radius: float = 0.3) -> tuple[Scene, ...]:
    """Return the scenes of a scene file, or of a mapping with a file's content: one, or a suite's in order.

    Args:
        source: the path of a ``.yml``, ``.yaml`` or ``.json`` file, or a mapping.
        robot_radius: the robot's radius [m]: no obstacle may come this close to the robot's start.

    Raises:
        ValueError: the file cannot be read or is not a valid scene file; the message names the file, the scene's
            index in a suite, the obstacle's index and the field.
    """
    if not (is_finite_real(robot_radius) and robot_radius > 0.0):
        raise ValueError(f"robot_radius must be a finite number > 0 [m], got {robot_radius!r}")
    name = _MAPPING_NAME if isinstance(source, Mapping) else os.fspath(source)
    try:
        content = source if isinstance(source, Mapping) else _read(Path(name))
        _count_values(content)
        return _document(content, float(robot_radius))
    except _FieldError as fault:
        where = f"{fault.path}: " if fault.path else ""
        raise ValueError(f"{name}: {where}{fault.problem}") from None
    except RecursionError:  # a mapping nested deeper than Python's stack (a file's parser refuses it before)
        raise ValueError(f"{name}: nested too deeply") from None


def check_scene_file(path: str | os.PathLike[str], *, robot_radius: float = 0.3, goal_radius: float = 0.3) -> str:
    """Return a one-line summary of a valid scene file: its scenes, obstacle counts and motions.

    For example ``suite.yml: 3 scenes, 2-7 obstacles (static 2, linear 1, unicycle 4)``: the range is over its
    scenes, the counts by motion over all of them. Raises `ValueError` as `load_scenes` does, and where a scene's
    goal is within ``goal_radius`` [m] (the env's default) of its start, which the env refuses.
    """
    scenes = load_scenes(path, robot_radius=robot_radius)
    require_goals_beyond_starts(scenes, goal_radius, os.fspath(path))
    sizes = [len(scene.obstacles) for scene in scenes]
    counts = dict.fromkeys(MOTION_TYPES, 0)
    for scene in scenes:
        for obstacle in scene.obstacles:
            counts[obstacle.model.kind] += 1
    spread = f"{min(sizes)}" if min(sizes) == max(sizes) else f"{min(sizes)}-{max(sizes)}"
    plural = "" if max(sizes) == 1 else "s"
    motions = ", ".join(f"{kind} {n}" for kind, n in counts.items() if n)
    summary = f"{os.fspath(path)}: {len(scenes)} scene{'' if len(scenes) == 1 else 's'}, {spread} obstacle{plural}"
    return f"{summary} ({motions})" if motions else summary


def scene_to_mapping(scene: Scene) -> dict[str, Any]:
    """Return a scene as a scene file's content (plain lists, floats and strings): `load_scenes` of it gives the
    scene back, float for float. Every shape is written as its polygon, a circle's too; an obstacle without a
    motion as the linear or static motion it stands for."""
    content: dict[str, Any] = {"robot": {"start": _floats(scene.start)}, "goal": _floats(scene.goal)}
    if scene.time_limit is not None:
        content["time_limit"] = float(scene.time_limit)
    if scene.arena is not None:
        content["arena"] = _floats(scene.arena)
    if scene.crowd is not None:
        content["crowd"] = asdict(scene.crowd)
    content["obstacles"] = [_obstacle_to_mapping(obstacle) for obstacle in scene.obstacles]
    return content


def schema() -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of scene files, ``dovs_gym/scene.schema.json``.

    It describes the format's fields and types; what it cannot say (finite numbers, convex polygons, speeds as
    vector lengths, obstacles off the robot's start) `load_scenes` checks too.
    """
    text = resources.files("dovs_gym").joinpath("scene.schema.json").read_text(encoding="utf-8")
    loaded: dict[str, Any] = json.loads(text)
    return loaded


def circle_polygon(radius: float) -> FloatArray:
    """Return (8, 2) the regular octagon that contains the circle of ``radius`` [m] around the origin and touches
    it mid-edge: circumradius ``radius / cos(pi / 8)``, counter-clockwise from the vertex at angle pi / 8, so that
    its edges face the axes and the diagonals."""
    angles = math.pi / CIRCLE_VERTICES * (1.0 + 2.0 * np.arange(CIRCLE_VERTICES))
    circumradius = radius / math.cos(math.pi / CIRCLE_VERTICES)
    return circumradius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


# --- reading a file ---------------------------------------------------------------------------------------------


def _read(path: Path) -> Any:
    """Return the content of a YAML or JSON file, parsed as plain data."""
    kind = _SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise _FieldError("", f"unknown file type {path.suffix!r}: a scene file ends in .yml, .yaml or .json")
    try:
        with path.open("rb") as file:
            # Read one byte past the limit rather than trust the size the file system reports.
            data = file.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        raise _FieldError("", f"cannot read the file: {error.strerror or error}") from None
    if len(data) > MAX_FILE_BYTES:
        raise _FieldError("", f"the file is larger than the limit of {MAX_FILE_BYTES} bytes (MAX_FILE_BYTES)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise _FieldError("", f"not UTF-8 text ({error.reason} at byte {error.start})") from None
    try:
        if kind == "yaml":
            return _parse_yaml(text)
        return json.loads(text, object_pairs_hook=_json_object)
    except json.JSONDecodeError as error:
        raise _FieldError("", f"not valid JSON: {error}") from None
    except RecursionError:
        raise _FieldError("", "nested too deeply") from None
    except ValueError as error:  # Python's own limit on an integer's digits, say
        raise _FieldError("", f"not a number Python reads: {error}") from None


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """Return a JSON object's pairs as a dict, refusing a key given twice (the second would win silently)."""
    content: dict[str, Any] = {}
    for key, value in pairs:
        if key in content:
            raise _FieldError("", f"not valid JSON: the key {key!r} appears twice in one object")
        content[key] = value
    return content


def _parse_yaml(text: str) -> Any:
    """Return the content of a YAML document read by PyYAML's safe loader, refusing a key given twice."""
    try:
        import yaml
    except ImportError:
        raise _FieldError("", "reading YAML needs PyYAML: pip install pyyaml (or write the scene as .json)") from None

    try:
        # A safe loader (PyYAML's C one where built): it builds only plain data, and refuses Python tags.
        return yaml.load(text, Loader=_yaml_loader())
    except yaml.YAMLError as error:
        problem = " ".join(str(error).replace('in "<unicode string>", ', "at ").split())
        raise _FieldError("", f"not valid YAML: {problem}") from None


@functools.cache
def _yaml_loader() -> Any:
    """Return PyYAML's safe loader class, refusing a mapping key given twice (the second would win silently)."""
    import yaml

    class Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
        def construct_mapping(self, node: Any, deep: bool = False) -> Any:
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    key = self.construct_object(key_node)
                    if key in seen:
                        raise yaml.constructor.ConstructorError(
                            "while reading a mapping", node.start_mark, f"the key {key!r} appears twice", None
                        )
                    seen.add(key)
            return super().construct_mapping(node, deep)

    # YAML 1.2's numbers and booleans (its core schema), as JSON writes them too, in place of PyYAML's YAML 1.1
    # ones: 1.1 reads 5e1 and 2.5e3 (no dot, or no sign on the exponent) as text, 010 as 8, 1:30 as 90, 1_000 as
    # 1000 and yes, no, on and off as booleans; 1.2 reads 0o17 as 15.
    Loader.yaml_implicit_resolvers = {
        first: [(tag, pattern) for tag, pattern in resolvers if tag not in _YAML11_TAGS]
        for first, resolvers in Loader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:bool", _YAML12_BOOL, list("tTfF"))
    Loader.add_implicit_resolver("tag:yaml.org,2002:int", _YAML12_INT, list("-+0123456789"))
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+0123456789."))
    Loader.add_constructor("tag:yaml.org,2002:int", _yaml12_int)
    Loader.add_constructor("tag:yaml.org,2002:float", _yaml12_float)
    Loader.add_constructor("tag:yaml.org,2002:bool", _yaml12_bool)
    return Loader


_YAML11_TAGS = frozenset({"tag:yaml.org,2002:bool", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"})
_YAML12_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_YAML12_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_YAML12_FLOAT = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_YAML12_NUMBER = re.compile(rf"{_YAML12_FLOAT.pattern}|^[-+]?[0-9]+$", re.X)


def _yaml12_scalar(loader: Any, node: Any, pattern: re.Pattern[str], kind: str) -> str:
    """Return the text of a scalar of ``kind`` (YAML 1.2's core schema), which ``pattern`` must match; else (a
    scalar tagged ``!!int``, ``!!float`` or ``!!bool`` that is none) an error of the YAML, with its place."""
    import yaml

    text = str(loader.construct_scalar(node))
    if not pattern.match(text):
        raise yaml.constructor.ConstructorError(None, None, f"{text!r} is no YAML 1.2 {kind}", node.start_mark)
    return text


def _yaml12_int(loader: Any, node: Any) -> int:
    """Return a YAML 1.2 integer: decimal (a leading zero is no octal), 0o octal or 0x hexadecimal."""
    text = _yaml12_scalar(loader, node, _YAML12_INT, "integer (decimal, 0o octal or 0x hexadecimal)")
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


def _yaml12_float(loader: Any, node: Any) -> float:
    """Return a YAML 1.2 float (a decimal integer tagged ``!!float`` too): digits with a dot or an exponent, or
    .inf, -.inf and .nan in their three spellings."""
    text = _yaml12_scalar(loader, node, _YAML12_NUMBER, "float")
    special = {".inf": math.inf, ".nan": math.nan}.get(text.lstrip("+-").lower())
    if special is not None:
        return -special if text.startswith("-") else special
    return float(text)


def _yaml12_bool(loader: Any, node: Any) -> bool:
    """Return a YAML 1.2 boolean: true or false (lower case, capitalised or upper case)."""
    return _yaml12_scalar(loader, node, _YAML12_BOOL, "boolean (true or false)").lower() == "true"


def _count_values(content: Any) -> None:
    """Refuse content of more than `MAX_VALUES` values, counting a value each time YAML aliases reuse it."""
    pending = [content]
    count = 0
    while pending:
        value = pending.pop()
        count += 1
        if count > MAX_VALUES:
            raise _FieldError(
                "", f"more than {MAX_VALUES} values (MAX_VALUES) once YAML aliases are expanded: an alias bomb?"
            )
        if isinstance(value, Mapping):
            pending.extend(value.keys())
            pending.extend(value.values())
        elif isinstance(value, list | tuple):
            pending.extend(value)


# --- checking the content ---------------------------------------------------------------------------------------


def _document(content: Any, robot_radius: float) -> tuple[Scene, ...]:
    if isinstance(content, Mapping) and "scenes" in content:
        suite = _fields(content, "", required=("scenes",))
        items = _items(suite["scenes"], "scenes", 1, MAX_SCENES, "scenes", "MAX_SCENES")
        return tuple(_scene(item, f"scenes[{i}]", robot_radius) for i, item in enumerate(items))
    if content is None:
        raise _FieldError("", "holds nothing: a scene file holds one scene, or {scenes: [scene, ...]}")
    if not isinstance(content, Mapping):
        raise _FieldError("", f"must be a mapping: one scene, or {{scenes: [scene, ...]}}; got {_show(content)}")
    return (_scene(content, "", robot_radius),)


def _scene(value: Any, path: str, robot_radius: float) -> Scene:
    content = _fields(value, path, required=("goal", "obstacles"), optional=("robot", "time_limit", "arena", "crowd"))
    start = (0.0, 0.0, 0.0)
    if "robot" in content:
        robot = _fields(content["robot"], _key(path, "robot"), required=("start",))
        x, y, theta = _vector(robot["start"], _key(path, "robot.start"), 3, "[x, y, theta]")
        start = (x, y, theta)
    gx, gy = _point(content["goal"], _key(path, "goal"))
    time_limit = None
    if "time_limit" in content:
        time_limit = _number(content["time_limit"], _key(path, "time_limit"), low=0.0, low_open=True)
    arena = None
    if "arena" in content:
        arena = _arena(content["arena"], _key(path, "arena"))
    crowd = None
    if "crowd" in content:
        crowd = _crowd(content["crowd"], _key(path, "crowd"))
    obstacles_path = _key(path, "obstacles")
    items = _items(content["obstacles"], obstacles_path, 0, MAX_OBSTACLES, "obstacles", "MAX_OBSTACLES")
    obstacles = []
    for i, item in enumerate(items):
        at = f"{obstacles_path}[{i}]"
        obstacle = _obstacle(item, at, has_arena=arena is not None)
        gap = float(point_polygon_distance(np.array(start[:2]), obstacle.polygon_at(0.0)))
        if gap <= robot_radius:
            field = "position" if "position" in item else "motion.points[0]"
            raise _FieldError(
                f"{at}.{field}",
                f"the obstacle is {gap:.3g} m from the robot's start ({start[0]:g}, {start[1]:g}): "
                f"it must be farther than the robot's radius, {robot_radius:g} m",
            )
        motion = obstacle.motion
        if arena is not None and isinstance(motion, UnicycleMotion) and motion.bounce:
            x, y = obstacle.position
            if not (arena[0] <= x <= arena[2] and arena[1] <= y <= arena[3]):
                # Outside a corner, turning back on one wall would head out through the other, for ever.
                raise _FieldError(f"{at}.position", f"a bouncing obstacle must start inside the arena {arena}")
        obstacles.append(obstacle)
    return Scene(start, (gx, gy), tuple(obstacles), arena, time_limit, crowd)


def _arena(value: Any, path: str) -> tuple[float, float, float, float]:
    x_min, y_min, x_max, y_max = _vector(value, path, 4, "[xmin, ymin, xmax, ymax]")
    if not (x_min < x_max and y_min < y_max):
        raise _FieldError(path, f"must have xmin < xmax and ymin < ymax, got {_show(value)}")
    return (x_min, y_min, x_max, y_max)


_MAX_NEIGHBORS = 2**31 - 1  # what RVO2 takes on every platform

_ORCA_FIELDS: dict[str, Callable[[Any, str], Any]] = {
    "neighbor_dist": lambda value, path: _number(value, path, low=0.0, low_open=True),
    "max_neighbors": lambda value, path: _integer(value, path, low=0, high=_MAX_NEIGHBORS),
    "time_horizon": lambda value, path: _number(value, path, low=0.0, low_open=True),
    "time_horizon_obst": lambda value, path: _number(value, path, low=0.0, low_open=True),
    "robot_visible": lambda value, path: _flag(value, path),
    "arrival_time": lambda value, path: _number(value, path, low=0.0),
}
"""How each of `OrcaSettings`' fields is read."""


def _crowd(value: Any, path: str) -> OrcaSettings:
    content = _fields(value, path, optional=tuple(field.name for field in fields(OrcaSettings)))
    return OrcaSettings(**{name: _ORCA_FIELDS[name](item, _key(path, name)) for name, item in content.items()})


def _obstacle(value: Any, path: str, *, has_arena: bool) -> Obstacle:
    content = _fields(value, path, required=("shape", "motion"), optional=("position",))
    vertices = _shape(content["shape"], f"{path}.shape")
    motion = _motion(content["motion"], f"{path}.motion", has_arena=has_arena)
    if isinstance(motion, WaypointMotion):
        first = motion.points[0]
        if "position" in content and _point(content["position"], f"{path}.position") != first:
            raise _FieldError(
                f"{path}.position",
                f"a waypoint obstacle starts at its first point: omit position or give {list(first)}, "
                f"got {_show(content['position'])}",
            )
        position = first
    elif "position" in content:
        position = _point(content["position"], f"{path}.position")
    else:
        raise _FieldError(f"{path}.position", "required field is missing")
    return Obstacle.moving(vertices, np.array(position, dtype=np.float64), motion)


def _shape(value: Any, path: str) -> FloatArray:
    content = _fields(value, path, optional=("polygon", "circle"))
    if len(content) != 1:
        raise _FieldError(path, "must have exactly one of polygon: [[x, y], ...] or circle: r")
    if "circle" in content:
        radius = _number(content["circle"], f"{path}.circle", low=0.0, low_open=True, high=MAX_CIRCLE_RADIUS)
        return circle_polygon(radius)
    return _polygon(content["polygon"], f"{path}.polygon")


def _polygon(value: Any, path: str) -> FloatArray:
    """Return a convex polygon's vertices counter-clockwise (reversed if given clockwise)."""
    items = _items(value, path, 3, MAX_VERTICES, "vertices", "MAX_VERTICES")
    vertices = np.array([_point(item, f"{path}[{i}]") for i, item in enumerate(items)])
    repeated = np.flatnonzero(np.all(vertices == np.roll(vertices, -1, axis=0), axis=1))
    if len(repeated):
        raise _FieldError(path, f"vertex {int(repeated[0])} repeats the next one")
    x, y = vertices[:, 0], vertices[:, 1]
    twice_area = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    width = float(np.linalg.norm(vertices[:, None] - vertices[None], axis=-1).max())
    if abs(twice_area) <= _TOLERANCE * width * width:
        raise _FieldError(path, "encloses no area (its vertices lie on a line, or its edges cross)")
    if twice_area < 0.0:
        vertices = vertices[::-1].copy()
    edges = np.roll(vertices, -1, axis=0) - vertices
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    following = np.roll(edges, -1, axis=0)
    cross = edges[:, 0] * following[:, 1] - edges[:, 1] * following[:, 0]
    dot = np.einsum("ij,ij->i", edges, following)
    turns = np.arctan2(cross, dot)
    if np.any(cross <= _TOLERANCE * lengths * np.roll(lengths, -1)) or abs(turns.sum() - 2.0 * math.pi) > 1e-6:
        raise _FieldError(path, "must be convex, its vertices in order round it, no three on a line")
    reach = float(np.hypot(vertices[:, 0], vertices[:, 1]).max())
    if width > MAX_SHAPE_WIDTH or reach > MAX_SHAPE_WIDTH:
        raise _FieldError(
            path,
            f"is {width:.3g} m wide and reaches {reach:.3g} m from the obstacle's position: "
            f"at most {MAX_SHAPE_WIDTH:g} m each (MAX_SHAPE_WIDTH)",
        )
    return vertices


def _motion(value: Any, path: str, *, has_arena: bool) -> MotionSpec:
    if not isinstance(value, Mapping):
        raise _FieldError(path, f"must be a mapping with a type ({', '.join(MOTION_TYPES)}), got {_show(value)}")
    if "type" not in value:
        raise _FieldError(f"{path}.type", f"required field is missing (one of {', '.join(MOTION_TYPES)})")
    kind = value["type"]
    if not isinstance(kind, str) or kind not in MOTION_TYPES:
        raise _FieldError(f"{path}.type", f"unknown motion type {_show(kind)}: one of {', '.join(MOTION_TYPES)}")
    if kind == "static":
        _fields(value, path, required=("type",))
        return StaticMotion()
    if kind == "linear":
        content = _fields(value, path, required=("type", "velocity"))
        vx, vy = _vector(content["velocity"], f"{path}.velocity", 2, "[vx, vy]")
        if math.hypot(vx, vy) > SPEED_LIMIT:
            raise _FieldError(
                f"{path}.velocity",
                f"its speed {math.hypot(vx, vy):g} m/s is above the limit of {SPEED_LIMIT:g} m/s (SPEED_LIMIT)",
            )
        return LinearMotion((vx, vy))
    if kind == "unicycle":
        content = _fields(value, path, required=("type", "speed", "heading", "turn_rate"), optional=("bounce",))
        bounce = _flag(content["bounce"], f"{path}.bounce") if "bounce" in content else False
        if bounce and not has_arena:
            raise _FieldError(f"{path}.bounce", "a bouncing obstacle needs the scene's arena: [xmin, ymin, xmax, ymax]")
        return UnicycleMotion(
            speed=_number(content["speed"], f"{path}.speed", low=0.0, high=SPEED_LIMIT),
            heading=_number(content["heading"], f"{path}.heading"),
            turn_rate=_number(content["turn_rate"], f"{path}.turn_rate", low=-TURN_RATE_LIMIT, high=TURN_RATE_LIMIT),
            bounce=bounce,
        )
    if kind == "waypoints":
        content = _fields(value, path, required=("type", "points", "speed"), optional=("at_end",))
        items = _items(content["points"], f"{path}.points", 2, None, "points", "")
        points = tuple(_point(item, f"{path}.points[{i}]") for i, item in enumerate(items))
        if all(point == points[0] for point in points):
            raise _FieldError(f"{path}.points", "the route has no length: its points are all the same point")
        at_end = content.get("at_end", "loop")
        if not isinstance(at_end, str) or at_end not in AT_END:
            raise _FieldError(f"{path}.at_end", f"must be one of {', '.join(AT_END)}, got {_show(at_end)}")
        return WaypointMotion(
            points=points,
            speed=_number(content["speed"], f"{path}.speed", low=0.0, low_open=True, high=SPEED_LIMIT),
            at_end=at_end,  # type: ignore[arg-type]
        )
    content = _fields(value, path, required=("type", "preferred_speed"), optional=("goal", "goals"))
    if ("goal" in content) == ("goals" in content):
        raise _FieldError(path, "must have exactly one of goal: [x, y] or goals: [[x, y], ...]")
    goals: tuple[tuple[float, float], ...]
    if "goal" in content:
        goals = (_point(content["goal"], f"{path}.goal"),)
    else:
        items = _items(content["goals"], f"{path}.goals", 1, None, "goals", "")
        goals = tuple(_point(item, f"{path}.goals[{i}]") for i, item in enumerate(items))
    return CrowdMotion(
        goals=goals,
        preferred_speed=_number(content["preferred_speed"], f"{path}.preferred_speed", low=0.0, high=SPEED_LIMIT),
    )


# --- reading one value ------------------------------------------------------------------------------------------


def _fields(
    value: Any, path: str, *, required: tuple[str, ...] = (), optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    """Return a mapping that has every ``required`` field and no field outside ``required + optional``."""
    allowed = required + optional
    if not isinstance(value, Mapping):
        raise _FieldError(path, f"must be a mapping with the fields {', '.join(allowed)}; got {_show(value)}")
    for key in value:
        if key not in allowed:
            raise _FieldError(_key(path, str(key)), f"unknown field (allowed here: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            raise _FieldError(_key(path, key), "required field is missing")
    return value


def _items(value: Any, path: str, low: int, high: int | None, noun: str, limit: str) -> list[Any]:
    """Return a list of ``low`` to ``high`` items (``limit`` names the constant behind ``high``)."""
    if not isinstance(value, list | tuple | np.ndarray):
        raise _FieldError(path, f"must be a list of {noun}, got {_show(value)}")
    if len(value) < low:
        raise _FieldError(path, f"must hold at least {low} {noun}, got {len(value)}")
    if high is not None and len(value) > high:
        raise _FieldError(path, f"holds {len(value)} {noun}, more than the limit of {high} ({limit})")
    return list(value)


def _point(value: Any, path: str) -> tuple[float, float]:
    """Return a point [x, y] of finite numbers as floats."""
    x, y = _vector(value, path, 2, "[x, y]")
    return (x, y)


def _vector(value: Any, path: str, n: int, form: str) -> tuple[float, ...]:
    """Return a list of ``n`` finite numbers as floats (``form`` shows it, e.g. ``[x, y]``)."""
    if not isinstance(value, list | tuple | np.ndarray) or len(value) != n:
        raise _FieldError(path, f"must be {form}: a list of {n} finite numbers, got {_show(value)}")
    return tuple(_number(item, f"{path}[{i}]") for i, item in enumerate(value))


def _number(
    value: Any, path: str, *, low: float | None = None, low_open: bool = False, high: float | None = None
) -> float:
    """Return a finite number (never a bool) as a float, within ``low`` (excluded if ``low_open``) and ``high``."""
    ok = is_finite_real(value)
    if ok and low is not None:
        ok = float(value) > low if low_open else float(value) >= low
    if ok and high is not None:
        ok = float(value) <= high
    if not ok:
        bounds = [f"{'>' if low_open else '>='} {low:g}"] if low is not None else []
        bounds += [f"<= {high:g}"] if high is not None else []
        raise _FieldError(
            path, f"must be a finite number{' ' if bounds else ''}{' and '.join(bounds)}, got {_show(value)}"
        )
    return float(value)


def _integer(value: Any, path: str, *, low: int, high: int) -> int:
    """Return an integer in [low, high]; an integral float (10.0, which JSON Schema counts an integer) is one."""
    integral = isinstance(value, numbers.Integral) or (isinstance(value, float) and value.is_integer())
    if isinstance(value, bool) or not integral or not low <= value <= high:
        raise _FieldError(path, f"must be an integer from {low} to {high}, got {_show(value)}")
    return int(value)


def _flag(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise _FieldError(path, f"must be true or false, got {_show(value)}")
    return value


def _key(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _show(value: Any) -> str:
    """Return a short description of a value for an error message."""
    if isinstance(value, bool):
        return f"{str(value).lower()} (a bool)"
    if isinstance(value, numbers.Real):
        return repr(value) if isinstance(value, int) else repr(float(value))
    text = repr(value)
    text = text if len(text) <= 60 else text[:57] + "..."
    return text if isinstance(value, list | tuple | str) else f"{text} (a {type(value).__name__})"


# --- writing a scene back ---------------------------------------------------------------------------------------


def _floats(values: Any) -> list[float]:
    return [float(v) for v in values]


def _obstacle_to_mapping(obstacle: Obstacle) -> dict[str, Any]:
    content: dict[str, Any] = {"shape": {"polygon": [_floats(vertex) for vertex in obstacle.vertices]}}
    motion = obstacle.model
    if not isinstance(motion, WaypointMotion):
        content["position"] = _floats(obstacle.position)
    if isinstance(motion, StaticMotion):
        content["motion"] = {"type": "static"}
    elif isinstance(motion, LinearMotion):
        content["motion"] = {"type": "linear", "velocity": _floats(motion.velocity)}
    elif isinstance(motion, UnicycleMotion):
        content["motion"] = {
            "type": "unicycle",
            "speed": float(motion.speed),
            "heading": float(motion.heading),
            "turn_rate": float(motion.turn_rate),
            "bounce": bool(motion.bounce),
        }
    elif isinstance(motion, WaypointMotion):
        content["motion"] = {
            "type": "waypoints",
            "points": [_floats(point) for point in motion.points],
            "speed": float(motion.speed),
            "at_end": motion.at_end,
        }
    else:
        goals: dict[str, Any] = (
            {"goal": _floats(motion.goals[0])}
            if len(motion.goals) == 1
            else {"goals": [_floats(goal) for goal in motion.goals]}
        )
        content["motion"] = {"type": "crowd", **goals, "preferred_speed": float(motion.preferred_speed)}
    return content
