"""The `impact-fmu` command: list the installed blocks, find an FMU's path,
show its interface, open its documentation page.

    impact-fmu list
    impact-fmu path Battery
    impact-fmu info Battery
    impact-fmu doc Battery [--open]
"""

from __future__ import annotations

import argparse
import os
import sys
import webbrowser

import impact_fmu
from impact_fmu.model_description import ModelDescription, Variable


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(cell) for cell in column) for column in zip(header, *rows)]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in [header, *rows]]
    return "\n".join(lines)


def _list(_arguments) -> None:
    listed = impact_fmu.blocks()
    rows = [[b.identifier, b.library, b.impact_name, b.description] for b in listed]
    print(_table(["identifier", "library", "IMPACT name", "description"], rows))
    print(f"{len(listed)} FMUs, impact-fmu {impact_fmu.__version__}")


def _path(arguments) -> None:
    print(impact_fmu.path(arguments.name))


def _variable_rows(variables: list[Variable]) -> list[list[str]]:
    return [[v.name, v.type, v.unit or "-", v.start or "-", v.description] for v in variables]


def _info_text(md: ModelDescription) -> str:
    e = md.default_experiment
    lines = [
        f"{md.model_name}: {md.description}",
        f"GUID {md.guid}, {md.generation_tool}",
        f"default experiment: start {e.start_time_s} s, stop {e.stop_time_s} s, step {e.step_size_s} s",
    ]
    header = ["name", "type", "unit", "start", "description"]
    for causality, title in (("input", "inputs"), ("output", "outputs"), ("parameter", "parameters")):
        variables = md.by_causality(causality)
        lines.append(f"\n{title} ({len(variables)})")
        if variables:
            lines.append(_table(header, _variable_rows(variables)))
    return "\n".join(lines)


def _info(arguments) -> None:
    print(_info_text(impact_fmu.describe(arguments.name)))


def _doc(arguments) -> None:
    page = impact_fmu.doc_path(arguments.name)
    if arguments.open:
        webbrowser.open(page.as_uri())
    print(page)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="impact-fmu", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"impact-fmu {impact_fmu.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("list", help="every block: identifier, library, IMPACT name, description").set_defaults(
        run=_list
    )
    for command, run, text in (
        ("path", _path, "the installed .fmu's path"),
        ("info", _info, "ports, parameters, units and defaults from the modelDescription"),
    ):
        sub = commands.add_parser(command, help=text)
        sub.add_argument("name", help="block identifier, e.g. Battery")
        sub.set_defaults(run=run)
    doc = commands.add_parser("doc", help="the block's documentation page in the installed catalogue")
    doc.add_argument("name", nargs="?", help="block identifier; without one, the catalogue's index")
    doc.add_argument("--open", action="store_true", help="open the page in the web browser too")
    doc.set_defaults(run=_doc)
    arguments = parser.parse_args(argv)
    try:
        arguments.run(arguments)
    except impact_fmu.UnknownBlockError as error:
        print(f"impact-fmu: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader left early (`impact-fmu list | head`): not an error. Python's
        # signal docs: point stdout at devnull so the exit flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


if __name__ == "__main__":
    sys.exit(main())
