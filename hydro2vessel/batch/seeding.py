"""Deterministic seeds of batch cases.

The seed of a case depends only on the base seed (the scenario's ``[simulation] seed``) and the
case's grid point — the set of swept ``section.key = value`` pairs — never on the grid's size, its
order or the other values swept, so a point recomputed in another grid gets the same wave
realisation. The rule (:func:`case_seed`):

    text = "hydro2vessel-batch-seed-v1|" + str(base) + "|" + "|".join(sorted(f"{section}.{key}={value}"))

with numbers written as Python's ``repr(float(value))`` (so 3 and 3.0 are the same point),
booleans as ``true``/``false`` and strings as JSON; the seed is the first 8 bytes of SHA-256(text)
(big-endian) with the top bit cleared, an integer in [0, 2^63). Keys are as written in the grid
(``waves.direction_deg = 180`` and ``waves.direction = 3.14159...`` are different points). A grid
that sweeps ``simulation.seed`` itself gets independent realisations per value.
"""

from __future__ import annotations

import hashlib
import json

RULE = "hydro2vessel-batch-seed-v1"


def value_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    return json.dumps(str(value))


def point_text(base_seed: int, point) -> str:
    """The text hashed by :func:`case_seed`; ``point``: ((section, key), value) pairs."""
    pairs = sorted(f"{section}.{key}={value_text(value)}" for (section, key), value in point)
    return "|".join([RULE, str(int(base_seed))] + pairs)


def case_seed(base_seed: int, point) -> int:
    digest = hashlib.sha256(point_text(base_seed, point).encode("utf-8")).digest()
    return int.from_bytes(digest[:8], "big") & (2**63 - 1)
