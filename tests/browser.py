"""Headless Chromium for the page tests (Debian's /usr/bin/chromium driven by Playwright).

Under CI (``CI`` set) a missing browser or Playwright fails the test: ``.ci/run`` installs both,
so a test that CI can run must not skip there."""

from __future__ import annotations

import contextlib
import os
import shutil
from typing import Any, Iterator

import pytest

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--disable-quic"]


def chromium_path() -> str:
    """The browser to drive, or fail (CI) / skip (elsewhere) when it or Playwright is missing."""
    chromium = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        chromium = None
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI must run the browser tests: chromium or playwright is missing (.ci/run installs them)")
        pytest.skip("chromium or playwright not installed")
    return chromium


@contextlib.contextmanager
def browser_page(width: int = 1300, height: int = 900) -> Iterator[Any]:
    """A fresh page; its console errors and uncaught exceptions are collected in ``page.errors``."""
    from playwright.sync_api import sync_playwright

    path = chromium_path()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.errors = []
            page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: page.errors.append(str(e)))
            yield page
        finally:
            browser.close()
