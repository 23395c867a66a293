"""Several properties of a viser scene node in one update message.

viser's per-property setter (``handle.color = ...``) checks the value against the props' type
hints (``typing`` generic-alias comparisons) and sends one message per property. A fan restyle
writes a colour and an opacity for each of about 80 curves per edit: the setters took about
11 ms of typing work and 19 ms in all per edit, under the server's GIL, on every tab.
:func:`set_props` writes the changed values and sends them as one ``SceneNodeUpdateMessage``
(the message the setter sends, with several keys) for about a tenth of that.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
from viser import _messages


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
    impl = getattr(handle, "_impl", None)
    queue = getattr(getattr(impl, "api", None), "_queue_scene_message", None)
    if impl is None or queue is None or not hasattr(_messages, "SceneNodeUpdateMessage"):
        for name, value in props.items():  # pragma: no cover - another viser
            setattr(handle, name, value)
        return bool(props)
    if impl.removed:
        raise RuntimeError(f"set_props: {impl.name!r} was removed from the scene")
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


__all__ = ["set_props"]
