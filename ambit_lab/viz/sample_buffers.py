"""Sampled curves drawn double-buffered (:class:`SampleBuffers`): the next draw is sent ahead
into a hidden buffer, and showing it only swaps which of the two buffers is visible.

Why: in a browser without a GPU, new geometry reaches the screen two frames after its message
(viser mounts it in a React commit after the frame the message arrives in), 180-250 ms each
with the workbench's scene; a visibility change is applied in the frame that drains the
message. A draw that was sent ahead, hidden, is therefore shown a frame sooner than one sent
on the click, and without the draw's server time.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser

from ambit_lab.viz.fan import FanView

Style = tuple[np.ndarray, np.ndarray]  # colours (K, 3), opacities (K,)


class SampleBuffers:
    """Two fan views of sampled curves under ``prefix/a`` and ``prefix/b``; one is in front.

    Each buffer remembers the true-scale curves (K, N, 3) [m] it holds by identity: showing the
    array that was prepared swaps the buffers without sending geometry; any other array is
    drawn into the back buffer first (the cost of drawing it on demand).

    Args:
        api: the server or one client.
        magnify: true-scale points (..., 3) [m] to drawn points (the view's magnification).
        prefix: scene-tree prefix.
        radius_m: tube radius [m].
        sides: vertices per tube ring.
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        magnify: Callable[[np.ndarray], np.ndarray],
        prefix: str = "/samples",
        radius_m: float = 0.0018,
        sides: int = 4,
    ) -> None:
        self.magnify = magnify
        self.roots = [
            api.scene.add_frame(f"{prefix}/{n}", show_axes=False, visible=False) for n in "ab"
        ]
        self.views = [FanView(api, f"{prefix}/{n}", radius_m, sides) for n in "ab"]
        self._p: list[np.ndarray | None] = [None, None]  # true-scale curves each buffer holds
        self._style: list[Style | None] = [None, None]
        self.front = 0  # index of the buffer shown (when ``shown``)
        self.shown = False
        self.shows = {"prepared": 0, "drawn": 0}  # draws shown by a swap alone / drawn first

    def __repr__(self) -> str:
        n = [0 if p is None else len(p) for p in self._p]
        return f"SampleBuffers(front={self.front}, shown={self.shown}, curves={n})"

    @property
    def view(self) -> FanView:
        """The front buffer's fan view."""
        return self.views[self.front]

    @property
    def back(self) -> int:
        return 1 - self.front

    def holds(self, p_world_pelvis: np.ndarray) -> bool:
        """The back buffer holds exactly this array (prepared, hidden)."""
        return self._p[self.back] is p_world_pelvis

    def _paint(self, i: int, p: np.ndarray, style: Style | None) -> None:
        self.views[i].show_curves(self.magnify(p))
        if style is not None:
            self.views[i].restyle(*style)
        self._p[i], self._style[i] = p, style

    def prepare(self, p_world_pelvis: np.ndarray, style: Style | None = None) -> None:
        """Draw curves (K, N, 3) [m] into the hidden back buffer, for a later :meth:`show`."""
        self._paint(self.back, p_world_pelvis, style)

    def show(self, p_world_pelvis: np.ndarray, style: Style | None = None) -> bool:
        """Show curves (K, N, 3) [m]: swap to the back buffer, drawing them into it first
        unless it holds this very array; True when it did (no geometry sent)."""
        b = self.back
        ahead = self.holds(p_world_pelvis)
        if not ahead:
            self._paint(b, p_world_pelvis, style)
        elif style is not None:
            self.restyle_buffer(b, style)
        self.roots[b].visible = True
        self.roots[self.front].visible = False
        self.front, self.shown = b, True
        self.shows["prepared" if ahead else "drawn"] += 1
        return ahead

    def restyle_buffer(self, i: int, style: Style) -> None:
        """Colours (K, 3) and opacities (K,) of buffer ``i`` (only changed curves are sent)."""
        self.views[i].restyle(*style)
        self._style[i] = style

    def restyle(self, rgb: np.ndarray, opacity: np.ndarray) -> None:
        """Colours (K, 3) and opacities (K,) of the curves shown."""
        if self.shown:
            self.restyle_buffer(self.front, (rgb, opacity))

    def redraw(self) -> None:
        """Draw both buffers again (after the magnification changed)."""
        for i, p in enumerate(self._p):
            if p is not None:
                self._paint(i, p, self._style[i])

    def clear(self) -> None:
        """Remove the curves of both buffers (nothing shown, nothing prepared)."""
        for i, view in enumerate(self.views):
            view.clear()
            self._p[i], self._style[i] = None, None
        self.roots[self.front].visible = False
        self.shown = False


__all__ = ["SampleBuffers"]
