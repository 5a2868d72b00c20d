"""The public path of :mod:`sphkit.numerics.pairloop`, kept for plugins (``from sphkit.pairloop import ...``):
this module *is* that one (same object, so a setting changed here is changed there)."""

import sys as _sys

from sphkit.numerics.pairloop import *  # noqa: F401,F403 - what a type checker sees
from sphkit.numerics import pairloop as _module

_sys.modules[__name__] = _module
