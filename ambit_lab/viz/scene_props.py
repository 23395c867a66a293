"""Several properties of a viser scene node in one update message.

viser's per-property setter (``handle.color = ...``) checks the value against the props' type
hints (``typing`` generic-alias comparisons) and sends one message per property. A fan restyle
writes a colour and an opacity for each of about 80 curves per edit: the setters took about
11 ms of typing work and 19 ms in all per edit, under the server's GIL, on every tab.
:func:`set_props` writes the changed values and sends them as one ``SceneNodeUpdateMessage``
(the message the setter sends, with several keys) for about a tenth of that.

:func:`set_pose` does the same for a node's pose: viser's ``position`` and ``wxyz`` setters each
cast the value and compare it with ``np.allclose`` (about 0.1 ms a call, two calls a body); a
robot's 25 bodies and a ghost's took 6.3 and 4.7 ms of the GIL per pose (every playback frame,
every closed loop's end). The caller has already decided what moved.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser
from viser import _messages


def _internals(
    handle: viser.SceneNodeHandle, caller: str, *messages: str
) -> tuple[Any, Callable[[Any], None]] | None:
    """The node's internals (viser 1.1: the handle's ``_impl`` and its API's message queue), or
    None on a viser without them or without the ``messages`` named (use the setters then).

    Raises:
        RuntimeError: the node was removed (named for ``caller``).
    """
    impl = getattr(handle, "_impl", None)
    queue = getattr(getattr(impl, "api", None), "_queue_scene_message", None)
    if impl is None or queue is None or not all(hasattr(_messages, m) for m in messages):
        return None
    if impl.removed:
        raise RuntimeError(f"{caller}: {impl.name!r} was removed from the scene")
    return impl, queue


def set_props(handle: viser.SceneNodeHandle, **props: Any) -> bool:
    """Set ``props`` (e.g. ``color=(r, g, b)``, ``opacity=0.5``) of a scene node, sending only
    those that differ from its current values, in one message; True when something was sent.

    Values go to the browser as given: plain Python numbers and tuples (``color``: three ints
    in [0, 255]), as the node's own props hold them. On a viser without the internals this
    relies on (the handle's ``_impl`` and its API's ``_queue_scene_message``, viser 1.1), the
    public setters are used instead.

    Raises:
        RuntimeError: the node was removed.
        AttributeError: a name that is not a property of this node.
    """
    found = _internals(handle, "set_props", "SceneNodeUpdateMessage")
    if found is None:
        for name, value in props.items():  # pragma: no cover - another viser
            setattr(handle, name, value)
        return bool(props)
    impl, queue = found
    changed: dict[str, Any] = {}
    for name, value in props.items():
        if not hasattr(impl.props, name):
            raise AttributeError(
                f"set_props: {type(handle).__name__} {impl.name!r} has no property {name!r}"
            )
        current = getattr(impl.props, name)
        if isinstance(current, np.ndarray) or isinstance(value, np.ndarray):
            if np.array_equal(current, value):
                continue
        elif current == value:
            continue
        setattr(impl.props, name, value)
        changed[name] = value
    if changed:
        queue(_messages.SceneNodeUpdateMessage(impl.name, changed))
    return bool(changed)


def set_pose(
    handle: viser.SceneNodeHandle,
    position: np.ndarray | None = None,
    wxyz: np.ndarray | None = None,
) -> None:
    """Move a scene node to ``position`` (3,) [m] and ``wxyz`` (4,) (a unit quaternion; None:
    leave it), sending viser's own position and orientation messages without its setters'
    per-call cast and closeness check (send only what moved). Falls back to the setters on a
    viser without the internals (see :func:`set_props`).

    Raises:
        RuntimeError: the node was removed.
        ValueError: a value of the wrong length.
    """
    found = _internals(handle, "set_pose", "SetPositionMessage", "SetOrientationMessage")
    if found is None:  # pragma: no cover - another viser
        if position is not None:
            handle.position = position
        if wxyz is not None:
            handle.wxyz = wxyz
        return
    impl, queue = found
    for value, n, current, message in (
        (position, 3, impl.position, _messages.SetPositionMessage),
        (wxyz, 4, impl.wxyz, _messages.SetOrientationMessage),
    ):
        if value is None:
            continue
        v = tuple(float(x) for x in value)
        if len(v) != n:
            raise ValueError(f"set_pose: {impl.name!r} takes {n} values here, got {len(v)}")
        current[:] = v
        queue(message(impl.name, v))  # type: ignore[arg-type]  # (its length checked above)


__all__ = ["set_pose", "set_props"]
