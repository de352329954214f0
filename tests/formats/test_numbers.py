"""The bulk decimal conversion (formats._numbers) and the VERES readers' fast path built on it.

Reference: CPython's ``float`` (correctly rounded decimal -> double), token by token. The bulk
conversion must give the same doubles bit for bit, and refuse what ``float`` refuses.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.errors import ParseError
from hydro2vessel.formats.veres import reader as veres
from hydro2vessel.formats._numbers import decimal_values, token_bounds
from hydro2vessel.formats._text import TextBuffer, numeric_table

from conftest import sample
from fuzzing import mutants

SUPPLY = sample("mss-supply-shipx")


def convert(tokens, separator=" "):
    data = separator.join(tokens).encode("ascii")
    raw = np.frombuffer(data, np.uint8)
    starts, ends = token_bounds(raw <= 32)
    return decimal_values(data, raw, starts, ends)


def test_bitwise_equal_to_float_in_every_fortran_layout():
    rng = np.random.default_rng(7)
    x = rng.standard_normal(4000) * 10.0 ** rng.integers(-40, 40, 4000)
    tokens = ([f"{v:.8E}" for v in x] + [f"{v:15.6E}".strip() for v in x] + [f"{v:.7f}" for v in x[:500] if abs(v) < 1e6]
              + [f"{v:g}" for v in x] + [f"{v:.3e}" for v in x] + [repr(float(v)) for v in x]
              + [f"{v:.17e}" for v in x[:300]] + [str(int(v)) for v in x[:500] if abs(v) < 1e18]
              + ["-0.00000000E+00", "0", "-0", "+.5", "5.", ".5e-3", "5.E3", "1e0", "+0.1e+1", "1E22", "1E-22",
                 "9.99999999999999E+22", "123456789012345", "1234567890123456", "0.000000000000000000001234",
                 "1.5E" + "0" * 20 + "3", "7e-0", "3"] * 20)
    rng.shuffle(tokens)
    for separator in (" ", "\n", "\t", "\r\n  "):
        values = convert(tokens, separator)
        expected = np.array([float(t) for t in tokens])
        assert values is not None and values.tobytes() == expected.tobytes()   # signed zeros included
    # a negative control: a one-ulp error is seen by the bitwise comparison
    assert np.nextafter(expected, np.inf).tobytes() != expected.tobytes()


@pytest.mark.parametrize("bad", ["1.2.3", "e5", "1e", "1e+", "--1", "+", "-", ".", "-.", "1-2", "1e5e", "E", ".e5",
                                 "+-5", "1.5-3", "1..2", "1E5.5", "5+"])
def test_a_token_float_refuses_is_refused(bad):
    with pytest.raises(ValueError):
        float(bad)
    assert convert(["1.5"] * 40 + [bad] + ["0.20000000E+01"] * 40) is None   # inside a large group
    assert convert([bad] * 40) is None                                     # a whole group of it


def test_veres_fast_path_equals_the_line_by_line_path():
    """The bulk path (clean files) and the token-by-token path (here forced by one Fortran 'D'
    exponent, which only the slow path reads) give the same record."""
    text = (SUPPLY / "input.re7").read_text()
    lines = text.splitlines(keepends=True)
    k = 40
    assert "E+" in lines[k]
    slow_text = "".join(lines[:k] + [lines[k].replace("E+", "D+", 1)] + lines[k + 1:])
    fast = veres.parse_re7(TextBuffer(text, "input.re7"))
    slow = veres.parse_re7(TextBuffer(slow_text, "input.re7"))
    assert fast.mass.tobytes() == slow.mass.tobytes() and fast.roll.tobytes() == slow.roll.tobytes()
    for name in fast.blocks:
        assert fast.blocks[name].tobytes() == slow.blocks[name].tobytes(), name
    # CRLF line ends take the fast path too, with the same values and line numbers
    crlf = veres.parse_re1(TextBuffer((SUPPLY / "input.re1").read_text().replace("\n", "\r\n"), "input.re1"))
    lf = veres.parse_file(SUPPLY / "input.re1")
    assert crlf.values.tobytes() == lf.values.tobytes()


@pytest.mark.parametrize("kind, line, counts, message", [
    ("re2", 8, "     1    19 999999999", r"input\.re2:47: expected 4 numbers \(a drift line"),
    ("re7", 10, "999999999    19    36     6", r"input\.re7:\d+: expected 5 numbers \(the speed line.*end of file"),
])
def test_a_header_announcing_a_billion_rows_is_a_clear_error_not_a_memory_blowup(kind, line, counts, message):
    lines = (SUPPLY / f"input.{kind}").read_text().splitlines()
    assert len(lines[line].split()) == len(counts.split())
    lines[line] = counts
    with pytest.raises(ParseError, match=message):   # not a MemoryError, nor a hang building the layout
        veres.PARSERS[kind](TextBuffer("\n".join(lines) + "\n", f"input.{kind}"))


def _outcome(parse, text, name):
    try:
        record = parse(TextBuffer(text, name))
    except ParseError as error:
        return str(error)
    return [np.asarray(getattr(record, f)).tobytes() for f in ("speed_lines", "headings_deg", "omega", "values")]


INJECTED = ["\x0c", "\x0b", "\x00", "\x1c", "\x1f", "\r", "\t", "  ", "1_0", "inf", "nan", "0.5D+00", "\u0661", "\u2028",
            "\x85", "é"]


def test_bulk_and_line_by_line_paths_agree_on_damaged_files(monkeypatch):
    """Every outcome of the fast path (values bit for bit, or the error message with its line) is
    the line-by-line path's (str.splitlines, str.split and float, token by token): on fuzz mutants
    and on odd characters (form feeds and vertical tabs split lines for str.splitlines, a NUL does
    not split tokens for str.split, CR alone, non-ASCII digits float reads)."""
    text = (SUPPLY / "input.re1").read_text()
    lines = text.splitlines(keepends=True)
    cases = [mutated for _, mutated in mutants(text, seed=61, count=36)]
    rng = np.random.default_rng(62)
    for extra in INJECTED:
        k = int(rng.integers(12, len(lines)))
        line = lines[k]
        cut = int(rng.integers(0, len(line)))
        cases.append("".join(lines[:k] + [line[:cut] + extra + line[cut:]] + lines[k + 1:]))
    fast = [_outcome(veres.parse_re1, case, "input.re1") for case in cases]
    def split_reader(stream):                                       # all lines split: the line-by-line path only
        reader = veres.ExportLines(stream.read(), "input.re1")
        reader.split_all()
        return reader

    monkeypatch.setattr(veres, "_export_reader", split_reader)
    slow = [_outcome(veres.parse_re1, case, "input.re1") for case in cases]
    assert fast == slow
    assert sum(isinstance(f, list) for f in fast) >= 5 and sum(isinstance(f, str) for f in fast) >= 20


def test_numeric_tables_equal_numpy_loadtxt():
    """The shared table reader (WAMIT, Nemoh) on its bulk path gives numpy.loadtxt's table bit for
    bit, with the line number of every row."""
    for name, ncols in (("tanker.3", 7), ("tanker.9", 8), ("tanker.hst", 3)):
        lines = sample("mss-tanker-wamit", name).read_text().splitlines()
        table, numbers = numeric_table(lines, 0, ncols, name)
        expected = np.loadtxt(lines, ndmin=2)
        assert table.tobytes() == expected.tobytes()
        assert [lines[n - 1].split()[0] for n in numbers[[0, -1]]] == [lines[0].split()[0], lines[-1].split()[0]]
        assert len(numbers) == expected.shape[0]
