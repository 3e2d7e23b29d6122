"""The type stubs agree with the compiled module (mypy's stubtest: names, parameters,
defaults, positional-only markers), so `_native.pyi` cannot drift from the binding."""

import os
import subprocess
import sys


def test_stubtest_passes(tmp_path):
    env = dict(os.environ, MYPY_CACHE_DIR=str(tmp_path / "mypy-cache"))
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fivebar._native", "--ignore-disjoint-bases"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def _stub_docstrings():
    """(name, object, docstring) of every documented class, member and function of the
    stub, read with Python's own parser (the build reads it with its own)."""
    import ast
    import inspect
    from pathlib import Path

    import fivebar._native as native

    stub = Path(native.__file__).with_name("_native.pyi")
    if not stub.exists():
        stub = Path(__file__).parents[1] / "python" / "fivebar" / "_native.pyi"
    for node in ast.parse(stub.read_text()).body:
        if isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name)
            yield node.name, cls, ast.get_docstring(node)
            for m in node.body:
                if isinstance(m, ast.FunctionDef) and ast.get_docstring(m):
                    member = inspect.getattr_static(cls, m.name)
                    yield f"{node.name}.{m.name}", getattr(member, "__func__", member), \
                        ast.get_docstring(m)
        elif isinstance(node, ast.FunctionDef) and ast.get_docstring(node):
            yield node.name, getattr(native, node.name), ast.get_docstring(node)


def test_runtime_docstrings_are_the_stubs():
    import inspect

    checked = 0
    for name, obj, doc in _stub_docstrings():
        if doc is None:
            continue
        runtime = obj.__doc__ or ""
        # A class's or method's text signature comes first, up to "--".
        if "\n--\n" in runtime:
            runtime = runtime.split("\n--\n", 1)[1]
        assert inspect.cleandoc(runtime) == doc, name
        checked += 1
    # Every class and exception, and the documented methods, properties and functions.
    assert checked > 200
