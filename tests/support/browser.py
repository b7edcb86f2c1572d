"""Test helper (not a test): load a report in Debian's headless Chromium, driven by Playwright,
and read back from the DOM what was drawn, what the page asked the network for, and how long
it took. Used by tests/system/test_report_browser.py and benchmarks/report_load.py.

Chromium runs with the flags this machine needs (no sandbox as root, no GPU, no background
networking: without them Chromium itself reaches for Google's hosts); `tools/system-deps --test`
installs it.
"""
from __future__ import annotations

import shutil
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
LOCAL = ("file:", "data:", "blob:", "about:")
PLOTS = ".plot, #attitude"


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def unavailable() -> str | None:
    """Why the browser check cannot run here, or None."""
    if chromium() is None:
        return "no chromium on PATH (Debian: apt-get install chromium, or tools/system-deps --test)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install -e '.[dev]')"
    return None


def cpu_ms(browser) -> float:
    """CPU time so far of every Chromium process (DevTools' SystemInfo.getProcessInfo)."""
    session = browser.new_browser_cdp_session()
    try:
        return 1000.0 * sum(p["cpuTime"] for p in session.send("SystemInfo.getProcessInfo")["processInfo"])
    finally:
        session.detach()


@contextmanager
def launched():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium(), args=FLAGS)
        try:
            yield browser
        finally:
            browser.close()


@dataclass
class Loaded:
    page: object
    requests: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    load_ms: float = 0.0          # navigation start to the load event (the page parsed, scripts run)
    first_plots_ms: float = 0.0   # navigation start to every plot on the first screen drawn
    all_plots_ms: float = 0.0     # ... to every plot drawn, the page scrolled through
    first_plots_cpu_ms: float = 0.0   # CPU time of all Chromium processes until the first plots
                                      # were drawn: what the load costs, however busy the machine

    def network(self) -> list[str]:
        """Requests that left the machine's files."""
        return [u for u in self.requests if not u.startswith(LOCAL)]

    def plots(self) -> list[dict]:
        """Each plot container: its id, whether it was drawn, its error, and what it holds."""
        return self.page.eval_on_selector_all(PLOTS, """els => els.map(e => ({
            id: e.dataset.panel || e.dataset.figure || e.id, rendered: e.dataset.rendered === '1',
            error: e.dataset.error || null, svg: e.querySelectorAll('.main-svg').length,
            traces: e.querySelectorAll('.scatterlayer .trace, .barlayer .trace').length,
            gl: e.querySelectorAll('.gl-container canvas, canvas').length}))""")


def _wait_drawn(page, selector_js: str, timeout_s: float) -> None:
    page.wait_for_function(f"""() => Array.from({selector_js}).every(
        e => e.dataset.rendered === '1' || e.dataset.error)""", timeout=timeout_s * 1000)


def open_report(browser, path: Path, *, anchor: str = "", width: int = 1400, height: int = 900,
                timeout_s: float = 60.0) -> Loaded:
    """Open the page (at `anchor`, e.g. "#plots"), wait for the plots in view, then scroll
    through it until every plot is drawn (they are drawn as they come near the screen)."""
    page = browser.new_page(viewport={"width": width, "height": height})
    loaded = Loaded(page)
    page.on("request", lambda r: loaded.requests.append(r.url))
    page.on("pageerror", lambda e: loaded.errors.append(str(e)))
    page.on("console", lambda m: loaded.errors.append(m.text) if m.type == "error" else None)
    c0, t0 = cpu_ms(browser), time.perf_counter()
    page.goto(Path(path).resolve().as_uri() + anchor, wait_until="load", timeout=timeout_s * 1000)
    loaded.load_ms = page.evaluate("performance.getEntriesByType('navigation')[0].loadEventEnd")
    in_view = f"""document.querySelectorAll('{PLOTS}')].filter(e => {{
        const r = e.getBoundingClientRect(); return r.bottom > 0 && r.top < innerHeight; }})"""
    _wait_drawn(page, "[..." + in_view, timeout_s)
    loaded.first_plots_ms = (time.perf_counter() - t0) * 1000.0
    loaded.first_plots_cpu_ms = cpu_ms(browser) - c0
    for k in range(page.eval_on_selector_all(PLOTS, "els => els.length")):
        page.eval_on_selector_all(PLOTS, f"els => els[{k}].scrollIntoView()")
        page.wait_for_function(f"""() => {{ const e = document.querySelectorAll('{PLOTS}')[{k}];
            return e.dataset.rendered === '1' || e.dataset.error; }}""", timeout=timeout_s * 1000)
    loaded.all_plots_ms = (time.perf_counter() - t0) * 1000.0
    return loaded


_FOLLOWS = """(d, x0, x1) => d.layout.xaxis.range && Math.abs(d.layout.xaxis.range[0] - x0) < 1e-9
                                && Math.abs(d.layout.xaxis.range[1] - x1) < 1e-9"""


def zoom_ms(loaded: Loaded, x0: float, x1: float, timeout_s: float = 60.0) -> float:
    """Zoom the first time panel on screen to [x0, x1]; the time until every drawn time panel
    on screen shows that window (the others follow when they come into view)."""
    return loaded.page.evaluate(f"""async ([x0, x1, timeout]) => {{
        const follows = {_FOLLOWS};
        const onScreen = d => {{ const r = d.getBoundingClientRect(); return r.bottom > 0 && r.top < innerHeight; }};
        const divs = Array.from(document.querySelectorAll('.plot[data-panel][data-rendered]')).filter(onScreen);
        const t0 = performance.now();
        await Plotly.relayout(divs[0], {{'xaxis.range': [x0, x1]}});
        while (!divs.every(d => follows(d, x0, x1))) {{
            if (performance.now() - t0 > timeout) throw new Error('panels did not follow the zoom');
            await new Promise(r => requestAnimationFrame(r));
        }}
        await new Promise(r => requestAnimationFrame(r));
        return performance.now() - t0; }}""", [x0, x1, timeout_s * 1000])


def follows(loaded: Loaded, selector: str, x0: float, x1: float, timeout_s: float = 60.0) -> None:
    """Scroll the time panel `selector` into view and wait until it shows [x0, x1]."""
    loaded.page.eval_on_selector(selector, "e => e.scrollIntoView()")
    loaded.page.wait_for_function(f"([sel, x0, x1]) => ({_FOLLOWS})(document.querySelector(sel), x0, x1)",
                                  arg=[selector, x0, x1], timeout=timeout_s * 1000)
