"""Safe YAML loading that remembers where every value came from, so errors can say file:line:column.

Only ``yaml.SafeLoader`` constructs scalars; mappings and sequences are built here so that duplicate keys are
rejected (PyYAML silently keeps the last one, which would hide a typo in a procedure).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError, InputProblem

Path_ = tuple  # a JSON path: tuple of str keys and int indices

MAX_FILE_BYTES = 4 * 1024 * 1024  # procedures and cockpits are small; refuse anything that is clearly not one


@dataclass
class YamlDoc:
    file: str
    data: Any
    marks: dict[tuple, tuple[int, int]] = field(default_factory=dict)  # path -> (line, column), 1-based
    key_marks: dict[tuple, tuple[int, int]] = field(default_factory=dict)  # path -> position of its key

    def where(self, path: tuple, *, key: bool = False) -> tuple[int, int]:
        """Position of the value at ``path`` (or of its key), falling back to the nearest known parent."""
        p = tuple(path)
        table = self.key_marks if key else self.marks
        while p:
            if p in table:
                return table[p]
            if p in self.marks:
                return self.marks[p]
            p = p[:-1]
        return self.marks.get((), (1, 1))

    def problem(self, path: tuple, message: str, *, key: bool = False) -> InputProblem:
        line, col = self.where(path, key=key)
        return InputProblem(self.file, line, col, format_path(path), message)


def format_path(path: tuple) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(document)"


def load_yaml(path: str | Path, *, display: str | None = None) -> YamlDoc:
    """Read and parse a YAML file; raise InputError (one line, with position) on any problem."""
    name = display or str(path)
    p = Path(path)
    if not p.exists():
        raise InputError(InputProblem(name, 0, 0, "(file)", "file not found"))
    if p.is_dir():
        raise InputError(InputProblem(name, 0, 0, "(file)", "is a directory, expected a YAML file"))
    raw = p.read_bytes()
    if len(raw) > MAX_FILE_BYTES:
        raise InputError(InputProblem(name, 0, 0, "(file)", f"file is {len(raw)} bytes, larger than any procedure"))
    return parse_yaml(raw, name)


def parse_yaml(raw: bytes | str, name: str) -> YamlDoc:
    if isinstance(raw, bytes):
        if b"\x00" in raw:
            raise InputError(InputProblem(name, 0, 0, "(file)", "binary data, not a YAML text file"))
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = raw[: exc.start].count(b"\n") + 1
            raise InputError(InputProblem(name, line, 0, "(file)", "not valid UTF-8 text")) from None
    else:
        text = raw
    try:
        loader = yaml.SafeLoader(text)  # the reader rejects control characters already here
    except yaml.reader.ReaderError as exc:
        line = text[: exc.position].count("\n") + 1
        raise InputError(InputProblem(name, line, 0, "(file)", f"not a YAML text file: {exc.reason}")) from None
    try:
        node = loader.get_single_node()
        doc = YamlDoc(name, None)
        if node is None:
            raise InputError(InputProblem(name, 1, 1, "(document)", "file is empty"))
        doc.data = _build(loader, node, (), doc)
        return doc
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        what = (exc.problem or exc.context or "invalid YAML").strip()
        raise InputError(InputProblem(name, line, col, "(yaml)", f"YAML syntax error: {what}")) from None
    except yaml.reader.ReaderError as exc:
        line = text[: exc.position].count("\n") + 1
        raise InputError(InputProblem(name, line, 0, "(file)", f"not a YAML text file: {exc.reason}")) from None
    except yaml.YAMLError as exc:
        raise InputError(InputProblem(name, 0, 0, "(yaml)", f"YAML error: {exc}")) from None
    except RecursionError:
        raise InputError(InputProblem(name, 0, 0, "(yaml)", "nesting too deep")) from None
    finally:
        loader.dispose()


def _build(loader: yaml.SafeLoader, node: yaml.Node, path: tuple, doc: YamlDoc) -> Any:
    doc.marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool)) or key is None:
                raise InputError(doc.problem(path, "mapping keys must be plain strings"))
            key = str(key)
            child = path + (key,)
            doc.key_marks[child] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            if key in out:
                raise InputError(doc.problem(child, f"duplicate key '{key}'", key=True))
            out[key] = _build(loader, value_node, child, doc)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(loader, item, path + (i,), doc) for i, item in enumerate(node.value)]
    value = loader.construct_object(node, deep=True)
    # Dates and binary blobs have no place in a procedure; keep them as the text the user wrote.
    if not isinstance(value, (str, int, float, bool, type(None))):
        value = str(node.value)
    return value
