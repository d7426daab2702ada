"""The docs site (`make docs`) in headless Chromium: every page of the site
loads without a script error or a failed request, every link and every
script, style sheet or image a page loads resolves inside the site (no
external fetch), every block has its page, and the search box finds a
block by its name, IMPACT name or a port.

Chromium is Debian's (/usr/bin/chromium, driven through Debian's
/usr/bin/chromedriver by selenium; both installed by
tools/scripts/install-deps.sh), started with the flags this machine needs
(no background networking, a fresh profile).
"""

from __future__ import annotations

import functools
import http.server
import json
import pathlib
import sys
import threading
import urllib.error
import urllib.request
import zipfile
from dataclasses import dataclass, field

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

import docs_site  # tools/docs-site, on the path through pytest.ini's `pythonpath`
from helpers import DIST, every_fmu_path

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
# What a page links to or loads, as absolute URLs (the DOM resolves them).
PAGE_REFERENCES = """
return {
  links: Array.from(document.querySelectorAll('a[href]'), a => a.href),
  loads: Array.from(document.querySelectorAll('script[src], img[src], link[href]'), e => e.src || e.href),
  ids: Array.from(document.querySelectorAll('[id]'), e => e.id),
};
"""


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """The site built from dist/ into a fresh folder, served on loopback
    under /docs/, with a deliberately broken page under /broken/ that shows
    the checks below can fail."""
    root = tmp_path_factory.mktemp("served")
    entries = docs_site.build(DIST, root / "docs")
    (root / "broken").mkdir()
    (root / "broken" / "index.html").write_text(
        '<!DOCTYPE html><html><head><title>broken</title></head><body>'
        '<a href="missing.html">a dead link</a><a href="#nowhere">a dead anchor</a>'
        "<script>notAFunction();</script></body></html>\n"
    )
    handler = functools.partial(QuietHandler, directory=str(root))
    server = QuietServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_port}", entries
    server.shutdown()
    server.server_close()


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):
        pass


class QuietServer(http.server.ThreadingHTTPServer):
    def handle_error(self, request, client_address):
        # The browser may close a connection before a file is sent (a page
        # left while it loads); any other error is the server's and shows.
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    # Console messages, uncaught exceptions and failed loads, read back with get_log.
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options, service=Service(executable_path=CHROMEDRIVER))
    yield driver
    driver.quit()


@dataclass
class Crawl:
    """What a crawl of a site from one page found wrong, and what it visited."""

    visited: set[str] = field(default_factory=set)
    script_errors: list[str] = field(default_factory=list)
    dead: list[str] = field(default_factory=list)
    external: list[str] = field(default_factory=list)


def fetch_status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


def crawl(driver, start: str) -> Crawl:
    """Loads every HTML page reachable from `start` under its folder; checks
    each page's log, each link's target (and anchor) and each loaded file."""
    site = start.rsplit("/", 1)[0] + "/"
    found = Crawl()
    ids: dict[str, set[str]] = {}
    anchors: list[tuple[str, str, str]] = []
    queue = [start]
    while queue:
        page = queue.pop()
        if page in found.visited:
            continue
        found.visited.add(page)
        driver.get(page)
        for entry in driver.get_log("browser"):
            # The browser asks the server root for /favicon.ico by itself,
            # for any page; not a request of the site's.
            if entry["level"] == "SEVERE" and "/favicon.ico " not in entry["message"]:
                found.script_errors.append(f"{page}: {entry['message']}")
        refs = driver.execute_script(PAGE_REFERENCES)
        ids[page] = set(refs["ids"])
        for url in refs["links"] + refs["loads"]:
            target, _, anchor = url.partition("#")
            if not target.startswith(site):
                found.external.append(f"{page}: {url}")
                continue
            if fetch_status(target) != 200:
                found.dead.append(f"{page}: {url}")
                continue
            if anchor:
                anchors.append((page, target, anchor))
            if url in refs["links"] and target.endswith(".html") and target not in found.visited:
                queue.append(target)
    found.dead += [f"{page}: {target}#{a}" for page, target, a in anchors if a not in ids.get(target, set())]
    return found


def has_documentation_page(fmu: pathlib.Path) -> bool:
    with zipfile.ZipFile(fmu) as archive:
        return "documentation/index.html" in archive.namelist()


def test_the_checks_catch_a_script_error_a_dead_link_and_a_dead_anchor(served, browser):
    base, _ = served
    found = crawl(browser, f"{base}/broken/index.html")
    assert any("notAFunction" in e for e in found.script_errors), found.script_errors
    assert any(d.endswith("/broken/missing.html") for d in found.dead), found.dead
    assert any(d.endswith("#nowhere") for d in found.dead), found.dead


def test_every_page_loads_cleanly_and_every_link_resolves_inside_the_site(served, browser):
    base, entries = served
    found = crawl(browser, f"{base}/docs/index.html")
    assert found.script_errors == []
    assert found.dead == []
    assert found.external == []
    # Every FMU of dist/ with a documentation page has it in the site, reached from the index.
    assert sorted(entry["file"] for entry in entries) == sorted(p.name for p in every_fmu_path())
    pages = {f"{base}/docs/{entry['page']}" for entry in entries if entry["page"]}
    assert len(pages) == sum(has_documentation_page(p) for p in every_fmu_path())
    assert pages <= found.visited


# Each block row of the index: its id, the library heading above its table, its cells' text.
INDEX_ROWS = """
return Array.from(document.querySelectorAll('tr[id^="block-"]'), row => ({
  id: row.id.slice('block-'.length),
  library: row.closest('table').previousElementSibling.textContent,
  cells: Array.from(row.cells, cell => cell.innerText),
}));
"""


def test_the_index_groups_every_block_by_library_with_its_ports(served, browser):
    base, entries = served
    browser.get(f"{base}/docs/index.html")
    rows = {row["id"]: row for row in browser.execute_script(INDEX_ROWS)}
    assert sorted(rows) == sorted(entry["identifier"] for entry in entries)
    for entry in entries:
        row = rows[entry["identifier"]]
        assert row["library"] == entry["library"]
        _, impact_name, description, inputs, outputs, experiment = row["cells"]
        assert (impact_name, description) == (entry["impactName"] or "-", entry["description"])
        for port in entry["inputs"]:
            assert port["name"] in inputs.split(), (entry["identifier"], port["name"])
        for port in entry["outputs"]:
            assert port["name"] in outputs.split(), (entry["identifier"], port["name"])
        e = entry["defaultExperiment"]
        assert experiment == f"{e['startTime']:g} to {e['stopTime']:g} s, step {e['stepSize']:g} s"


def search(browser, query: str) -> list[str]:
    box = browser.find_element(By.ID, "search")
    box.clear()
    box.send_keys(query)
    items = browser.find_elements(By.CSS_SELECTOR, "#search-results li")
    return [item.find_element(By.TAG_NAME, "a").text for item in items]


def test_the_search_box_finds_blocks_by_name_impact_name_and_port(served, browser):
    base, entries = served
    browser.get(f"{base}/docs/index.html")
    assert search(browser, "EngineSpeedOut") == ["EngineSpeedOut"]
    assert browser.find_element(By.ID, "search-count").text == "1 block found"

    # Every block whose identifier holds the word is found, whatever else is.
    found = search(browser, "battery")
    assert {e["identifier"] for e in entries if "battery" in e["identifier"].lower()} <= set(found)

    impact_name = next(e for e in entries if e["identifier"] == "EngineSpeedIn")["impactName"]
    assert "EngineSpeedIn" in search(browser, impact_name)

    # A port name: every block with a shaft.speed port is found.
    with_port = {e["identifier"] for e in entries if "shaft.speed" in [p["name"] for p in e["inputs"] + e["outputs"]]}
    assert with_port and with_port <= set(search(browser, "shaft.speed"))

    assert search(browser, "no such block anywhere") == []
    assert browser.find_element(By.ID, "search-count").text == "0 blocks found"

    # A result is a link to the block's page.
    search(browser, "EngineSpeedOut")
    browser.find_element(By.CSS_SELECTOR, "#search-results a").click()
    assert browser.current_url == f"{base}/docs/blocks/EngineSpeedOut/index.html"
    assert browser.title.startswith("EngineSpeedOut")


def test_the_site_s_index_is_the_wheel_s(served):
    """blocks.json (read by impact_fmu.blocks) and search-index.js carry the same entries."""
    base, entries = served
    with urllib.request.urlopen(f"{base}/docs/blocks.json") as response:
        assert json.load(response) == entries
    with urllib.request.urlopen(f"{base}/docs/search-index.js") as response:
        script = response.read().decode()
    prefix = "window.IMPACT_FMU_BLOCKS = "
    assert script.startswith(prefix)
    assert json.loads(script[len(prefix) :].rstrip().rstrip(";")) == entries
