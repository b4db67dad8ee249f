"""Campaigns: a YAML file of one scene plus optional sweep axes, expanded into runs.

Each run is one state point (signac-style): a folder named readably plus a short hash of its
resolved parameters, with those parameters stored beside the results. Runs that share a fill
specification share one packing run, as in the paper (one poured packing, many wall moves).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from granwall.model import yamlsafe
from granwall.model.budget import budget_problems
from granwall.model.schema import Scene, split_protocol

#: The most state points (runs) one campaign's sweep may expand to.
MAX_STATE_POINTS = 1000


class CampaignError(ValueError):
    """A campaign file that cannot run: the message names the field, the value and what is allowed."""


class Sweep(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    mode: Literal["product", "zip"] = "product"
    axes: dict[str, list[Any]] = Field(..., min_length=1)

    @field_validator("axes")
    @classmethod
    def _non_empty(cls, axes):
        for path, values in axes.items():
            if not values:
                raise ValueError(f"sweep axis '{path}' has no values")
        return axes


class CampaignFile(BaseModel):
    """The top level of a campaign YAML: a name, the scene's fields, and an optional sweep."""

    model_config = ConfigDict(extra="allow", frozen=True)
    name: str = Field(..., pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
    description: str = Field("", max_length=10_000)
    sweep: Sweep | None = None


#: Longest run name (bytes) a folder name keeps; the rest is cut (``~`` marks the cut).
MAX_NAME = 120


@dataclass(frozen=True)
class StatePoint:
    """One state point: its scene, its folder name and the packing it starts from."""

    name: str
    scene: Scene
    hash: str
    packing_hash: str
    overrides: dict

    @property
    def folder(self) -> str:
        """``<name>-<hash>``; a name longer than MAX_NAME characters is cut there (the hash, which
        names the state point, stays whole: no two runs share a folder, and the file system's
        255-byte limit on a name is never reached)."""
        name = self.name if len(self.name.encode()) <= MAX_NAME else self.name.encode()[:MAX_NAME].decode(
            errors="ignore").rstrip("_.-") + "~"
        return f"{name}-{self.hash}"

    @property
    def packing_folder(self) -> str:
        return f"packing-{self.packing_hash}"

    @property
    def packing_scene(self) -> Scene:
        """The scene of the shared packing: the protocol up to the first wall movement (so the
        packing's deck and identity are the same for every motion that starts from it)."""
        return self.scene.model_copy(update={"protocol": split_protocol(self.scene)[0]})

    @property
    def has_motion(self) -> bool:
        return bool(split_protocol(self.scene)[1])


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    runs: list[StatePoint]
    source: dict

    def packings(self) -> dict[str, StatePoint]:
        """One representative run per distinct packing hash (its fill and settle)."""
        return {r.packing_hash: r for r in reversed(self.runs)}

    def packing_axes(self) -> dict[str, bool]:
        """Each sweep axis -> whether its values pour different packings (True: the axis sets a
        field of the fill, settle, grains, contacts, container, base, seed or time step)."""
        axes = list(self.runs[0].overrides) if self.runs else []
        out = {}
        for axis in axes:
            groups: dict = {}
            for r in self.runs:
                rest = json.dumps({k: v for k, v in r.overrides.items() if k != axis}, sort_keys=True, default=str)
                groups.setdefault(rest, set()).add(r.packing_hash)
            out[axis] = any(len(h) > 1 for h in groups.values())
        return out

    def packing_label(self, packing_hash: str) -> str:
        """What sets this packing apart from the campaign's others: the packing axes' values
        ('container.radius=5.0, seed=11'); '' when the campaign pours one packing."""
        axes = [a for a, pours in self.packing_axes().items() if pours]
        run = self.packings().get(packing_hash)
        return "" if run is None or len(self.packings()) < 2 else ", ".join(
            f"{a}={run.overrides[a]!r}" for a in axes)


def digest(data: Any, length: int = 10) -> str:
    """A short stable hash of JSON-able ``data`` (or of a string)."""
    text = data if isinstance(data, str) else json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def state_point(scene: Scene) -> dict:
    """The parameters that name a run: every field that differs from its default (so a new
    schema field with a default re-keys nothing), protocol stages always by their kind. What
    a default means is caught by the run's identity (the rendered deck), not by its name."""
    dump = scene.model_dump(mode="json", exclude_defaults=True)
    full = scene.model_dump(mode="json")
    dump["protocol"] = [{"stage": s["stage"]} | d for s, d in zip(full["protocol"], dump.get("protocol") or
                                                                   [{} for _ in full["protocol"]])]
    return dump


def identity_params(scene: Scene) -> dict:
    """The resolved parameters that enter a run's identity: every field, defaults included, but
    the protocol fields marked inert (schema.INERT) at their defaults, so that adding such a field
    makes no finished run stale."""
    full = scene.model_dump(mode="json")
    for stage, spec in zip(full["protocol"], scene.protocol):
        for name, info in type(spec).model_fields.items():
            if (info.json_schema_extra or {}).get("inert") and getattr(spec, name) == info.default:
                stage.pop(name, None)
    return full


def packing_key(scene: Scene) -> dict:
    """Everything that determines the original packing (not the wall movement)."""
    dump = state_point(scene)
    n_packing = len(split_protocol(scene)[0])
    dump["protocol"] = dump["protocol"][:n_packing]
    dump["observe"] = {k: v for k, v in (dump.get("observe") or {}).items() if k != "checkpoint_every"}
    return dump


def format_errors(err: ValidationError, source: str, prefix: str = "") -> str:
    """One line per problem: where, what value, what is allowed."""
    lines = [f"{source}: invalid campaign ({err.error_count()} problem{'s' * (err.error_count() > 1)})"]
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"] if not str(p).startswith("function-after"))
        loc = ".".join(filter(None, [prefix, loc])) or "scene"
        msg = e["msg"].removeprefix("Value error, ")
        # a whole-scene check names its field and value in the message itself
        value = "" if e["type"] in ("missing", "value_error") and isinstance(e["input"], dict) else f" (got {_short_repr(e['input'])})"
        if e["type"] in ("int_type", "float_type") and isinstance(e["input"], (bool, str)):
            kind = "an integer" if e["type"] == "int_type" else "a number"
            msg = f"must be {kind}, not {'true/false' if isinstance(e['input'], bool) else 'a string'}"
        if e["type"] in _BOUND_ERRORS and _unit(e["loc"]):
            msg += f" {_unit(e['loc'])}"
        if e["type"] == "extra_forbidden":
            msg, value = "unknown key", ""
            allowed = _allowed_keys(Scene, [p for p in e["loc"][:-1] if not isinstance(p, int)])
            if allowed:
                msg += "; allowed: " + ", ".join(allowed)
        lines.append(f"  - {loc}: {msg}{value}")
    return "\n".join(lines)


def _short_repr(value: Any, width: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 5] + " ...)"


def format_problems(problems: list[tuple[str, str]], source: str, prefix: str = "") -> str:
    """The same lines as :func:`format_errors`, for (field, message) pairs."""
    lines = [f"{source}: invalid campaign ({len(problems)} problem{'s' * (len(problems) > 1)})"]
    lines += [f"  - {'.'.join(filter(None, [prefix, loc]))}: {msg}" for loc, msg in problems]
    return "\n".join(lines)


#: pydantic's bound errors, whose message gains the field's unit: "less than or equal to 1000 d".
_BOUND_ERRORS = ("less_than", "less_than_equal", "greater_than", "greater_than_equal")


def _unit(loc: tuple) -> str:
    """The unit a field's description gives, "side wall radius R (d)" -> "d"; "" if none."""
    *parents, name = [p for p in loc if not isinstance(p, int) and not str(p).startswith("function-after")]
    model = _model_at(Scene, parents)
    field = model.model_fields.get(name) if model else None
    found = re.search(r"\(([^()]+)\)(?:[;:]|$)", (field.description or "") if field else "")
    return found.group(1) if found else ""


def _allowed_keys(model: type[BaseModel], loc: list) -> list[str]:
    """Field names of the model that ``loc`` points into (protocol stages by their kind)."""
    found = _model_at(model, loc)
    return list(found.model_fields) if found else []


def _model_at(model: type[BaseModel], loc: list) -> type[BaseModel] | None:
    """The model that ``loc`` points into (protocol stages by their kind), or None."""
    from granwall.model import schema

    stages = {"fill": schema.Fill, "settle": schema.Settle, "move_wall": schema.MoveWall, "relax": schema.Relax}
    for key in loc:
        if key in stages or key == "protocol":
            model = stages.get(key, model)
            continue
        field = model.model_fields.get(key)
        inner = [a for a in getattr(field.annotation, "__args__", (field.annotation,)) if isinstance(a, type)
                 and issubclass(a, BaseModel)] if field else []
        if not inner:
            return None
        model = inner[0]
    return model


def load(path: str | Path) -> Campaign:
    """Read, validate and expand a campaign file; raise CampaignError before anything runs."""
    path = Path(path)
    try:
        raw = yamlsafe.load_yaml(yamlsafe.read_text(path))
    except FileNotFoundError:
        raise CampaignError(f"{path}: no such campaign file") from None
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the campaign file: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise CampaignError(f"{path}: not valid YAML: {yamlsafe.one_line(exc)}") from None
    return from_dict(raw, source=str(path))


def from_dict(raw: Any, source: str = "<campaign>") -> Campaign:
    if not isinstance(raw, dict):
        raise CampaignError(f"{source}: the top level must be a mapping with 'name' and scene fields")
    try:
        top = CampaignFile.model_validate({k: raw[k] for k in ("name", "description", "sweep") if k in raw})
    except ValidationError as err:
        raise CampaignError(format_errors(err, source)) from None
    scene_raw = {k: v for k, v in raw.items() if k not in ("name", "description", "sweep")}
    base = _validate_scene(scene_raw, source)
    points = expand(top.sweep, source) if top.sweep else [{}]
    runs = [_make_run(top.name, base, point, source) for point in points]
    if len({r.folder for r in runs}) != len(runs):
        raise CampaignError(f"{source}: sweep produces duplicate runs (the same parameters twice)")
    return Campaign(top.name, top.description, runs, raw)


def expand(sweep: Sweep, source: str) -> list[dict]:
    """The sweep's state points: {axis path: value} dicts, as a product or zipped."""
    paths, values = list(sweep.axes), list(sweep.axes.values())
    _check_sweep_size(sweep, source)
    if sweep.mode == "zip":
        lengths = {len(v) for v in values}
        if len(lengths) > 1:
            raise CampaignError(f"{source}: sweep.mode 'zip' needs axes of equal length (got "
                                + ", ".join(f"{p}: {len(v)}" for p, v in sweep.axes.items()) + ")")
        combos = zip(*values)
    else:
        combos = itertools.product(*values)
    return [dict(zip(paths, combo)) for combo in combos]


def _check_sweep_size(sweep: Sweep, source: str) -> None:
    """Refuse a sweep of more than MAX_STATE_POINTS runs from its axes' lengths, before expanding it."""
    lengths = [len(v) for v in sweep.axes.values()]
    points = math.prod(lengths) if sweep.mode == "product" else max(lengths)
    if points > MAX_STATE_POINTS:
        shape = " x ".join(map(str, lengths)) if sweep.mode == "product" else f"zip of {max(lengths)}"
        raise CampaignError(f"{source}: sweep has {points:,} state points ({shape}); at most "
                            f"{MAX_STATE_POINTS:,} per campaign: split it into several campaigns")


def _validate_scene(data: dict, source: str, prefix: str = "") -> Scene:
    """The scene of ``data``, its fields and its budget (steps, output, memory) checked."""
    try:
        scene = Scene.model_validate(data)
    except ValidationError as err:
        raise CampaignError(format_errors(err, source, prefix)) from None
    problems = budget_problems(scene)
    if problems:
        raise CampaignError(format_problems(problems, source, prefix))
    return scene


def _make_run(campaign: str, base: Scene, point: dict, source: str) -> StatePoint:
    data = base.model_dump(mode="json")
    for path, value in point.items():
        _set_path(data, path, value, source)
    where = ", ".join(f"{p}={v!r}" for p, v in point.items())
    scene = _validate_scene(data, f"{source} (sweep point {where})") if point else base
    name = "_".join([campaign] + [_short(p, v) for p, v in point.items()])
    return StatePoint(name, scene, digest(state_point(scene)), digest(packing_key(scene)), dict(point))


def _set_path(data: dict, path: str, value: Any, source: str) -> None:
    """Set ``data[a][b]...`` for the dotted ``path``; protocol stages by kind or by index."""
    keys = path.split(".")
    node: Any = data
    for i, key in enumerate(keys[:-1]):
        node = _child(node, key, path, source)
    last = keys[-1]
    if not isinstance(node, dict) or last not in node:
        names = ", ".join(k for k in node if k != "stage") if isinstance(node, dict) else ""
        raise CampaignError(f"{source}: sweep axis '{path}': no field '{last}' there"
                            + (f"; fields there: {names}" if names else ""))
    node[last] = value
    if node.get("stage") == "move_wall" and last in ("time", "distance"):
        node["distance" if last == "time" else "time"] = None  # one of time / distance


def _child(node: Any, key: str, path: str, source: str) -> Any:
    if isinstance(node, list):
        if key.isdigit() and int(key) < len(node):
            return node[int(key)]
        for item in node:
            if isinstance(item, dict) and item.get("stage") == key:
                return item
        stages = ", ".join(str(i.get("stage")) for i in node if isinstance(i, dict))
        raise CampaignError(f"{source}: sweep axis '{path}': no protocol stage '{key}'; stages: {stages} "
                            "(or their index)")
    if isinstance(node, dict) and isinstance(node.get(key), (dict, list)):
        return node[key]
    sections = [k for k, v in node.items() if isinstance(v, (dict, list))] if isinstance(node, dict) else []
    raise CampaignError(f"{source}: sweep axis '{path}': '{key}' is not a section of the scene"
                        + (f"; sections there: {', '.join(sections)}" if sections else ""))


_SHORT = {"wall_velocity": "v", "time": "t", "distance": "dz", "count": "N", "radius": "R", "timestep": "dt"}


def _short(path: str, value: Any) -> str:
    key = path.split(".")[-1]
    text = f"{value:+g}" if key == "wall_velocity" else (f"{value:g}" if isinstance(value, float) else str(value))
    text = "default" if value is None else text
    return re.sub(r"[^A-Za-z0-9.+-]", "", f"{_SHORT.get(key, key)}{text}")
