"""The compiled backend's machine-code image: built once, linked without numba, used only
under its own key."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

import shaftpad.fv.compiled as compiled_package
from shaftpad.fv.compiled import image
from shaftpad.fv.compiled.image import ImageUnavailable

PACKAGE = Path(image.__file__).resolve().parents[2]


def _module_file(name: str) -> Path:
    return Path(importlib.util.find_spec(name).origin).resolve()


def _imported_modules(path: Path) -> set[str]:
    """The shaftpad modules a source file imports names from (a name that is a module
    counts as that module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("shaftpad"):
            package = importlib.import_module(node.module)
            for alias in node.names:
                child = f"{node.module}.{alias.name}"
                is_module = hasattr(package, "__path__") and importlib.util.find_spec(child)
                found.add(child if is_module else node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("shaftpad"))
    return found


def test_the_key_covers_every_module_the_compiled_code_reads():
    """Each module whose code or constants go into the image is part of its key: the
    compiled modules, and every shaftpad module they import from."""
    sources = {(PACKAGE / name).resolve() for name in image.SOURCES}
    compiled = [PACKAGE / "fv/compiled" / f for f in ("callbacks.py", "kernels.py",
                                                      "layout.py", "native.py")]
    assert set(compiled) <= sources
    for path in compiled:
        for module in _imported_modules(path):
            assert _module_file(module) in sources, f"{path.name} reads {module}"


def test_the_key_changes_with_each_source(tmp_path, monkeypatch):
    for name in image.SOURCES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / name, tmp_path / name)
    monkeypatch.setattr(image, "_package", lambda: tmp_path)
    keys = {image.key()}
    assert keys == {image.key()}  # the same sources, the same key
    for name in image.SOURCES:
        with (tmp_path / name).open("a") as stream:
            stream.write("\n# changed\n")
        keys.add(image.key())
    assert len(keys) == len(image.SOURCES) + 1


def _current() -> tuple[str, dict]:
    digest = image.key()
    image.entries()  # built if this machine had none
    return digest, image._read(image.image_path(digest), digest)


def test_an_image_is_read_back_only_whole_and_under_its_key(tmp_path):
    digest, built = _current()
    assert set(built) == set(image.ENTRY_NAMES)
    path = tmp_path / "compiled.image"
    image._write(path, digest, built)
    assert image._read(path, digest) == built
    assert image._read(path, "another key") is None
    whole = path.read_bytes()
    path.write_bytes(whole[: len(whole) // 2])  # a write cut short
    assert image._read(path, digest) is None
    path.write_bytes(b"not an image")
    assert image._read(path, digest) is None
    image._write(path, digest, {k: v for k, v in built.items() if k != "roots"})
    assert image._read(path, digest) is None
    assert image._read(tmp_path / "none.image", digest) is None


def test_a_symbol_the_process_lacks_is_refused_before_linking():
    """LLVM aborts the process on a symbol it cannot resolve: the image names what it
    needs, and one this process lacks makes it unusable with a reason instead."""
    _, built = _current()
    code, symbol, needed = built["roots"]
    broken = {**built, "roots": (code, symbol, [*needed, "shaftpad_no_such_symbol"])}
    with pytest.raises(ImageUnavailable, match="needs the symbol shaftpad_no_such_symbol"):
        image._link(broken)


def test_numba_helpers_get_the_addresses_numba_gives_them():
    import numba.core.runtime._nrt_python as nrt
    from numba import _helperlib

    _, built = _current()
    needed = {s for _, _, symbols in built.values() for s in symbols}
    assert {"numba_gil_ensure", "NRT_MemInfo_call_dtor"} <= needed  # what the check covers
    assert image._helper("numba_gil_ensure") == _helperlib.c_helpers["gil_ensure"]
    assert image._helper("NRT_MemInfo_call_dtor") == nrt.c_helpers["MemInfo_call_dtor"]
    assert image._helper("PyExc_ValueError") == id(ValueError)
    assert image._helper("_Py_NoneStruct") == id(None)
    assert image._helper("exp") == _helperlib.c_helpers["exp"]
    assert image._helper("PyExc_print") is None and image._helper("PyLong_FromLong") is None


@pytest.fixture
def fresh_image(monkeypatch, tmp_path):
    """An empty cache directory, and this process's linked image forgotten (and restored
    afterwards)."""
    monkeypatch.setenv("SHAFTPAD_CACHE_DIR", str(tmp_path))
    image.entries.cache_clear()
    yield tmp_path
    image.entries.cache_clear()


def test_a_build_that_fails_is_a_reason_not_a_crash(fresh_image, monkeypatch):
    broken = types.ModuleType("shaftpad.fv.compiled.callbacks")

    def objects():
        raise TypeError("cannot type this\nand more lines of numba's report")

    broken.objects = objects
    monkeypatch.setitem(sys.modules, "shaftpad.fv.compiled.callbacks", broken)
    # (and as the package's attribute, which an earlier import of the real one has set)
    monkeypatch.setattr(compiled_package, "callbacks", broken, raising=False)
    with pytest.raises(ImageUnavailable, match=r"^the compiled code cannot be built here "
                                               r"\(TypeError: cannot type this\)$"):
        image.entries()
    assert not list(fresh_image.glob("*.image"))  # nothing kept


def test_without_numba_nothing_is_built_or_linked(fresh_image, monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba raises ImportError
    with pytest.raises(ImageUnavailable, match="numba cannot be imported"):
        image.entries()


RUN = """
import sys, shaftpad
ds = shaftpad.simulate(shaftpad.load_case(sys.argv[1]), backend="compiled")
print("numba" in sys.modules, ds.attrs["backend"], repr(float(ds.omega1[-1])),
      repr(float(ds.theta_surface[-1])), ds.omega1.size)
"""


def test_a_first_process_builds_the_image_and_the_next_links_it(tmp_path, cases_dir):
    """With an empty cache the first process compiles (numba imported) and keeps the
    image; the next links it without numba and computes the same run, bit for bit."""
    from shaftpad._software import cache_dir

    env = dict(os.environ, SHAFTPAD_CACHE_DIR=str(tmp_path),
               NUMBA_CACHE_DIR=str(cache_dir()))  # numba's own cache: the kernels load
    runs = [subprocess.run([sys.executable, "-c", RUN, str(cases_dir / "braking.toml")],
                           env=env, capture_output=True, text=True, check=True,
                           timeout=900).stdout.split() for _ in range(2)]
    assert [r[:2] for r in runs] == [["True", "compiled"], ["False", "compiled"]]
    assert runs[0][2:] == runs[1][2:]
    assert len(list(tmp_path.glob("compiled-*.image"))) == 1


def test_a_cache_write_that_fails_leaves_no_temporary_file(tmp_path):
    """The image and the build report are written through a temporary file and a rename;
    a rename that fails (here onto a directory) raises and leaves nothing behind."""
    from shaftpad._software import replace_file

    replace_file(tmp_path / "kept.image", b"whole")
    assert (tmp_path / "kept.image").read_bytes() == b"whole"
    (tmp_path / "taken").mkdir()
    with pytest.raises(OSError):
        replace_file(tmp_path / "taken", b"data")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.image", "taken"]
