"""Moved to :mod:`hydro2vessel.formats.wamit.reader`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.wamit import reader as _module

sys.modules[__name__] = _module
