"""The package as users meet it: typed (py.typed, a stub for every public name with a
docstring), help() showing every class and method, and the README's example running as
written."""

import ast
import inspect
import pathlib
import re
import subprocess
import sys

import axdeform
from conftest import REPO

STUB = pathlib.Path(axdeform.__file__).with_name("__init__.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def test_the_package_is_typed_and_its_stub_covers_every_public_name():
    assert pathlib.Path(axdeform.__file__).with_name("py.typed").exists()
    tree = stub_tree()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    for name in axdeform.__all__:
        if name == "__version__":
            continue
        assert name in classes or name in functions, f"{name} has no stub"
    for name, node in classes.items():
        assert ast.get_docstring(node), f"stub class {name} has no docstring"
        runtime = getattr(axdeform, name)
        for member in node.body:
            if isinstance(member, ast.FunctionDef):
                assert ast.get_docstring(member), f"stub {name}.{member.name} has no docstring"
                if member.name.startswith("__") and member.name != "__init__":
                    continue
                if member.name != "__init__":
                    assert hasattr(runtime, member.name), f"stub {name}.{member.name} is not in the module"
        public = [m for m in vars(runtime) if not m.startswith("_")]
        stubbed = {m.name for m in node.body if isinstance(m, ast.FunctionDef)}
        assert not set(public) - stubbed, f"{name}: {set(public) - stubbed} have no stub"


def test_help_shows_a_docstring_on_every_class_and_method():
    for name in axdeform.__all__:
        obj = getattr(axdeform, name)
        if name == "__version__":
            continue
        assert inspect.getdoc(obj), f"{name} has no docstring"
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if not member.startswith("_"):
                    assert inspect.getdoc(value), f"{name}.{member} has no docstring"
    text = subprocess.run([sys.executable, "-c", "import axdeform; help(axdeform.Engine)"],
                          capture_output=True, text=True, check=True).stdout
    assert "pose_frames" in text and "Threads:" in text


def readme_python_example() -> str:
    text = (REPO / "README.md").read_text()
    section = text[text.index("## Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readmes_example_runs_as_written(tmp_path):
    code = readme_python_example()
    assert 5 <= len(code.strip().splitlines()) <= 16, "about ten lines"
    # Run where the README's paths are (a folder holding the repository's examples), writing
    # what it writes there, not into the checkout.
    (tmp_path / "examples").symlink_to(REPO / "examples")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert list(tmp_path.glob("*.npy")), "the example writes a numpy array"
