"""The headless browser of the browser tests (Debian's chromium driven by Playwright) and a page
opened in it with every console error, page error and network request recorded."""
from __future__ import annotations

from pathlib import Path

import pytest

from conftest import require_module, require_tool

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def browser():
    sync_api = require_module("playwright.sync_api", "pip package playwright, in the test extra")
    chromium = require_tool("chromium", "Debian package chromium")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=ARGS, headless=True)
        yield b
        b.close()


def open_page(browser, path: Path):
    """A page with ``path`` loaded; every request that is not the file itself (or data:) is
    refused and recorded, as is every console error and page error."""
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))

    def route(r):
        url = r.request.url
        if url == path.as_uri() or url.startswith("data:"):
            r.continue_()
        else:
            problems.append(f"request: {url}")
            r.abort()

    page.route("**/*", route)
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    return page, problems
