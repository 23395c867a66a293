"""set_props sends a scene node's changed properties in one update message over a real viser
websocket, keeps the handle's own values in step, and refuses what viser's setters refuse."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest
import viser

from ambit_lab.viz.scene_props import set_pose, set_props
from ambit_lab.viz.wire_client import WireClient


class _SceneLog(WireClient):
    """A tab that also keeps the scene-node updates it receives."""

    def __init__(self, port: int) -> None:
        self.updates: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        super().__init__(port)

    def _apply(self, messages: list[dict[str, Any]]) -> None:
        with self._lock:
            self.updates += [m for m in messages if m.get("type") == "SceneNodeUpdateMessage"]
        super()._apply(messages)

    def wait_updates(self, n: int, timeout_s: float = 10.0) -> list[dict[str, Any]]:
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            with self._lock:
                if len(self.updates) >= n:
                    return list(self.updates)
            time.sleep(0.01)
        raise TimeoutError(f"{len(self.updates)} scene updates arrived, not {n}")


def test_changed_props_arrive_in_one_message(server: viser.ViserServer) -> None:
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    mesh = server.scene.add_mesh_simple("/m", tri, np.array([[0, 1, 2]]), color=(10, 20, 30))
    md = server.gui.add_markdown("ready")
    client = _SceneLog(server.get_port())
    try:
        client.wait_for_text("ready", 30.0)
        assert set_props(mesh, color=(200, 100, 0), opacity=0.4)
        assert not set_props(mesh, color=(200, 100, 0), opacity=0.4)  # unchanged: nothing sent
        assert set_props(mesh, opacity=0.7)
        md.content = "done"  # after the updates, on the same connection
        client.wait_for_text("done", 30.0)
        ups = client.wait_updates(2)
        assert [u["name"] for u in ups] == ["/m", "/m"]
        assert ups[0]["updates"] == {"color": [200, 100, 0], "opacity": pytest.approx(0.4)}
        assert ups[1]["updates"] == {"opacity": pytest.approx(0.7)}
        assert mesh.color == (200, 100, 0) and mesh.opacity == pytest.approx(0.7)
        mesh.color = (1, 2, 3)  # viser's own setter still sees the values set_props wrote
        assert client.wait_updates(3)[2]["updates"] == {"color": [1, 2, 3]}
    finally:
        client.close()


def test_unknown_or_removed_node_is_refused(server: viser.ViserServer) -> None:
    box = server.scene.add_box("/b", color=(1, 2, 3))
    with pytest.raises(AttributeError, match="no property 'colour'"):
        set_props(box, colour=(1, 2, 3))
    box.remove()
    with pytest.raises(RuntimeError, match="'/b' was removed"):
        set_props(box, opacity=0.5)


class _PoseLog(WireClient):
    """A tab that also keeps the position and orientation messages it receives."""

    def __init__(self, port: int) -> None:
        self.poses: list[dict[str, Any]] = []
        super().__init__(port)

    def _apply(self, messages: list[dict[str, Any]]) -> None:
        kinds = ("SetPositionMessage", "SetOrientationMessage")
        self.poses += [m for m in messages if m.get("type") in kinds]
        super()._apply(messages)


def test_set_pose_sends_visers_own_pose_messages(server: viser.ViserServer) -> None:
    frame = server.scene.add_frame("/f", show_axes=False)
    md = server.gui.add_markdown("ready")
    client = _PoseLog(server.get_port())
    try:
        client.wait_for_text("ready", 30.0)
        q = np.array([np.cos(0.3), 0.0, 0.0, np.sin(0.3)])
        set_pose(frame, np.array([0.1, -0.2, 0.7]), q)
        md.content = "one"  # (viser keeps only the last message of a kind per node in a window)
        client.wait_for_text("one", 30.0)
        set_pose(frame, position=np.array([0.3, 0.0, 0.7]))  # position only
        md.content = "two"
        client.wait_for_text("two", 30.0)
        got = [
            (m["type"], m.get("position", m.get("wxyz"))) for m in client.poses if m["name"] == "/f"
        ]
        assert sorted(got[:2]) == [
            ("SetOrientationMessage", pytest.approx(list(q))),
            ("SetPositionMessage", pytest.approx([0.1, -0.2, 0.7])),
        ]
        assert got[2:] == [("SetPositionMessage", pytest.approx([0.3, 0.0, 0.7]))]
        assert frame.position == pytest.approx([0.3, 0.0, 0.7])  # the handle keeps the values
        assert frame.wxyz == pytest.approx(q)
        frame.position = (0.3, 0.0, 0.7)  # viser's setter sees them: unchanged, nothing sent
        with pytest.raises(ValueError, match="takes 4 values here, got 3"):
            set_pose(frame, wxyz=np.zeros(3))
        frame.remove()
        with pytest.raises(RuntimeError, match="'/f' was removed"):
            set_pose(frame, position=np.zeros(3))
    finally:
        client.close()
