"""The one YAML reader of the package: sidecars, strictly.

:func:`read_yaml` reads a file with :class:`StrictLoader`, a ``yaml.SafeLoader``
that refuses what would make a sidecar silently wrong or exhaust memory:

* a key given twice in one mapping (the last would win), naming the key and both lines;
* a key that is not a string (``1:``, ``null:``, ``yes:`` are read as numbers,
  nothing or booleans by YAML, never as names);
* aliases (``*name``) and merge keys (``<<``): an alias bomb expands a small file
  into billions of nodes; without aliases the size of the file bounds the work;
* nesting deeper than :data:`MAX_DEPTH`, and files larger than :data:`MAX_BYTES`.

It also reads ``1e3`` and ``1e-3`` as numbers, as YAML 1.2 does (PyYAML's YAML 1.1
rules read them as strings, so that ``duration: 1e3`` would not be a number).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import IO, Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode

from ..exceptions import DescriptionError

#: Largest file read [bytes]; a sidecar is a few kilobytes.
MAX_BYTES = 1 << 20
#: Deepest nesting of mappings and lists accepted.
MAX_DEPTH = 50

_KINDS = {bool: "booleans", int: "integers", float: "numbers", type(None): "null", list: "lists", dict: "mappings"}
_EXPONENT_FLOAT = re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class RefusedYAML(yaml.YAMLError):
    """YAML that parses, but that :class:`StrictLoader` refuses.

    Args:
        problem: What was refused, e.g. ``"duplicate key 'actuated'"``.
        mark: Where in the file (PyYAML's mark of the node).
        note: The rest of the message: why, and what to write instead.
    """

    def __init__(self, problem: str, mark: yaml.Mark, note: str = "") -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark
        self.note = note

    def __str__(self) -> str:
        return f"{self.problem} at line {self.problem_mark.line + 1}, column {self.problem_mark.column + 1}{self.note}"


class StrictLoader(yaml.SafeLoader):
    """A SafeLoader without aliases, merge keys, duplicate or non-string keys.

    Args:
        stream: The YAML text (or a file open for reading).
    """

    def __init__(self, stream: str | bytes | IO[str] | IO[bytes]) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        """PyYAML's node composition, refusing aliases and nesting deeper than :data:`MAX_DEPTH`.

        Raises:
            RefusedYAML: An alias, or too deep a nesting.
        """
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise RefusedYAML(f"alias *{event.anchor}", event.start_mark,
                              ": aliases are not accepted (they can expand without bound); write the value out")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise RefusedYAML(f"nesting deeper than {MAX_DEPTH} levels", self.peek_event().start_mark,
                                  " is not accepted")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Any, Any]:
        """PyYAML's mapping, refusing merge keys, keys that are not strings and duplicate keys.

        Raises:
            RefusedYAML: A merge key, a key that is not a string, or a key given twice
                (the message gives the line of the first).
        """
        if isinstance(node, MappingNode):
            first_lines = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise RefusedYAML("merge key <<", key_node.start_mark,
                                      ": merge keys are not accepted; write the keys out")
                key = self.construct_object(key_node, deep=True)
                if not isinstance(key, str):
                    kind = _KINDS.get(type(key), type(key).__name__)
                    written = key_node.value if isinstance(key_node, ScalarNode) else repr(key)
                    raise RefusedYAML(
                        f"key {written}", key_node.start_mark, f": keys are names, not {kind}; put it in quotes"
                    )
                if key in first_lines:
                    raise RefusedYAML(
                        f"duplicate key '{key}'", key_node.start_mark,
                        f" (first given at line {first_lines[key]}): a key may be given once per mapping",
                    )
                first_lines[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


for _first in "-+0123456789":
    StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, [_first])


def yaml_location(error: yaml.YAMLError) -> str:
    """' at line L, column C: problem (context at line L, column C)', on one line."""
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None)
    if mark is None or problem is None:
        return ": " + " ".join(str(error).split())
    text = f" at line {mark.line + 1}, column {mark.column + 1}: {problem}"
    context, context_mark = getattr(error, "context", None), getattr(error, "context_mark", None)
    if context:
        where = f" at line {context_mark.line + 1}, column {context_mark.column + 1}" if context_mark else ""
        text += f" ({context}{where})"
    return text


def _read_text(path: Path, what: str) -> str:
    try:
        with path.open("rb") as file:
            data = file.read(MAX_BYTES + 1)
    except OSError as error:
        raise DescriptionError(path, f"cannot read the {what}: {error.strerror}") from error
    if len(data) > MAX_BYTES:
        raise DescriptionError(path, f"the {what} is larger than {MAX_BYTES / 2**20:g} MiB; is it the right file?")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise DescriptionError(
            path, f"the {what} is not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})"
        ) from error


def read_yaml(path: Path, what: str = "sidecar") -> tuple[Any, str]:
    """Read a YAML file with :class:`StrictLoader`.

    Args:
        path: The file.
        what: What the file is, for messages ("sidecar").

    Returns:
        The content and the file's text.

    Raises:
        DescriptionError: The file cannot be read, is too large, is not UTF-8, is
            malformed YAML, or uses what :class:`StrictLoader` refuses (the message
            gives the line and column).
    """
    text = _read_text(path, what)
    try:
        content = yaml.load(text, Loader=StrictLoader)
    except RefusedYAML as error:
        raise DescriptionError(path, str(error)) from error
    except yaml.YAMLError as error:
        raise DescriptionError(path, f"malformed YAML{yaml_location(error)}") from error
    return content, text


def load_yaml_file(path: str | Path) -> Any:
    """The content of a YAML file read with :class:`StrictLoader` (for scripts)."""
    return read_yaml(Path(path))[0]
