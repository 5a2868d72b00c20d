"""A plugin whose correction kills the process that assembles it (os._exit), to test that a
worker dying in the middle of a case is recorded as a failure and does not stop the study."""

from __future__ import annotations

import os

from sphkit import Registry, hookimpl
from sphkit.contract.components import VelocityFilter


class KillWorker(VelocityFilter):
    name = "kill_worker"
    description = "ends the process that compiles it (test)"
    reference = "test"

    def compile(self, ctx):
        os._exit(13)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(KillWorker)
