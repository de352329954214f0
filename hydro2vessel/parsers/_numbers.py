"""Moved to :mod:`hydro2vessel.formats._numbers`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats import _numbers as _module

sys.modules[__name__] = _module
