"""Moved to :mod:`hydro2vessel.formats.capytaine.reader`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.capytaine import reader as _module

sys.modules[__name__] = _module
