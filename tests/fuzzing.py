"""A seeded mutator over the shipped input files and an in-process runner of the CLI.

Used by ``tests/test_fuzz.py`` (a short run in the suite) and ``benchmarks/fuzz.py`` (the
long run). A mutation takes a shipped YAML file's text and returns the bytes of a broken or
hostile variant: a value, a key, the YAML syntax or the raw bytes changed in one kind of way
(:data:`KINDS`). :class:`Workspace` writes it where the CLI finds what the file refers to,
and :func:`answer` runs one command on it and tells whether it was answered cleanly: exit 0,
2 or 3, and for 2 one line that names the file.
"""

from __future__ import annotations

import contextlib
import copy
import io
import random
import shutil
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from action_templates.cli import main
from action_templates.paths import PROJECT_ROOT, SOILS_DIR, WORLDS_DIR
from action_templates.templates.registry import TEMPLATES_DIR

Path_ = tuple[str | int, ...]
SENTINEL = "FUZZ_SENTINEL_VALUE"
KEY_SENTINEL = "FUZZ_SENTINEL_KEY"
#: The shipped files the mutations start from, by family.
FAMILIES: dict[str, list[Path]] = {
    "layout": sorted(WORLDS_DIR.glob("*.yaml")),
    "template": sorted(TEMPLATES_DIR.rglob("*.yaml")),
    "soil": sorted(SOILS_DIR.glob("*.yaml")),
}
#: Fields whose value is a name or a path the code looks up.
PATH_FIELDS = (
    "soil",
    "profile",
    "ensemble",
    "urdf",
    "templates",
    "model",
    "object",
    "from",
    "dem",
    "rocks",
)


def _walk(data: Any, path: Path_ = ()) -> Iterator[tuple[Path_, Any]]:
    """Yield the path and value of every node below the root (mapping values, items)."""
    if isinstance(data, dict):
        items: Sequence[tuple[str | int, Any]] = list(data.items())
    elif isinstance(data, list):
        items = list(enumerate(data))
    else:
        return
    for key, value in items:
        yield (*path, key), value
        yield from _walk(value, (*path, key))


def _get(data: Any, path: Path_) -> Any:
    for part in path:
        data = data[part]
    return data


def _set(data: Any, path: Path_, value: Any) -> None:
    _get(data, path[:-1])[path[-1]] = value


def _dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=1_000_000)


def _pick(rng: random.Random, data: Any, want: Callable[[Path_, Any], bool]) -> Path_ | None:
    """Return a random node path for which ``want(path, value)`` holds, or None."""
    paths = [p for p, v in _walk(data) if want(p, v)]
    return rng.choice(paths) if paths else None


def _is_number(_: Path_, value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _any(_: Path_, __: Any) -> bool:
    return True


def _replace_value(rng: random.Random, data: Any, value: Any, want=_any) -> str:
    """Return the document with one node (wanted, else any) set to ``value``, dumped."""
    data = copy.deepcopy(data)
    path = _pick(rng, data, want) or _pick(rng, data, _any)
    if path is None:
        return _dump(value)
    _set(data, path, value)
    return _dump(data)


def _raw_value(rng: random.Random, data: Any, snippet: str, want=_any) -> str:
    """Return the document with one node replaced by the raw YAML ``snippet``."""
    text = _replace_value(rng, data, SENTINEL, want)
    return text.replace(SENTINEL, snippet, 1)


def _raw_key(rng: random.Random, data: Any, snippet: str) -> str:
    """Return the document with one mapping key replaced by the raw YAML ``snippet``."""
    text = _replace_key(rng, data, KEY_SENTINEL)
    return text.replace(KEY_SENTINEL, snippet, 1)


def _replace_key(rng: random.Random, data: Any, key: Any) -> str:
    """Return the document with one mapping key (and its value) given the key ``key``."""
    data = copy.deepcopy(data)
    mappings = [() if isinstance(data, dict) else None]
    mappings += [p for p, v in _walk(data) if isinstance(v, dict) and v]
    path = rng.choice([p for p in mappings if p is not None])
    mapping = _get(data, path)
    old = rng.choice(list(mapping))
    rebuilt = {(key if k == old else k): v for k, v in mapping.items()}
    if path:
        _set(data, path, rebuilt)
    else:
        data = rebuilt
    return _dump(data)


def _text_line(rng: random.Random, text: str, change: Callable[[str], str]) -> str:
    lines = text.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    lines[i] = change(lines[i])
    return "".join(lines)


def _billion_laughs(depth: int = 9) -> str:
    parts = ["&l0 [x, x, x, x, x, x, x, x, x]"]
    parts += [f"&l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, depth)]
    return "[" + ", ".join(parts) + "]"


Mutator = Callable[[random.Random, str, Any, str], str | bytes]


def _value_kinds() -> dict[str, Mutator]:
    numbers = _is_number

    def strings(_: Path_, v: Any) -> bool:
        return isinstance(v, str)

    def names(p: Path_, v: Any) -> bool:
        return isinstance(v, str) and (
            bool(p) and (p[-1] in (*PATH_FIELDS, "name") or (len(p) > 1 and p[-2] in PATH_FIELDS))
        )

    def lists(_: Path_, v: Any) -> bool:
        return isinstance(v, list | dict)

    def scalars(_: Path_, v: Any) -> bool:
        return not isinstance(v, list | dict)

    def literals(p: Path_, v: Any) -> bool:
        return isinstance(v, str) and "(" in v

    return {
        "nan": lambda r, t, d, f: _replace_value(r, d, float("nan"), numbers),
        "inf": lambda r, t, d, f: _replace_value(r, d, r.choice([1, -1]) * float("inf"), numbers),
        "float_overflow": lambda r, t, d, f: _raw_value(r, d, "1.0e+400", numbers),
        "huge_int": lambda r, t, d, f: _raw_value(r, d, "9" * r.choice([20, 400, 5000]), numbers),
        "extreme_number": lambda r, t, d, f: _replace_value(
            r, d, r.choice([0, -1, -0.5, 1e-300, 1e9, 1e15, -1e12, 10**18, 2**63]), numbers
        ),
        "scalar_for_list": lambda r, t, d, f: _replace_value(
            r, d, r.choice([1.5, 3, "x", True]), lists
        ),
        "mapping_for_value": lambda r, t, d, f: _replace_value(r, d, {"a": [1, {"b": 2}]}),
        "list_for_value": lambda r, t, d, f: _replace_value(r, d, [1, "x"], scalars),
        "type_swap": lambda r, t, d, f: _replace_value(
            r, d, r.choice([None, True, False, "12", 7, 0.5, "", [], {}])
        ),
        "delete_field": _delete_field,
        "unknown_field": lambda r, t, d, f: _add_field(r, d),
        "deep_nesting": lambda r, t, d, f: _raw_value(
            r, d, r.choice(["[" * 3000 + "]" * 3000, "{a: " * 2000 + "1" + "}" * 2000])
        ),
        "billion_laughs": lambda r, t, d, f: _raw_value(r, d, _billion_laughs()),
        "recursive_alias": lambda r, t, d, f: _raw_value(
            r, d, r.choice(["&r [*r]", "&r {a: *r}", "&r [1, [2, *r]]"])
        ),
        "bad_std_tag": lambda r, t, d, f: _raw_value(
            r,
            d,
            r.choice(
                [
                    "!!int abc",
                    "!!bool maybe",
                    "!!timestamp x",
                    "!!float abc",
                    "!!binary '~~~'",
                    "!!null x",
                    "!!map [1]",
                    "!!seq {a: 1}",
                    "!!timestamp 2027-13-45",
                ]
            ),
        ),
        "good_std_tag": lambda r, t, d, f: _raw_value(
            r,
            d,
            r.choice(
                ["!!timestamp 2027-03-01", "!!binary aGVsbG8=", "!!set {a, b}", "!!omap [a: 1]"]
            ),
        ),
        "unknown_tag": lambda r, t, d, f: _raw_value(
            r,
            d,
            r.choice(
                ["!foo bar", "!!python/object:os.system x", "!!python/name:os.system ''", "!x 1"]
            ),
        ),
        "list_key": lambda r, t, d, f: _raw_key(r, d, r.choice(["[a, b]", "{a: 1}", "? [a]\n"])),
        "odd_key": lambda r, t, d, f: _replace_key(r, d, r.choice([1, None, True, 2.5, "", " "])),
        "multiline_key": lambda r, t, d, f: _replace_key(r, d, "name\nsecond line"),
        "control_chars": lambda r, t, d, f: _replace_value(
            r, d, r.choice(["a\x00b", "\x1b[31mred", "x\u202ey", "tab\there", "bell\x07"]), strings
        ),
        "long_string": lambda r, t, d, f: _replace_value(
            r, d, "x" * r.choice([300, 5000, 200_000]), strings
        ),
        "long_name": lambda r, t, d, f: _replace_value(
            r, d, r.choice(["a" * 5000, "a" * 300 + ".yaml", "/".join(["d"] * 2000)]), names
        ),
        "nul_in_path": lambda r, t, d, f: _replace_value(
            r, d, r.choice(["soil\x00.yaml", "a\x00b"]), names
        ),
        "foreign_path": lambda r, t, d, f: _replace_value(r, d, r.choice(_foreign_paths()), names),
        "spaces_in_literal": lambda r, t, d, f: _replace_value(
            r,
            d,
            r.choice(["a(" + " " * 4000, "a(" + " " * 4000 + "b", "not" + " " * 4000 + "a(b"]),
            literals,
        ),
        "resource_demand": lambda r, t, d, f: _resource_demand(r, d, f),
        "type_cycle": lambda r, t, d, f: _type_cycle(r, d),
    }


def _foreign_paths() -> list[str]:
    return [
        str(PROJECT_ROOT / "templates" / "vocabulary.yaml"),
        str(WORLDS_DIR / "apollo14_ase.yaml"),
        str(PROJECT_ROOT / "pyproject.toml"),
        "/etc/passwd",
        "/dev/zero",
        "/proc/self/status",
        str(PROJECT_ROOT),
        "../" * 10 + "etc/hostname",
    ]


def _delete_field(rng: random.Random, text: str, data: Any, family: str) -> str:
    data = copy.deepcopy(data)
    path = _pick(rng, data, lambda p, v: True)
    if path is None:
        return ""
    parent = _get(data, path[:-1])
    del parent[path[-1]]
    return _dump(data)


def _add_field(rng: random.Random, data: Any) -> str:
    data = copy.deepcopy(data)
    mappings = [p for p, v in _walk(data) if isinstance(v, dict)]
    target = _get(data, rng.choice(mappings)) if mappings and rng.random() < 0.7 else data
    if isinstance(target, dict):
        target[rng.choice(["bogus", "Name", "name ", "x" * 200])] = 1
    return _dump(data)


def _resource_demand(rng: random.Random, data: Any, family: str) -> str:
    """Return a well-formed document asking for much work: a huge terrain, many features."""
    data = copy.deepcopy(data)
    if family != "layout":
        return _replace_value(rng, data, rng.choice([10**6, 10**9, 1e12]), _is_number)
    terrain = data["world"]["terrain"]
    choice = rng.randrange(6)
    if choice == 0:
        terrain["size_m"] = [rng.choice([1e4, 1e5, 1e7]), rng.choice([1e4, 1e6])]
    elif choice == 1:
        terrain["resolution_m"] = rng.choice([1e-3, 1e-5, 1e-9])
    elif choice == 2:
        terrain[rng.choice(["rocks", "craters"])] = rng.choice([10**5, 10**7, 10**12])
    elif choice == 3:
        count = rng.choice([2000, 50_000])
        data["receivers"] = [
            {"name": f"R{i}", "position": [0.5 + (i % 50) * 0.01, 0.5]} for i in range(count)
        ]
    elif choice == 4:
        data.setdefault("survey", {})["shot_spacing_m"] = rng.choice([1e-6, 1e-3])
        data["survey"]["regolith"] = {"v1_m_s": 100, "v2_m_s": 300, "thickness_m": 8}
    else:
        rock = {"center": [0.0, 0.0], "radius_m": 0.01}
        terrain["rocks"] = [rock] * rng.choice([10**4, 10**5])
    return _dump(data)


def _type_cycle(rng: random.Random, data: Any) -> str:
    data = copy.deepcopy(data)
    types = data.get("types") if isinstance(data, dict) else None
    if not isinstance(types, dict) or not types:
        return _dump({"kind": "vocabulary", "types": {"a": "b", "b": "a"}})
    name = rng.choice(list(types))
    types[name] = rng.choice([name, *types])
    if rng.random() < 0.5:
        types["loop_a"], types["loop_b"] = "loop_b", "loop_a"
    return _dump(data)


def _byte_kinds() -> dict[str, Mutator]:
    def non_utf8(r: random.Random, t: str, d: Any, f: str) -> bytes:
        raw = t.encode()
        i = r.randrange(len(raw))
        return raw[:i] + r.choice([b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xfe\xff"]) + raw[i:]

    def raw_control(r: random.Random, t: str, d: Any, f: str) -> str:
        return _text_line(r, t, lambda line: line[:-1] + r.choice(["\x00", "\x1b", "\x7f"]) + "\n")

    def truncate(r: random.Random, t: str, d: Any, f: str) -> str:
        return t[: r.randrange(len(t))]

    def byte_flip(r: random.Random, t: str, d: Any, f: str) -> bytes:
        raw = bytearray(t.encode())
        for _ in range(r.randint(1, 4)):
            raw[r.randrange(len(raw))] = r.randrange(256)
        return bytes(raw)

    def duplicate_line(r: random.Random, t: str, d: Any, f: str) -> str:
        return _text_line(r, t, lambda line: line + line)

    def whole_document(r: random.Random, t: str, d: Any, f: str) -> str:
        return r.choice(["", "   \n", "---\n---\n", "[1, 2]\n", "42\n", "~\n", "a: 1\n--- b\n"])

    return {
        "non_utf8": non_utf8,
        "raw_control": raw_control,
        "truncate": truncate,
        "byte_flip": byte_flip,
        "duplicate_line": duplicate_line,
        "whole_document": whole_document,
    }


KINDS: dict[str, Mutator] = {**_value_kinds(), **_byte_kinds()}
#: Kinds that only mean something for some families.
ONLY = {"type_cycle": ("template",), "spaces_in_literal": ("layout", "template")}


def kinds_for(family: str) -> list[str]:
    """Return the mutation kinds that apply to files of ``family``."""
    return [k for k in KINDS if family in ONLY.get(k, (family,))]


def mutate(source: Path, kind: str, rng: random.Random, family: str) -> bytes:
    """Return the bytes of one mutation of kind ``kind`` of the shipped file ``source``."""
    text = source.read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    if kind == "type_cycle" and not (isinstance(data, dict) and data.get("kind") == "vocabulary"):
        source = TEMPLATES_DIR / "vocabulary.yaml"
        text = source.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
    result = KINDS[kind](rng, text, data, family)
    return result if isinstance(result, bytes) else result.encode("utf-8", "surrogatepass")


class Workspace:
    """A folder where mutated files are written next to what they refer to.

    Templates are a copy of ``templates/`` (a class lists its template files relative to
    itself); soils sit beside a link to the shipped ``soils/profiles``.
    """

    def __init__(self, root: Path) -> None:
        self.root = root
        self.templates = root / "templates"
        shutil.copytree(TEMPLATES_DIR, self.templates)
        self.soils = root / "soils"
        self.soils.mkdir()
        (self.soils / "profiles").symlink_to(SOILS_DIR / "profiles")
        self.worlds = root / "worlds"
        self.worlds.mkdir()

    def write(self, family: str, source: Path, content: bytes) -> Path:
        """Write ``content`` as the mutated copy of ``source``; return its path."""
        if family == "template":
            path = self.templates / source.relative_to(TEMPLATES_DIR)
        else:
            path = (self.soils if family == "soil" else self.worlds) / source.name
        path.write_bytes(content)
        return path

    def restore(self, family: str, source: Path) -> None:
        """Put the shipped file back (templates only: the others are written afresh)."""
        if family == "template":
            shutil.copyfile(source, self.templates / source.relative_to(TEMPLATES_DIR))


def command(family: str, path: Path) -> list[str]:
    """Return the CLI arguments that load the mutated file ``path`` of ``family``."""
    if family == "layout":
        return ["plan", str(path)]
    if family == "template":
        return ["templates", "validate", str(path)]
    return ["soil", "predict", "--soil", str(path)]


@dataclass(frozen=True)
class Answer:
    """What the CLI did with one input: exit status, its error output, and the verdict."""

    status: int
    stderr: str
    clean: bool
    traceback: bool


def answer(argv: list[str], path: Path) -> Answer:
    """Run ``action-templates ARGV`` in this process; judge whether it answered cleanly."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else 2
    text = err.getvalue()
    lines = [line for line in text.splitlines() if line.strip()]
    traceback = "Traceback (most recent call last)" in text or status == 4
    if status == 2:
        clean = len(lines) == 1 and lines[0].startswith(str(path)) and len(lines[0]) <= 1000
    else:
        clean = status in (0, 3) and not traceback
    return Answer(status, text, clean, traceback)
