"""A quick answer as a viser callback (:class:`QuickCallback`): on viser's event loop for a
browser's event, at once on the assigning thread for a value assigned in Python.

viser runs the callback of a browser's event on its event loop when the callback is a coroutine
function (``inspect.iscoroutinefunction``), and on its thread pool otherwise. A value assigned in
Python (``handle.value = ...``) calls the callbacks at once, on the assigning thread, and
schedules on the loop any coroutine they return. A quick answer wants the loop for the first
(the thread that received the click answers it and sends the answer: see
:mod:`~ambit_lab.viz.workbench.foreground`) and the assigning thread for the second (a script
or a test that sets ``handle.value`` reads the state it made on its next line, as with every
other callback). An ``async def`` cannot do both, so a :class:`QuickCallback` is a callable
that viser takes for a coroutine function (it carries the code object of one, the attributes
``inspect`` reads; Python 3.12's ``inspect.markcoroutinefunction`` marks a callable so) and
that returns a coroutine for a browser's event only.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any


async def _marker(event: Any) -> None:
    """The coroutine function whose code object marks a :class:`QuickCallback` (never run)."""


class QuickCallback:
    """Calls ``on_loop()`` (a coroutine, awaited by viser on its event loop) for a browser's
    event, and ``now()`` for a value assigned in Python (an event without a client).

    Args:
        on_loop: makes the coroutine that answers on the loop.
        now: answers at once, on the calling thread.
        name: the callback's name (for viser's error messages).
    """

    def __init__(
        self,
        on_loop: Callable[[], Coroutine[Any, Any, None]],
        now: Callable[[], None],
        name: str = "quick_answer",
    ) -> None:
        self.on_loop = on_loop
        self.now = now
        # what ``inspect.iscoroutinefunction`` reads of a function-like callable (Python 3.11)
        self.__name__ = name
        self.__code__ = _marker.__code__
        self.__defaults__ = None
        self.__kwdefaults__ = None
        self.__annotations__: dict[str, Any] = {}

    def __repr__(self) -> str:
        return f"QuickCallback({self.__name__!r})"

    def __call__(self, event: Any) -> Any:  # the coroutine, or None (viser types it as one)
        if event.client_id is None:  # assigned in Python: here, now
            self.now()
            return None
        return self.on_loop()


__all__ = ["QuickCallback"]
