"""The format layer as a whole: the registry (every reader and writer with its documented options,
explicit order), ``hydro2vessel.read``/``write``/``list_formats``, the README's table and the CLI
help generated from it, a writer module registered with one line, the xarray backend on every
fixture, and the layer's shape (no function in ``formats/`` over 80 lines)."""

from __future__ import annotations

import ast
import inspect
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from conftest import FIXTURE_CASES, ROOT, fixture_dataset, sample

import hydro2vessel as h2v
from hydro2vessel.errors import FormatError
from hydro2vessel.formats import registry
from hydro2vessel.formats.base import keyword_options
from hydro2vessel.formats.writer_module import ModuleWriterFormat

FORMATS_DIR = ROOT / "hydro2vessel" / "formats"
MAX_FUNCTION_LINES = 80


def test_every_format_lists_its_options_with_docs_in_registry_order():
    formats = h2v.list_formats()
    assert list(formats) == list(registry.ORDER + registry.WRITER_PACKAGES)
    assert {"wamit", "hams", "veres", "seaway", "capytaine", "nemoh", "aqwa", "mss"} <= set(h2v.formats.readers())
    assert {"wamit", "capytaine", "mss"} <= set(h2v.formats.writers())
    for name, fmt in formats.items():
        assert fmt.name == name and fmt.description
        if fmt.can_read:   # every keyword option of the reader documented, and nothing else
            documented, taken = {o.name for o in fmt.read_options}, set(keyword_options(fmt.reader))
            forwards = any(p.kind is p.VAR_KEYWORD for p in inspect.signature(fmt.reader).parameters.values())
            assert documented == taken or (forwards and taken < documented), name   # HAMS: WAMIT's too
        if fmt.can_write:
            assert sorted(o.name for o in fmt.write_options) == sorted(keyword_options(fmt.writer)), name
        assert all(o.doc for o in fmt.read_options + fmt.write_options), name
        assert name in fmt.describe()
    # detection order: HAMS before WAMIT (its folders are WAMIT files too), VERES before SEAWAY
    order = list(formats)
    assert order.index("hams") < order.index("wamit") and order.index("veres") < order.index("seaway")


def test_unknown_format_and_unknown_option_are_user_errors():
    with pytest.raises(FormatError, match="unknown format 'wamet'.*wamit"):
        h2v.formats.get_format("wamet")
    with pytest.raises(FormatError, match="no option rhoo.*rho"):
        h2v.read(sample("wecsim-cylinder", "wamit", "cyl.out"), rhoo=1000.0)
    with pytest.raises(FormatError, match="say which format"):
        h2v.write(fixture_dataset("wecsim-cylinder-wamit"), "out.unknown")
    with pytest.raises(FormatError, match="aqwa is read, not written"):
        h2v.write(fixture_dataset("wecsim-cylinder-wamit"), "out.x", format="aqwa")


def test_readme_format_table_is_the_generated_one():
    readme = (ROOT / "README.md").read_text()
    start, end = readme.index(registry.TABLE_START), readme.index(registry.TABLE_END) + len(registry.TABLE_END)
    assert readme[start:end] == registry.formats_table(), "README's table: paste hydro2vessel.formats.formats_table()"
    table = registry.formats_table()
    assert all(f"| `{name}` |" in table for name in h2v.list_formats())


def test_cli_help_is_generated_from_the_registry():
    from hydro2vessel.cli import main

    runner = CliRunner()
    convert = runner.invoke(main, ["convert", "--help"], terminal_width=400).output
    assert all(name in convert for name in h2v.formats.readers())
    export = runner.invoke(main, ["export", "--help"], terminal_width=400).output
    commands = export.split("Commands:")[1].strip().splitlines()
    assert sorted(line.split()[0] for line in commands) == sorted(h2v.formats.writers())   # one line each
    listing = runner.invoke(main, ["formats", "mss"]).output
    assert "undo_mss_defects" in listing and "mss_compat" in listing


# ---------------------------------------------------------------------------------------------
# a writer package registered with one line (issue 15's writers)
# ---------------------------------------------------------------------------------------------
def _writer_module():
    """A minimal writer module as issue 15's packages expose it: write + NAME, DESCRIPTION, ..."""
    module = types.ModuleType("hydro2vessel.formats.toywriter.writer")

    def write(ds, path, *, digits: int = 6, abc_path=None, label: str | None = None):
        Path(path).write_text(f"{float(ds['rho']):.{digits}g} {label}\n")
        if abc_path is not None:
            Path(abc_path).write_text("abc\n")
        return [f"wrote {Path(path).name}"]

    module.write = write
    module.NAME, module.DESCRIPTION, module.EXTENSIONS = "toywriter", "a toy text file", (".toy",)
    module.OPTIONS = {"digits": "significant digits", "abc_path": "a second file", "label": "a label"}
    return module


@pytest.fixture
def toy_registered(monkeypatch):
    package = types.ModuleType("hydro2vessel.formats.toywriter")
    module = _writer_module()
    package.writer = module
    monkeypatch.setitem(sys.modules, package.__name__, package)
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setattr(registry, "WRITER_PACKAGES", registry.WRITER_PACKAGES + ("toywriter",))   # the one line
    registry._WRITER_CACHE.pop("toywriter", None)
    yield
    registry._WRITER_CACHE.pop("toywriter", None)


def test_a_writer_module_registers_with_one_line(toy_registered, tmp_path):
    fmt = h2v.list_formats()["toywriter"]
    assert fmt.can_write and not fmt.can_read and "toywriter" in h2v.formats.writers()
    kinds = {o.name: (o.type, o.default) for o in fmt.write_options}
    assert kinds == {"digits": (int, 6), "abc_path": ("path", None), "label": (str, None)}
    ds = fixture_dataset("wecsim-cylinder-wamit")
    assert h2v.write(ds, tmp_path / "a.toy", digits=3) == ["wrote a.toy"]   # detected from the extension
    assert (tmp_path / "a.toy").read_text() == "1e+03 None\n"
    assert "`toywriter`" in registry.formats_table()
    from hydro2vessel.cli.export import _command

    result = CliRunner().invoke(_command(fmt), [str(sample("wecsim-cylinder", "wamit", "cyl.out")), "-O", "rho=1000",
                                                "-o", str(tmp_path / "b.toy"), "--abc-path", str(tmp_path / "b2.toy"),
                                                "--label", "x"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "b.toy").read_text() == "1000 x\n" and (tmp_path / "b2.toy").exists()


def test_a_writer_module_with_undocumented_options_is_refused():
    module = _writer_module()
    module.OPTIONS = {"digits": "significant digits"}
    with pytest.raises(FormatError, match="OPTIONS documents"):
        ModuleWriterFormat(module)
    del module.EXTENSIONS
    with pytest.raises(FormatError, match="missing EXTENSIONS"):
        ModuleWriterFormat(module)


# ---------------------------------------------------------------------------------------------
# the xarray backend
# ---------------------------------------------------------------------------------------------
def test_xarray_backend_is_registered():
    assert "hydro2vessel" in xr.backends.list_engines()


@pytest.mark.parametrize("name", list(FIXTURE_CASES))
def test_xarray_open_dataset_gives_the_canonical_dataset(name):
    parts, options = FIXTURE_CASES[name]
    options = {k: sample(*v) if isinstance(v, tuple) else v for k, v in options.items()}
    with warnings.catch_warnings():   # the readers' own warnings are their tests' (as fixture_dataset)
        warnings.simplefilter("ignore")
        opened = xr.open_dataset(sample(*parts), engine="hydro2vessel", **options)
    xr.testing.assert_identical(opened.load(), fixture_dataset(name))


def test_xarray_backend_claims_only_what_a_reader_reads(tmp_path):
    backend = xr.backends.list_engines()["hydro2vessel"]
    assert backend.guess_can_open(sample("mss-tanker-wamit", "tanker.out"))
    (tmp_path / "notes.txt").write_text("not a hydrodynamic file\n")
    assert not backend.guess_can_open(tmp_path / "notes.txt")
    assert not backend.guess_can_open(tmp_path / "missing.out")
    ds = xr.open_dataset(sample("wecsim-cylinder", "wamit", "cyl.out"), engine="hydro2vessel", rho=1000.0,
                         drop_variables=["motion_rao"], reference="cg")
    assert "motion_rao" not in ds and "added_mass" in ds
    np.testing.assert_allclose(ds["reference_point"].values, ds["center_of_gravity"].values, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# shape of the layer
# ---------------------------------------------------------------------------------------------
def test_no_function_in_formats_is_longer_than_80_lines():
    long = []
    for path in sorted(FORMATS_DIR.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    assert not long, "functions over 80 lines: " + "; ".join(long)


def test_the_function_length_check_sees_a_long_function(tmp_path):
    """Negative control: the same walk flags an 81-line function."""
    source = "def f():\n" + "    x = 1\n" * 80
    node = ast.parse(source).body[0]
    assert node.end_lineno - node.lineno + 1 == 81 > MAX_FUNCTION_LINES
