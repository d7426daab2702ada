"""Writes the browsable catalogue of every FMU in dist/: each block's own
documentation page (the documentation/index.html that fmu-pack put in its
FMU, reused as it is), an index grouped by library with each block's
ports, units and default experiment, and a search box (search.js over the
generated search-index.js; no external fetch, works from file:// too).

    python tools/docs-site/docs_site.py [--dist dist] [--out dist/docs]

The same code builds the site the impact_fmu wheel ships
(tools/wheel/hatch_build.py), and the wheel's `blocks()` reads the
blocks.json written here: one index for both.
"""

from __future__ import annotations

import argparse
import html
import json
import pathlib
import shutil
import subprocess
import sys
import tomllib
import zipfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "tools" / "wheel" / "src"))
from impact_fmu import model_description  # noqa: E402

# Static files of the site, copied as they are.
STATIC_FILES = ("search.js", "style.css")
# The library under which an FMU of dist/ that is not one of fmu-pack's
# blocks is listed (the demonstration vehicle's container FMU).
SYSTEMS_LIBRARY = "systems"
DOCUMENTATION_DIR = "documentation/"


class StaleDistError(RuntimeError):
    """dist/ holds an FMU that no longer matches its declaration."""


def project_version(root: pathlib.Path = ROOT) -> str:
    """The project's one version: the workspace's [workspace.package]
    version in Cargo.toml, which every crate (and so fmu-pack's
    generationTool) inherits."""
    with open(root / "Cargo.toml", "rb") as cargo_toml:
        return tomllib.load(cargo_toml)["workspace"]["package"]["version"]


def block_listing(root: pathlib.Path = ROOT) -> list[dict]:
    """Every declared block (identifier, library, IMPACT name, GUID), from
    the declarations themselves through `fmu-pack list --json`."""
    output = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "-p", "fmu-pack", "--", "list", "--json"],
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(output)


def _port(v: model_description.Variable) -> dict:
    return {"name": v.name, "type": v.type, "unit": v.unit, "start": v.start, "description": v.description}


def catalogue(dist: pathlib.Path, listing: list[dict], version: str) -> list[dict]:
    """One entry per FMU of `dist`, in the listing's (catalogue) order, with
    what its modelDescription.xml says; a block's FMU whose GUID or version
    differs from the declarations is stale, and refused."""
    declared = {block["identifier"]: block for block in listing}
    order = {block["identifier"]: i for i, block in enumerate(listing)}
    fmus = sorted(dist.glob("*.fmu"), key=lambda p: (order.get(p.stem, len(order)), p.stem))
    entries = []
    for fmu in fmus:
        md = model_description.read(fmu)
        block = declared.get(fmu.stem)
        if block is not None and block["GUID"] != md.guid:
            raise StaleDistError(f"{fmu} has GUID {md.guid}, its declaration {block['GUID']}: run `make fmus`")
        if block is not None and md.version and md.version != version:
            raise StaleDistError(f"{fmu} has version {md.version}, the workspace {version}: run `make fmus`")
        with zipfile.ZipFile(fmu) as archive:
            has_page = DOCUMENTATION_DIR + "index.html" in archive.namelist()
        e = md.default_experiment
        entries.append(
            {
                "identifier": fmu.stem,
                "library": block["library"] if block else SYSTEMS_LIBRARY,
                "impactName": block["impactName"] if block else "",
                "description": md.description,
                "guid": md.guid,
                "file": fmu.name,
                "page": f"blocks/{fmu.stem}/index.html" if has_page else None,
                "defaultExperiment": {
                    "startTime": e.start_time_s,
                    "stopTime": e.stop_time_s,
                    "stepSize": e.step_size_s,
                },
                "inputs": [_port(v) for v in md.by_causality("input")],
                "outputs": [_port(v) for v in md.by_causality("output")],
                "parameters": len(md.by_causality("parameter")),
            }
        )
    return entries


def _back_link(page: str) -> str:
    """The block's page with one line added at the top of its body: a link
    back to the catalogue (the page itself is fmu-pack's, unchanged)."""
    link = '<p class="catalogue-link"><a href="../../index.html">IMPACT-FMU catalogue</a></p>'
    head, body, rest = page.partition("<body>")
    return head + body + "\n" + link + rest if body else page


def _copy_documentation(fmu: pathlib.Path, target: pathlib.Path) -> None:
    with zipfile.ZipFile(fmu) as archive:
        for name in archive.namelist():
            if not name.startswith(DOCUMENTATION_DIR) or name.endswith("/"):
                continue
            destination = target / name[len(DOCUMENTATION_DIR) :]
            destination.parent.mkdir(parents=True, exist_ok=True)
            data = archive.read(name)
            if name == DOCUMENTATION_DIR + "index.html":
                data = _back_link(data.decode("utf-8")).encode("utf-8")
            destination.write_bytes(data)


def _ports_cell(ports: list[dict]) -> str:
    if not ports:
        return "-"
    return "<br>".join(
        f"<code>{html.escape(p['name'])}</code>" + (f" [{html.escape(p['unit'])}]" if p["unit"] else "") for p in ports
    )


def _experiment_text(e: dict) -> str:
    if e["stopTime"] is None:
        return "-"
    return f"{e['startTime']:g} to {e['stopTime']:g} s, step {e['stepSize']:g} s"


def index_page(entries: list[dict], version: str) -> str:
    libraries = list(dict.fromkeys(entry["library"] for entry in entries))
    lines = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        "<title>IMPACT-FMU catalogue</title>",
        '<link rel="stylesheet" href="style.css">',
        "</head>",
        "<body>",
        "<h1>IMPACT-FMU catalogue</h1>",
        f'<p class="subtitle">Version {html.escape(version)}: {len(entries)} FMI 2.0 FMUs '
        "for Co-Simulation and Model Exchange "
        "of the IMPACT Toolbox blocks, grouped by library. Each block's page is the documentation inside its FMU.</p>",
        '<label for="search">Search blocks</label> '
        '<input id="search" type="search" placeholder="name, IMPACT name, port..." autocomplete="off">',
        '<p id="search-count"></p>',
        '<ul id="search-results"></ul>',
        '<nav><ul class="libraries">',
    ]
    for library in libraries:
        count = sum(entry["library"] == library for entry in entries)
        lines.append(f'  <li><a href="#library-{html.escape(library)}">{html.escape(library)}</a> ({count})</li>')
    lines.append("</ul></nav>")
    for library in libraries:
        lines += [
            f'<h2 id="library-{html.escape(library)}">{html.escape(library)}</h2>',
            "<table>",
            "  <tr><th>Block</th><th>IMPACT name</th><th>Description</th><th>Inputs</th><th>Outputs</th>"
            "<th>Default experiment</th></tr>",
        ]
        for entry in (e for e in entries if e["library"] == library):
            name = html.escape(entry["identifier"])
            link = f'<a href="{html.escape(entry["page"])}">{name}</a>' if entry["page"] else name
            cells = [
                link,
                html.escape(entry["impactName"]) or "-",
                html.escape(entry["description"]),
                _ports_cell(entry["inputs"]),
                _ports_cell(entry["outputs"]),
                _experiment_text(entry["defaultExperiment"]),
            ]
            classes = ["", "", "", ' class="ports"', ' class="ports"', ""]
            row = "".join(f"<td{c}>{cell}</td>" for c, cell in zip(classes, cells))
            lines.append(f'  <tr id="block-{name}">{row}</tr>')
        lines.append("</table>")
    lines += ['<script src="search-index.js"></script>', '<script src="search.js"></script>', "</body>", "</html>"]
    return "\n".join(lines) + "\n"


def build(dist: pathlib.Path, out: pathlib.Path, root: pathlib.Path = ROOT) -> list[dict]:
    """Writes the site for the FMUs of `dist` into `out` (replacing it) and
    returns its index entries."""
    version = project_version(root)
    entries = catalogue(dist, block_listing(root), version)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    for entry in entries:
        if entry["page"]:
            _copy_documentation(dist / entry["file"], out / "blocks" / entry["identifier"])
    index_json = json.dumps(entries, indent=1, sort_keys=True)
    (out / "blocks.json").write_text(index_json + "\n", encoding="utf-8")
    # The same index as a script, so the search works from file:// as well,
    # where a browser refuses to fetch() a local JSON file.
    (out / "search-index.js").write_text(f"window.IMPACT_FMU_BLOCKS = {index_json};\n", encoding="utf-8")
    for name in STATIC_FILES:
        shutil.copyfile(HERE / name, out / name)
    (out / "index.html").write_text(index_page(entries, version), encoding="utf-8")
    return entries


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dist", default=str(ROOT / "dist"), help="folder of the .fmu files")
    parser.add_argument("--out", default=str(ROOT / "dist" / "docs"), help="folder the site is written to")
    args = parser.parse_args()
    entries = build(pathlib.Path(args.dist), pathlib.Path(args.out))
    libraries = len({entry["library"] for entry in entries})
    print(f"docs site: {len(entries)} FMUs in {libraries} libraries -> {pathlib.Path(args.out) / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
