"""What an FMU says about itself: its modelDescription.xml read into plain
data (FMI 2.0 standard, section 2.2: fmiModelDescription, ScalarVariable,
DefaultExperiment).

Only the standard library is used, so the package needs no master to list
or describe its FMUs; the docs site generator (tools/docs-site) reads the
same data through this module, so the catalogue and `impact-fmu info`
cannot disagree.
"""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ElementTree
import zipfile
from dataclasses import dataclass

# The FMI 2.0 type elements a ScalarVariable holds (section 2.2.7).
_TYPE_ELEMENTS = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable: its name and the attributes a user connects by."""

    name: str
    value_reference: int
    causality: str
    variability: str
    type: str
    unit: str
    display_unit: str
    start: str
    description: str

    @property
    def is_port(self) -> bool:
        """Inputs and outputs: what a master connects."""
        return self.causality in ("input", "output")


@dataclass(frozen=True)
class DefaultExperiment:
    start_time_s: float | None
    stop_time_s: float | None
    step_size_s: float | None


@dataclass(frozen=True)
class ModelDescription:
    model_name: str
    guid: str
    description: str
    version: str
    generation_tool: str
    default_experiment: DefaultExperiment
    variables: tuple[Variable, ...]

    def by_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables if v.causality == causality]

    @property
    def ports(self) -> list[Variable]:
        return [v for v in self.variables if v.is_port]


def _optional_float(text: str | None) -> float | None:
    return None if text is None else float(text)


def parse(xml_text: bytes | str) -> ModelDescription:
    """A modelDescription.xml's text as a ModelDescription."""
    root = ElementTree.fromstring(xml_text)
    if root.tag != "fmiModelDescription":
        raise ValueError(f"not an FMI model description: root element <{root.tag}>")
    experiment = root.find("DefaultExperiment")
    attributes = {} if experiment is None else experiment.attrib
    variables = []
    model_variables = root.find("ModelVariables")
    for element in [] if model_variables is None else model_variables.findall("ScalarVariable"):
        typed = next((child for child in element if child.tag in _TYPE_ELEMENTS), None)
        type_attributes = {} if typed is None else typed.attrib
        variables.append(
            Variable(
                name=element.get("name", ""),
                value_reference=int(element.get("valueReference", "0")),
                # FMI 2.0 section 2.2.7: the defaults when the attribute is absent.
                causality=element.get("causality", "local"),
                variability=element.get("variability", "continuous"),
                type="" if typed is None else typed.tag,
                unit=type_attributes.get("unit", ""),
                display_unit=type_attributes.get("displayUnit", ""),
                start=type_attributes.get("start", ""),
                description=element.get("description", ""),
            )
        )
    return ModelDescription(
        model_name=root.get("modelName", ""),
        guid=root.get("guid", ""),
        description=root.get("description", ""),
        version=root.get("version", ""),
        generation_tool=root.get("generationTool", ""),
        default_experiment=DefaultExperiment(
            start_time_s=_optional_float(attributes.get("startTime")),
            stop_time_s=_optional_float(attributes.get("stopTime")),
            step_size_s=_optional_float(attributes.get("stepSize")),
        ),
        variables=tuple(variables),
    )


def read(fmu_path: pathlib.Path | str) -> ModelDescription:
    """The model description inside an .fmu archive."""
    with zipfile.ZipFile(fmu_path) as archive:
        return parse(archive.read("modelDescription.xml"))
