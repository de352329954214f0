"""Files a case needs, shipped with the case instead of read from a path a worker may not see.

The vessel dataset travels separately (scattered once per worker). The other files a scenario
names — the particulars file and coefficient tables — are read in the client (:func:`pack`) and
written into the worker's temporary folder before the case runs (:func:`unpack`).
"""

from __future__ import annotations

import os

# scenario keys that may name a file, and the words that are not file names
FILE_KEYS = {("vessel", "particulars"): (), ("current", "coefficients"): ("none",),
             ("wind", "coefficients"): ("default", "blendermann", "none")}


def pack(raw: dict) -> dict:
    """{(section, key): (file name, bytes)} of the files the scenario mapping names."""
    files = {}
    for (section, key), words in FILE_KEYS.items():
        value = raw.get(section, {}).get(key)
        if isinstance(value, str) and value not in words and "\n" not in value and os.path.isfile(value):
            with open(value, "rb") as handle:
                files[(section, key)] = (os.path.basename(value), handle.read())
    return files


def unpack(raw: dict, files: dict, folder: str) -> dict:
    """The scenario mapping with the shipped files written into ``folder`` and named there."""
    if not files:
        return raw
    out = {section: dict(values) if isinstance(values, dict) else values for section, values in raw.items()}
    for index, ((section, key), (name, data)) in enumerate(sorted(files.items())):
        path = os.path.join(folder, f"{index}-{name}")
        with open(path, "wb") as handle:
            handle.write(data)
        out[section][key] = path
    return out
