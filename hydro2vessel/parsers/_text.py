"""Moved to :mod:`hydro2vessel.formats._text`; this old import path stays for a while (an alias of it)."""

import sys

from ..formats import _text as _module

sys.modules[__name__] = _module
