"""Every scene key, written from the schema's own field docstrings: ``docs/scenes.md`` is this
module's output (``python -m fishway scene-keys``), so the page cannot drift from the code."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
import types
import typing

from ._scene import Scene

HEADER = """# Scene keys

Every key a scene file (TOML) can hold, from the docstrings of the schema (`fishway/_scene.py`);
written by `python -m fishway scene-keys > docs/scenes.md` and checked by the tests.  An unknown key,
a wrong type or an impossible value is refused with one line naming the key.  A table whose fields
are all optional is declared by its presence (`[effects.viscosity]`); an absent effect is never
built.  Lengths in m, times in s, densities in kg/m^3, viscosities in m^2/s.
"""


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass (the string literal that follows it)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:] + [None], strict=True):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(after, ast.Expr) \
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str):
            docs[node.target.id] = " ".join(inspect.cleandoc(after.value.value).split())
    return docs


def _inner(tp):
    """(the dataclass inside a type, if any, and whether it is an array of tables)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return _inner(next(a for a in args if a is not type(None)))
    if origin is tuple and args and dataclasses.is_dataclass(args[0]):
        return args[0], True
    return (tp, False) if dataclasses.is_dataclass(tp) else (None, False)


def _type_text(tp) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return _type_text(next(a for a in args if a is not type(None)))
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"array of {_type_text(args[0])}s"
        return f"array of {len(args)} {_type_text(args[0])}s"
    names = {float: "number", int: "integer", bool: "true / false", str: "string"}
    return names.get(tp, getattr(tp, "__name__", str(tp)))


def _default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        v = f.default
        if v is None:
            return "absent"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, tuple):
            return "[" + ", ".join(repr(x) for x in v) + "]"
        return f"`{v!r}`" if isinstance(v, str) else f"{v!r}"
    if f.default_factory is not dataclasses.MISSING:
        return "its defaults"
    return "**required**"


def _table(cls: type, prefix: str, out: list[str]) -> None:
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    plain, nested = [], []
    for f in dataclasses.fields(cls):
        inner, array = _inner(hints[f.name])
        (nested if inner is not None else plain).append((f, inner, array))
    name = prefix or "(top level)"
    cls_doc = " ".join(inspect.cleandoc(cls.__doc__ or "").split()) if cls.__doc__ and not cls.__doc__.startswith(
        cls.__name__ + "(") else ""
    if plain or cls_doc:
        out += ["", f"## `[{name}]`" if prefix else "## Top level", ""]
        if cls_doc:
            out += [cls_doc, ""]
        if plain:
            out += ["| key | type | default | meaning |", "|---|---|---|---|"]
            for f, _, _ in plain:
                doc = docs.get(f.name, "").replace("|", "\\|")
                out.append(f"| `{f.name}` | {_type_text(hints[f.name])} | {_default_text(f)} | {doc} |")
    for f, inner, array in nested:
        key = f"{prefix}.{f.name}" if prefix else f.name
        _table(inner, f"[{key}]" if array else key, out)
        if docs.get(f.name):
            out += ["", f"`{key}` ({_default_text(f)}): {docs[f.name]}"]


def scene_keys_markdown() -> str:
    """docs/scenes.md: a table of keys for each table of the scene, in the schema's order."""
    out = [HEADER.rstrip()]
    _table(Scene, "", out)
    return "\n".join(out).rstrip() + "\n"


def undocumented_keys() -> list[str]:
    """Keys of the schema without a docstring (the tests keep this empty)."""
    missing = []

    def walk(cls: type, prefix: str) -> None:
        hints, docs = typing.get_type_hints(cls), field_docs(cls)
        for f in dataclasses.fields(cls):
            key = f"{prefix}.{f.name}" if prefix else f.name
            inner, _ = _inner(hints[f.name])
            if inner is not None:
                walk(inner, key)
            elif f.name not in docs:
                missing.append(key)

    walk(Scene, "")
    return missing
