"""Moved to :mod:`hydro2vessel.formats.mss.writer`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.mss import writer as _module

sys.modules[__name__] = _module
