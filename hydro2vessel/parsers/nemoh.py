"""Moved to :mod:`hydro2vessel.formats.nemoh.reader`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.nemoh import reader as _module

sys.modules[__name__] = _module
