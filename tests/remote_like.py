"""An executor whose workers (here: this process) do not share the client's working folder, as a
remote Dask scheduler's do not: batch commands must send them absolute paths. ``seen`` holds the
items of the last ``map_tasks``."""

from __future__ import annotations

from typing import Any

from vrtools.executor import LocalExecutor


class RemoteLikeExecutor(LocalExecutor):
    seen: list[Any] = []

    @property
    def shares_folder(self) -> bool:
        return False

    def map_tasks(self, fn: Any, items: Any, **kw: Any) -> Any:
        items = list(items)
        type(self).seen = items
        return super().map_tasks(fn, items, **kw)
