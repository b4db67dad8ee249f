"""Read a campaign's YAML with bounds: size, nesting, aliases, duplicate keys.

``yaml.safe_load`` builds no objects a file could abuse, but it still lets a small file cost a lot:
an 8-level alias bomb ("billion laughs", 1 kB) expands to 4e7 values that validation then walks
(87 s and 5.5 GB); ``[[[[...`` a million deep exhausts the composer's recursion; a duplicate key
silently keeps its last value. :func:`load_yaml` refuses all three in one line, naming the line.

It also reads ``1e-4`` and ``2.0e5`` as numbers (YAML 1.2; PyYAML's YAML 1.1 leaves an exponent
without a dot or a sign a string), so ``timestep: 1e-4`` is the number it looks like.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

#: A campaign file is a few kB; anything above this is refused unread.
MAX_BYTES = 1_000_000
#: Deepest nesting of mappings and lists, aliases expanded (a campaign needs about 6).
MAX_DEPTH = 20
#: Most alias uses (``*name``) in one file.
MAX_ALIASES = 100
#: Most values (scalars, lists, mappings) the file may expand to, aliases counted in full (a
#: campaign has about 100; a zipped sweep of 1000 points over 5 axes 5000).
MAX_NODES = 20_000

MERGE_TAG = "tag:yaml.org,2002:merge"
#: YAML 1.2 numbers with an exponent that YAML 1.1 (PyYAML) reads as strings: 1e-4, 2.0e5, .5E3.
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class YamlLimitError(yaml.YAMLError):
    """A YAML file that breaks one of the bounds above (the message is one line)."""


class BoundedLoader(yaml.SafeLoader):
    """A SafeLoader that counts what it composes and refuses duplicate keys.

    Each composed node's expanded size and depth are computed once; an alias reuses its
    anchor's node and adds that size to the running total, so a bomb is refused at the alias
    that first takes the total past MAX_NODES, after composing a few dozen nodes.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0
        self._total = 0  # values composed so far, aliases counted in full
        self._size: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded nodes, expanded depth)

    def compose_node(self, parent, index):
        mark = self.peek_event().start_mark
        alias = self.check_event(yaml.AliasEvent)
        if alias:
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _limit(mark, f"more than {MAX_ALIASES} aliases (*name)")
        elif self._depth >= MAX_DEPTH:
            raise _limit(mark, f"nested deeper than {MAX_DEPTH} levels")
        self._depth += 1
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if alias and id(node) not in self._size:  # its anchor is still being composed
            raise _limit(mark, "a recursive alias (an anchor used inside itself)")
        if not alias:
            self._measure(node, mark)
        self._total += self._size[id(node)][0] if alias else 1
        if self._total > MAX_NODES:
            raise _limit(mark, f"expands to more than {MAX_NODES:,} values (aliases counted in full)")
        return node

    def _measure(self, node: Node, mark) -> None:
        sizes = [self._size[id(c)] for c in _children(node)]
        count = 1 + sum(s[0] for s in sizes)
        depth = 1 + max((s[1] for s in sizes), default=0)
        if depth > MAX_DEPTH:
            raise _limit(mark, f"nested deeper than {MAX_DEPTH} levels once aliases are expanded")
        self._size[id(node)] = (count, depth)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=False)
                try:
                    first = seen.get(key)
                except TypeError:  # an unhashable key: the base constructor says so
                    continue
                if first is not None:
                    raise _limit(key_node.start_mark, f"duplicate key {key!r} (first given on line {first})")
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


BoundedLoader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789."))


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _limit(mark, what: str) -> YamlLimitError:
    return YamlLimitError(f"line {mark.line + 1}, column {mark.column + 1}: {what}")


def one_line(exc: yaml.YAMLError) -> str:
    """A PyYAML error as one line: 'line L, column C: problem (context)'."""
    if isinstance(exc, YamlLimitError) or not isinstance(exc, yaml.MarkedYAMLError):
        return " ".join(str(exc).split())
    mark = exc.problem_mark or exc.context_mark
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
    context = f" ({exc.context})" if exc.context else ""
    return f"{where}{exc.problem}{context}"


def read_text(path: Path) -> str:
    """The file's text, refused unread above MAX_BYTES (a FIFO or /dev/zero included)."""
    with open(path, "rb") as fh:
        data = fh.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise YamlLimitError(f"larger than {MAX_BYTES // 1_000_000} MB; a campaign file is a few kB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlLimitError(f"not UTF-8 text (byte {exc.start})") from None


def load_yaml(text: str) -> Any:
    """Parse one YAML document with :class:`BoundedLoader`; raise a yaml.YAMLError."""
    if len(text) > MAX_BYTES:
        raise YamlLimitError(f"larger than {MAX_BYTES // 1_000_000} MB; a campaign file is a few kB")
    loader = BoundedLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()
