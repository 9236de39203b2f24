"""Attribute docstrings: the string literal written right below a field of a class.

Settings dataclasses document each field that way; Python keeps no such string at run time,
so the generated scenario sections read them from the source to carry them as descriptions.
"""

from __future__ import annotations

import ast
import functools
import inspect
import itertools
import textwrap
from pathlib import Path


def attribute_docstrings(cls: type) -> dict[str, str]:
    """``{field name: docstring}`` of ``cls`` and its bases (a subclass's text wins).

    A field without a docstring is absent; a class whose source cannot be read (built in,
    or made at run time) contributes nothing.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object:
            continue
        docs.update(_own_docstrings(klass))
    return docs


@functools.cache
def _module_tree(path: str) -> ast.Module:
    """The parsed source file (each file once: parsing is most of reading the docstrings)."""
    return ast.parse(Path(path).read_text(encoding="utf-8"))


def _class_node(klass: type) -> ast.ClassDef | None:
    """The class statement of ``klass`` in its module's source (by its qualified name)."""
    try:
        path = inspect.getsourcefile(klass)
    except TypeError:
        return None
    if path is None or not Path(path).is_file() or "<locals>" in klass.__qualname__:
        return _class_node_by_inspect(klass)
    body: list[ast.stmt] = _module_tree(path).body
    node: ast.ClassDef | None = None
    for name in klass.__qualname__.split("."):
        node = next((n for n in body if isinstance(n, ast.ClassDef) and n.name == name), None)
        if node is None:
            return None
        body = node.body
    return node


def _class_node_by_inspect(klass: type) -> ast.ClassDef | None:
    """The class statement as :func:`inspect.getsource` finds it (a class in a function)."""
    try:
        source = inspect.getsource(klass)
    except (OSError, TypeError):
        return None
    definition = ast.parse(textwrap.dedent(source)).body[0]
    return definition if isinstance(definition, ast.ClassDef) else None


def _own_docstrings(klass: type) -> dict[str, str]:
    definition = _class_node(klass)
    if definition is None:
        return {}
    docs: dict[str, str] = {}
    body = definition.body
    for node, following in itertools.pairwise(body):
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        if (isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant)
                and isinstance(following.value.value, str)):
            docs[node.target.id] = inspect.cleandoc(following.value.value)
    return docs
