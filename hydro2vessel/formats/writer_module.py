"""A writer package without a :class:`~hydro2vessel.formats.base.Format` subclass of its own.

A writer-only format (OpenFAST, BEMIO, OrcaFlex, MCSimPython, ...) may be a package
``hydro2vessel/formats/<name>/`` whose ``writer.py`` exposes

* ``write(ds, path, **options)``: writes the canonical dataset ``ds`` atomically and returns the
  export log (a list of lines; anything else counts as none); its keyword-only parameters are its
  options, their defaults the defaults;
* ``NAME`` (the registry name and ``hydro2vessel export NAME``), ``DESCRIPTION`` (one line),
  ``EXTENSIONS`` (what :func:`hydro2vessel.write` recognises the format by; the first is the
  suffix of the temporary file behind ``-o -``);
* ``OPTIONS``: ``{name: doc}`` for every keyword-only parameter of ``write`` (or a sequence of
  :class:`~hydro2vessel.formats.base.Option` for full control of types and flags).

and optionally ``HELP`` (the ``export NAME --help`` text; default the module docstring's first
paragraph), ``DISPLAY_NAME``, ``URL``, ``NOTES`` (the README table's "writes" cell), ``KEEPS_FIT``
(default True: the writer gets the fitted model when the input has one), ``needs_fit(**options)``
(True when the export needs a fitted dataset: the CLI then refuses an unfitted input) and
``output_paths(path, **options)`` (every file a write may produce, so that none overwrites an input).

Registering it is one line: its name in :data:`hydro2vessel.formats.registry.WRITER_PACKAGES`.
"""

from __future__ import annotations

import inspect
import os
from types import ModuleType
from typing import Any
from collections.abc import Mapping, Sequence

from ..errors import FormatError
from .base import Format, Option, keyword_options

REQUIRED = ("write", "NAME", "DESCRIPTION", "EXTENSIONS", "OPTIONS")
_ANNOTATED_TYPES = {"bool": bool, "int": int, "float": float, "str": str}


class ModuleWriterFormat(Format):
    """The :class:`Format` of a writer module (see the module docstring)."""

    def __init__(self, module: ModuleType):
        missing = [key for key in REQUIRED if not hasattr(module, key)]
        if missing:
            raise FormatError(f"{module.__name__}: a writer module needs {', '.join(REQUIRED)}; "
                              f"missing {', '.join(missing)}")
        self.module = module
        self.writer = module.write
        self.name = str(module.NAME)
        self.display_name = str(getattr(module, "DISPLAY_NAME", module.NAME))
        self.description = str(module.DESCRIPTION)
        self.url = str(getattr(module, "URL", ""))
        self.write_extensions = tuple(module.EXTENSIONS)
        self.write_options = writer_options(module.write, module.OPTIONS, self.write_extensions, module.__name__)
        self.write_summary = self.description
        self.write_help = str(getattr(module, "HELP", "") or _first_paragraph(module.__doc__) or self.description)
        self.write_notes = str(getattr(module, "NOTES", "") or " ".join(f"`{e}`" for e in self.write_extensions))
        self.output_suffix = self.write_extensions[0] if self.write_extensions else ""
        self.keeps_fit = bool(getattr(module, "KEEPS_FIT", True))

    def needs_fit(self, **options) -> bool:
        check = getattr(self.module, "needs_fit", None)
        return bool(check(**options)) if check is not None else False

    def output_paths(self, path, **options) -> list[str]:
        paths = getattr(self.module, "output_paths", None)
        return [os.fspath(p) for p in paths(path, **options)] if paths is not None else [os.fspath(path)]


def writer_options(write, documented: Mapping[str, str] | Sequence[Option], extensions: Sequence[str],
                   where: str) -> tuple[Option, ...]:
    """The :class:`Option` list of ``write`` from ``{name: doc}`` (types from the defaults and
    annotations; ``*_path`` options are further output files), checked against its keyword-only
    parameters: an undocumented or unknown option is a programming error caught at registration."""
    parameters = inspect.signature(write).parameters
    if isinstance(documented, Mapping):
        options = tuple(_option(parameters[name], doc, extensions) if name in parameters else
                        Option(name, None, str(doc)) for name, doc in documented.items())
    else:
        options = tuple(documented)
    names, keywords = [o.name for o in options], keyword_options(write)
    if sorted(names) != sorted(keywords):
        raise FormatError(f"{where}: OPTIONS documents {sorted(names)} but write() takes the keyword-only "
                          f"options {sorted(keywords)}")
    return options


def _option(parameter: inspect.Parameter, doc: str, extensions: Sequence[str]) -> Option:
    default = None if parameter.default is inspect.Parameter.empty else parameter.default
    if parameter.name.endswith("_path"):
        return Option(parameter.name, default, str(doc), "path", suffix=extensions[0] if extensions else "")
    return Option(parameter.name, default, str(doc), _kind(parameter, default))


def _kind(parameter: inspect.Parameter, default: Any):
    """bool, int, float or str: the default's type, else the annotation's first named type."""
    if default is not None and type(default) in (bool, int, float, str):
        return type(default)
    annotation = parameter.annotation
    if isinstance(annotation, type) and annotation in (bool, int, float, str):
        return annotation
    if isinstance(annotation, str):
        for part in annotation.replace(" ", "").split("|"):
            if part in _ANNOTATED_TYPES:
                return _ANNOTATED_TYPES[part]
    return str


def _first_paragraph(text: str | None) -> str:
    return inspect.cleandoc(text).split("\n\n")[0].replace("\n", " ") if text else ""
