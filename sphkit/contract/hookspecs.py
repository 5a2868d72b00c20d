"""Every hook a sphkit plugin can implement.

A plugin is a module (or any object) with functions decorated by
:data:`sphkit.hookimpl`, published through an entry point in the ``sphkit``
group::

    [project.entry-points.sphkit]
    my_kernels = "my_package.kernels"

The built-in components of sphkit are registered through exactly this path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from sphkit.contract.registry import Registry

PROJECT_NAME = "sphkit"

hookspec = pluggy.HookspecMarker(PROJECT_NAME)
hookimpl = pluggy.HookimplMarker(PROJECT_NAME)


# -- start-up ---------------------------------------------------------------


@hookspec
def sphkit_register(registry: Registry) -> None:
    """Add this plugin's components to the registry.

    Called once per plugin when a registry is built. Call
    ``registry.add(ComponentClass)`` for every component the plugin provides.
    A component whose name is already taken in its category raises
    :class:`sphkit.contract.errors.DuplicateComponentError` naming both providers.

    Parameters
    ----------
    registry
        The registry being built; it knows which plugin is calling.
    """
