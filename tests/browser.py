"""A real browser for the tests: Debian's Chromium (``/usr/bin/chromium``, apt package ``chromium``)
driven by the pip ``playwright`` package. Nothing is downloaded: Playwright drives the system
Chromium (never ``playwright install``). Tests that use it skip, saying why, where either is missing.

    from browser import launch, open_page, require_browser

    @pytest.fixture(scope="module")
    def browser():
        require_browser()
        with launch() as b:
            yield b

    def test_x(browser):
        page, log = open_page(browser, "file:///.../report.html")
        assert log.failed == [] and log.outside(("file://", "data:")) == []
        assert undecoded_images(page) == []

:class:`PageLog` records every request, every failed request, every response with an error status
and the console's errors of a page. Chromium is started by Playwright and ended by ``close()`` (the
``launch`` context ends it, and Playwright's driver with it).
"""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Iterator

import pytest

CHROMIUM = os.environ.get("BULLETROV_TEST_CHROMIUM", "/usr/bin/chromium")
#: headless on a CPU, no sandbox (CI runs as root), none of Chromium's own background calls
ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run"]
TIMEOUT_MS = 600_000  #: the longest a page may take to load or a wait may last (the machine is loaded)


def missing() -> str | None:
    """Why the browser tests cannot run here (None: they can)."""
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)) and shutil.which(CHROMIUM) is None:
        return f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed (pip install -e '.[test]')"
    return None


def require_browser() -> None:
    """Skip the calling test (or fixture) when the browser is missing, saying why."""
    reason = missing()
    if reason is not None:
        pytest.skip(reason)


@contextmanager
def launch() -> Iterator[Any]:
    """A headless Chromium (a Playwright ``Browser``), closed on leaving."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, timeout=TIMEOUT_MS)
        try:
            yield browser
        finally:
            browser.close()


@dataclass
class PageLog:
    """What a page asked for and what went wrong while it loaded."""

    requests: list[str] = field(default_factory=list)  #: every URL requested, in order
    failed: list[tuple[str, str]] = field(default_factory=list)  #: (URL, error text) of failed requests
    bad_status: list[tuple[str, int]] = field(default_factory=list)  #: (URL, status) of responses >= 400
    console_errors: list[str] = field(default_factory=list)

    def outside(self, allowed_prefixes: tuple[str, ...]) -> list[str]:
        """The requested URLs that start with none of ``allowed_prefixes``."""
        return [u for u in self.requests if not u.startswith(allowed_prefixes)]


def open_page(browser: Any, url: str, viewport: tuple[int, int] = (1400, 1000),
              wait_until: str = "load") -> tuple[Any, PageLog]:
    """A new page of ``browser`` at ``url``, loaded, and the log of its requests from the start."""
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    page.set_default_timeout(TIMEOUT_MS)
    log = PageLog()
    page.on("request", lambda r: log.requests.append(r.url))
    page.on("requestfailed", lambda r: log.failed.append((r.url, str(r.failure))))
    page.on("response", lambda r: log.bad_status.append((r.url, r.status)) if r.status >= 400 else None)
    page.on("console", lambda m: log.console_errors.append(m.text) if m.type == "error" else None)
    page.goto(url, wait_until=wait_until, timeout=TIMEOUT_MS)
    return page, log


def undecoded_images(page: Any) -> list[str]:
    """The images of the page (the start of their src) that did not decode (naturalWidth 0), after
    each has finished loading."""
    page.wait_for_function("[...document.images].every(i => i.complete)", timeout=TIMEOUT_MS)
    return page.evaluate("[...document.images].filter(i => !(i.naturalWidth > 0)).map(i => i.src.slice(0, 80))")
