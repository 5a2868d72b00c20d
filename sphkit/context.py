"""The public path of :mod:`sphkit.contract.context`, kept for plugins (``from sphkit.context import ...``):
this module *is* that one (same object, so a setting changed here is changed there)."""

import sys as _sys

from sphkit.contract.context import *  # noqa: F401,F403 - what a type checker sees
from sphkit.contract import context as _module

_sys.modules[__name__] = _module
