"""Exact bulk conversion of the decimal numbers of an ASCII block (numpy, no Python loop per number).

Fortran writes its tables in a few fixed formats (``0.12345678E+01``, ``0.1047198``, ``1``), so
the tokens of one length almost always share one layout: where the decimal point, the exponent
letter and the exponent sign sit. :func:`decimal_values` groups the tokens by length and layout,
reads the digits of a group column by column into an integer mantissa ``m`` and a power of ten
``p``, and forms ``m * 10**p`` (or ``m / 10**-p``) in one IEEE operation. While ``m < 2**53`` and
``|p| <= 22`` both operands are exact doubles, so the single rounding gives the correctly rounded
value: bitwise what ``float(token)`` (and ``strtod``) returns (Clinger's fast path). Every other
token (more digits, a large exponent, an unusual layout) goes through ``float``; a token that is
not a number makes the result None, and the caller reports it line by line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

ZERO, DOT, MINUS, PLUS, LOWER_E = (ord(c) for c in "0.-+e")
MAX_MANTISSA_DIGITS = 15          # m < 10**15 < 2**53: exact as a double
MAX_POWER = 22                    # 10**22 is the largest exact power of ten
MAX_WIDTH = 24                    # longer tokens go through float()
MIN_GROUP = 16                    # smaller groups go through float()
CHUNK = 8192                      # tokens converted together
LAYOUTS_PER_LENGTH = 4            # layouts tried per token length (e.g. F format with 1, 2, 3 integer digits)
POWERS = 10.0 ** np.arange(MAX_POWER + 1)


@dataclass
class Tokens:
    """The blank-separated tokens of an ASCII text, located but not yet converted."""
    data: bytes
    raw: np.ndarray            # data as uint8
    starts: np.ndarray         # offset of each token
    ends: np.ndarray           # offset after each token
    per_line: np.ndarray       # tokens on each line (a text ending in a line break has an empty last entry)
    line_count: int            # lines as str.splitlines counts them

    def values(self) -> np.ndarray | None:
        """``float`` of every token, or None if one is not a finite number."""
        values = decimal_values(self.data, self.raw, self.starts, self.ends)
        return values if values is not None and np.all(np.isfinite(values)) else None


def tokenize(text: str) -> Tokens | None:
    """The tokens of ``text`` and their lines, or None when the text is not plain ASCII whose only
    blanks are space, tab, LF and CR before LF: then the tokens are those of ``str.split`` and the
    lines those of ``str.splitlines`` (no form feed, vertical tab or other control character)."""
    try:
        data = text.encode("ascii")
    except UnicodeEncodeError:
        return None
    raw = np.frombuffer(data, np.uint8)
    blank = raw <= 32
    newlines = np.flatnonzero(raw == 10)
    returns = np.flatnonzero(raw == 13)
    if (np.count_nonzero(blank) != np.count_nonzero(raw == 32) + np.count_nonzero(raw == 9) + newlines.size + returns.size
            or (returns.size and not np.all(raw[np.minimum(returns + 1, raw.size - 1)] == 10))):
        return None
    starts, ends = token_bounds(blank)
    per_line = np.diff(np.searchsorted(starts, newlines), prepend=0, append=starts.size)
    line_count = newlines.size + (1 if data and not data.endswith(b"\n") else 0)
    return Tokens(data, raw, starts, ends, per_line, line_count)


def token_bounds(blank: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) offsets of the runs of non-blank bytes; ``blank`` a bool mask."""
    edges = np.flatnonzero(blank[:-1] != blank[1:]) + 1
    if blank.size and not blank[0]:
        edges = np.concatenate([[0], edges])
    if blank.size and not blank[-1]:
        edges = np.concatenate([edges, [blank.size]])
    return edges[0::2], edges[1::2]


def decimal_values(data: bytes, raw: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray | None:
    """``float(data[starts[k]:ends[k]])`` for every k, bitwise, or None if a token is not a number.

    ``raw`` is ``data`` as a uint8 array; the tokens hold no blanks.
    """
    count = starts.size
    padded = np.concatenate([raw, np.full(MAX_WIDTH, 32, np.uint8)])
    first = raw[starts] if count else np.zeros(0, np.uint8)
    negative = first == MINUS
    unsigned_start = starts + (negative | (first == PLUS))
    length = ends - unsigned_start
    values = np.empty(count)
    done = np.zeros(count, bool)
    sizes = np.bincount(np.minimum(length, MAX_WIDTH + 1), minlength=MAX_WIDTH + 2)
    for width in np.flatnonzero(sizes[1:MAX_WIDTH + 1] >= MIN_GROUP) + 1:
        windows = _windows(padded, int(width))
        group = np.flatnonzero(length == width)
        for first_row in range(0, group.size, CHUNK):     # chunks small enough for the temporaries to stay in cache
            members = group[first_row:first_row + CHUNK]
            columns = windows[unsigned_start[members]].view(np.uint8).reshape(members.size, -1)[:, :width]
            pending = np.ones(members.size, bool)
            for _ in range(LAYOUTS_PER_LENGTH):
                waiting = np.flatnonzero(pending)
                if waiting.size < MIN_GROUP:
                    break
                sample = int(waiting[0])
                good, exact = _read_layout(columns, columns[sample], pending.copy())
                values[members[good]] = exact
                done[members[good]] = True
                pending &= ~good
                pending[sample] = False            # a sample its own layout cannot read goes through float()
    np.negative(values, out=values, where=negative & done)
    for k in np.flatnonzero(~done):
        try:
            values[k] = float(data[starts[k]:ends[k]])
        except ValueError:
            return None
    return values


def _windows(padded: np.ndarray, width: int) -> np.ndarray:
    """Every offset of ``padded`` as one opaque item of at least ``width`` bytes: a fancy index
    then copies whole items (a byte-wise sliding window would copy byte by byte)."""
    size = -(-width // 8) * 8
    return np.ndarray((padded.size - size + 1,), dtype=np.dtype((np.void, size)), buffer=padded, strides=(1,))


def _layout(sample: np.ndarray):
    """(decimal point column or -1, exponent letter column or -1, exponent has a sign) of one
    unsigned token, or None when it cannot be read column by column."""
    dots = np.flatnonzero(sample == DOT)
    letters = np.flatnonzero((sample | 32) == LOWER_E)
    if dots.size > 1 or letters.size > 1:
        return None
    dot = int(dots[0]) if dots.size else -1
    letter = int(letters[0]) if letters.size else -1
    if letter >= 0 and (dot > letter or letter == 0):
        return None
    signed = letter >= 0 and letter + 1 < sample.size and sample[letter + 1] in (MINUS, PLUS)
    return dot, letter, signed


def _read_layout(columns: np.ndarray, sample: np.ndarray, good: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of ``columns`` (unsigned tokens of one width) among ``good`` that have the layout
    of ``sample`` (a mask), and their exact values."""
    rows, width = columns.shape
    layout = _layout(sample)
    nothing = np.zeros(rows, bool), np.zeros(0)
    if layout is None:
        return nothing
    dot, letter, signed = layout
    mantissa_end = letter if letter >= 0 else width
    mantissa_columns = [j for j in range(mantissa_end) if j != dot]
    exponent_columns = list(range(letter + 1 + signed, width)) if letter >= 0 else []
    if not mantissa_columns or len(mantissa_columns) > MAX_MANTISSA_DIGITS or (letter >= 0 and not exponent_columns):
        return nothing
    if dot >= 0:
        good &= columns[:, dot] == DOT
    mantissa = _digits_value(columns, mantissa_columns, good)
    power: Any = -(mantissa_end - dot - 1) if dot >= 0 else 0   # an array once there is an exponent
    if letter >= 0:
        good &= (columns[:, letter] | 32) == LOWER_E
        exponent = _digits_value(columns, exponent_columns, good)   # a float; inexact only far above 22
        if signed:
            sign = columns[:, letter + 1]
            good &= (sign == MINUS) | (sign == PLUS)
            np.negative(exponent, out=exponent, where=sign == MINUS)
        power = exponent + power
        good &= np.abs(power) <= MAX_POWER
    elif abs(power) > MAX_POWER:
        return nothing
    m, p = mantissa[good], power[good] if np.ndim(power) else power
    scale = POWERS[np.abs(p).astype(np.int64)]
    return good, np.where(p >= 0, m * scale, m / scale)


def _digits_value(columns: np.ndarray, which: list[int], good: np.ndarray) -> np.ndarray:
    """The integer the digits in ``which`` columns spell, as a float (exact: below 10**15); rows
    with another character there are cleared in ``good``."""
    digits = columns[:, which] - np.uint8(ZERO)       # wraps for a non-digit: > 9
    bad = digits > 9
    if bad.any():
        good &= ~bad.any(axis=1)
    # integer partial sums below 2**53: exact in any order of summation; einsum's own loop, not
    # a BLAS call (whose threads contend on a busy machine)
    return np.einsum("ij,j->i", digits, 10.0 ** np.arange(len(which) - 1, -1, -1))
