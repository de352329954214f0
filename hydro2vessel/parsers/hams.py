"""Moved to :mod:`hydro2vessel.formats.wamit.hams`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats.wamit import hams as _module

sys.modules[__name__] = _module
