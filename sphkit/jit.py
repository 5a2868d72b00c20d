"""The public path of :mod:`sphkit.contract.jit`, kept for plugins (``from sphkit.jit import ...``):
this module *is* that one (same object, so a setting changed here is changed there)."""

import sys as _sys

from sphkit.contract.jit import *  # noqa: F401,F403 - what a type checker sees
from sphkit.contract import jit as _module

_sys.modules[__name__] = _module
