"""The type stubs name exactly what the native module exports, and everything public
has a docstring."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import crrt
import crrt.plot
from crrt import _crrt

STUB = Path(crrt.__file__).parent / "_crrt.pyi"


def _stub_tree():
    return ast.parse(STUB.read_text())


def _top_level(tree):
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def _members(cls_node):
    names = set()
    for node in cls_node.body:
        if isinstance(node, ast.FunctionDef):
            names.add(node.name)
    return {n for n in names if not n.startswith("_")}


def test_stub_names_match_module():
    module = {n for n in dir(_crrt) if not (n.startswith("__") and n != "__version__")}
    assert _top_level(_stub_tree()) == module


def test_stub_class_members_match():
    for node in _stub_tree().body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(_crrt, node.name)
        if issubclass(cls, BaseException):
            continue
        public = {n for n in dir(cls) if not n.startswith("_")}
        assert _members(node) == public, node.name


def _stub_params(fn):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    return [n for n in names if n not in ("self", "cls")]


def _runtime_params(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [n for n in sig.parameters if n not in ("self", "cls", "slf")]


def test_stub_signatures_match():
    checked = 0
    for node in _stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            pairs = [(node, getattr(_crrt, node.name))]
        elif isinstance(node, ast.ClassDef) and not issubclass(
            getattr(_crrt, node.name), BaseException
        ):
            cls = getattr(_crrt, node.name)
            pairs = [
                (f, cls if f.name in ("__init__", "__new__") else getattr(cls, f.name))
                for f in node.body
                if isinstance(f, ast.FunctionDef)
                and not any(isinstance(d, ast.Name) and d.id == "property"
                            for d in f.decorator_list)
                and f.name != "__eq__"
            ]
        else:
            continue
        for fn, obj in pairs:
            runtime = _runtime_params(obj)
            if runtime is None:
                continue
            assert _stub_params(fn) == runtime, fn.name
            checked += 1
    assert checked > 20


def test_package_all_is_exported():
    for name in crrt.__all__:
        assert hasattr(crrt, name), name
    for name in crrt.kinematics.__all__:
        assert hasattr(crrt.kinematics, name), name


def test_every_public_name_has_a_docstring():
    missing = []
    for name in dir(_crrt):
        if name.startswith("__"):
            continue
        obj = getattr(_crrt, name)
        if not getattr(obj, "__doc__", None):
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m in dir(obj):
                if not m.startswith("_") and not getattr(getattr(obj, m), "__doc__", None):
                    missing.append(f"{name}.{m}")
    for name in crrt.kinematics.__all__:
        obj = getattr(crrt.kinematics, name)
        if callable(obj) and not obj.__doc__:
            missing.append(f"kinematics.{name}")
    for name in crrt.plot.__all__:
        if not getattr(crrt.plot, name).__doc__:
            missing.append(f"plot.{name}")
    assert not missing, missing
