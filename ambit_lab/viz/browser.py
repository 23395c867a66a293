"""Driving a real browser at the workbench: Debian's Chromium, headless, through Playwright
(a dev dependency, imported by the callers). Shared by the browser tests and benchmarks: the
browser's path and flags, and timing what the user sees (:func:`time_answer`: from an
action until the page shows a text, starting from a page that is not rendering)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

CHROMIUM = Path("/usr/bin/chromium")  # Debian's chromium (apt-get install chromium)
#: Headless, software WebGL (no GPU), nothing fetched in the background.
CHROMIUM_ARGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def wait_for_text_js(text: str) -> str:
    """A JavaScript predicate for ``page.wait_for_function``: the page's visible text holds
    ``text``."""
    return f"() => document.body.innerText.includes({json.dumps(text)})"


#: The page is checked every 16 ms (a 60 Hz frame). Polling on animation frames instead
#: (``polling="raf"``) made headless Chromium drop the clicks altogether.
POLL_MS = 16
#: :func:`settle` resolves once the page has had SETTLE_FRAMES consecutive animation frames
#: shorter than SETTLE_FRAME_MS, i.e. the 3-D view is not rendering (an idle frame takes ~17 ms,
#: a rendered workbench frame 80-120 ms in software WebGL). A scene whose frames take longer
#: than viser's 1 s render heartbeat never settles: then the wait gives up after
#: SETTLE_TIMEOUT_MS.
SETTLE_FRAMES = 6
SETTLE_FRAME_MS = 40
SETTLE_TIMEOUT_MS = 20_000
SETTLE_JS = f"""() => new Promise(done => {{
  let n = 0, last = performance.now();
  const t0 = last;
  const tick = t => {{
    n = t - last < {SETTLE_FRAME_MS} ? n + 1 : 0;
    last = t;
    if (n >= {SETTLE_FRAMES} || t - t0 > {SETTLE_TIMEOUT_MS}) done();
    else requestAnimationFrame(tick);
  }};
  requestAnimationFrame(tick);
}})"""


def settle(page: Any) -> None:
    """Wait until the page stops rendering, so each timed action starts from a quiet page (as a
    user's next click does), not inside the frames of the previous one."""
    page.evaluate(SETTLE_JS)


def center(locator: Any) -> tuple[float, float]:
    """The on-screen centre of an element, scrolled into view first (the GUI panel scrolls)."""
    locator.scroll_into_view_if_needed()
    box = locator.bounding_box()
    assert box is not None, locator
    return box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"]


#: Installed in every timed page before its scripts run (:func:`new_page`): marks the page's
#: rendering updates. From the first animation-frame callback of a frame until a task posted
#: then runs (tasks run only after the frame's callbacks, style, layout and paint),
#: ``window.__ambitFrame.inFrame`` is true, and the functions in ``atEnd`` run in that task.
#: viser applies a batch that touches the 3-D scene inside an animation frame (its GUI text
#: with it), so its text is painted by the frame it lands in, not the one after.
FRAME_JS = """(() => {
  const raf = window.requestAnimationFrame.bind(window);
  const f = window.__ambitFrame = {inFrame: false, atEnd: []};
  const ch = new MessageChannel();
  ch.port1.onmessage = () => {
    f.inFrame = false;
    const done = f.atEnd;
    f.atEnd = [];
    for (const fn of done) fn();
  };
  window.requestAnimationFrame = cb => raf(ts => {
    if (!f.inFrame) { f.inFrame = true; ch.port2.postMessage(0); }
    cb(ts);
  });
})();"""

#: Armed before the action: records (page clock, ms) when the action starts, when the page
#: receives its first input event (pointerdown, keydown or input: the user's click or keystroke
#: reaching the page; one capturing listener per type, installed on the first arm), and when the
#: frame showing the wanted text has been rendered (``painted``): once a MutationObserver sees
#: the text, the end of the frame it landed in when it landed inside a frame's callbacks
#: (:data:`FRAME_JS`), else the first animation frame after it and a task queued from it (it
#: runs once that frame's style, layout and paint are done). ``next_frame`` is always the
#: latter (the one measure until session 11: a frame late for text that lands inside a frame).
ARM_JS = """(text) => {
  const w = window.__ambitWait = {
    act: performance.now(), input: null, painted: null, next_frame: null, in_frame: null};
  if (!window.__ambitInputs) {
    window.__ambitInputs = true;
    const input = ev => {
      const cur = window.__ambitWait;
      if (cur.input === null) cur.input = ev.timeStamp;
    };
    for (const t of ["pointerdown", "keydown", "input"]) document.addEventListener(t, input, true);
  }
  const afterNextFrame = fn => requestAnimationFrame(() => {
    const ch = new MessageChannel();
    ch.port1.onmessage = fn;
    ch.port2.postMessage(0);
  });
  const seen = () => {
    const f = window.__ambitFrame;
    w.in_frame = f.inFrame;
    afterNextFrame(() => {
      w.next_frame = performance.now();
      if (w.painted === null) w.painted = w.next_frame;
    });
    if (f.inFrame) f.atEnd.push(() => { w.painted = performance.now(); });
  };
  if (document.body.innerText.includes(text)) return seen();
  const obs = new MutationObserver(() => {
    if (document.body.innerText.includes(text)) { obs.disconnect(); seen(); }
  });
  obs.observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


#: viser's notice that the browser renders WebGL in software: true of every headless run here,
#: and it covers the top left of the 3-D view.
SOFTWARE_WEBGL_NOTICE = "Software WebGL rendering detected"
_NOTICE_CLOSE = ".mantine-Notification-root:has-text('{}') .mantine-Notification-closeButton"


def screenshot(page: Any, path: str | Path) -> bytes:
    """``page.screenshot`` to ``path`` (PNG; its bytes returned), with viser's software-WebGL
    notice closed first: it describes the machine, not the app, and hides part of the scene."""
    close = page.locator(_NOTICE_CLOSE.format(SOFTWARE_WEBGL_NOTICE))
    if close.count():
        close.first.click()
        page.get_by_text(SOFTWARE_WEBGL_NOTICE).wait_for(state="detached", timeout=5_000)
    return bytes(page.screenshot(path=str(path)))


def new_page(browser: Any, viewport: dict[str, int]) -> Any:
    """A page of ``browser`` (Playwright) with :data:`FRAME_JS` installed, for
    :func:`time_answer`."""
    page = browser.new_page(viewport=viewport)
    page.add_init_script(FRAME_JS)
    return page


@dataclass(frozen=True)
class Answer:
    """How long a page took to answer an action [ms].

    Attributes:
        painted_ms: from the page's first input event of the action (the click or keystroke as
            the page receives it) until the frame showing the text was rendered (page clock):
            what the user sees. Without an input event, from the action's start.
        next_frame_ms: the same start until the end of the first frame after the text
            appeared (equal to ``painted_ms`` unless the text landed inside a frame).
        in_frame: the text landed inside a frame's animation-frame callbacks.
        polled_ms: from the action's start until a poll every :data:`POLL_MS` saw the text
            (wall clock): it adds Playwright's own steps before the input (resolving and
            focusing a field for ``fill``: 40-55 ms on the workbench) and whatever the page's
            main thread did after that frame before the poll ran (the scene's redraw that
            follows an answer, say).
    """

    painted_ms: float
    polled_ms: float
    next_frame_ms: float
    in_frame: bool


def time_answer(page: Any, act: Callable[[], None], text: str, timeout_s: float = 60.0) -> Answer:
    """Time ``act()`` until the page shows ``text``, from a settled page.

    Raises:
        RuntimeError: the text did not show within ``timeout_s``; the message quotes the page.
    """
    if not page.evaluate("() => window.__ambitFrame !== undefined"):
        raise RuntimeError("time_answer needs a page made by new_page (FRAME_JS installed)")
    settle(page)
    page.evaluate(ARM_JS, text)
    t0 = time.perf_counter()
    act()
    try:
        page.wait_for_function(wait_for_text_js(text), polling=POLL_MS, timeout=1e3 * timeout_s)
        polled = 1e3 * (time.perf_counter() - t0)
        page.wait_for_function(
            "() => window.__ambitWait.next_frame !== null && window.__ambitWait.painted !== null",
            polling=POLL_MS,
            timeout=1e3 * timeout_s,
        )
    except Exception as err:
        shown = page.inner_text("body")[-600:]
        raise RuntimeError(f"the page never showed {text!r}; it shows: ...{shown}") from err
    w = page.evaluate("() => window.__ambitWait")
    start = w["act"] if w["input"] is None else max(w["act"], w["input"])
    return Answer(
        painted_ms=float(w["painted"] - start),
        polled_ms=polled,
        next_frame_ms=float(w["next_frame"] - start),
        in_frame=bool(w["in_frame"]),
    )


__all__ = [
    "ARM_JS",
    "CHROMIUM",
    "CHROMIUM_ARGS",
    "FRAME_JS",
    "POLL_MS",
    "SOFTWARE_WEBGL_NOTICE",
    "Answer",
    "center",
    "new_page",
    "screenshot",
    "settle",
    "time_answer",
    "wait_for_text_js",
]
