"""Moved to :mod:`hydro2vessel.formats.veres.seaway`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.veres import seaway as _module

sys.modules[__name__] = _module
