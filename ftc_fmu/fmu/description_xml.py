"""What the model descriptions of every FMI version write alike (FMI 2.0, 3.0, Model Exchange).

Numbers and start values as text, the ``UnitDefinitions`` of the units a model uses, the
``LogCategories`` and ``DefaultExperiment`` elements, a variable's ``min``/``max``, and the
serialization with a GUID (FMI 2.0) or instantiation token (FMI 3.0) made from a hash of the
description itself, so that the same block always gives the same bytes.
"""

from __future__ import annotations

import hashlib
import uuid
from typing import Any, Callable, Dict, Iterable, List, Mapping
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from ..core import Block
from .declaration import FmiVariable
from .units import BASE_UNITS, base_unit


def number_text(value: float) -> str:
    """A Real as the model descriptions write it: 16 significant digits (``%.16g``)."""
    return f"{value:.16g}"


def start_text(type_name: str, value: Any) -> str:
    """The ``start`` attribute of a variable of FMI 2.0 type ``type_name`` with value ``value``."""
    if type_name == "Real":
        return number_text(float(value))
    if type_name == "Integer":
        return str(int(value))
    if type_name == "Boolean":
        return "true" if value else "false"
    return str(value)


def unit_definitions(units: List[str]) -> Element:
    """``UnitDefinitions`` with a ``BaseUnit`` (SI exponents, factor) for every unit :func:`base_unit` knows."""
    definitions = Element("UnitDefinitions")
    for unit in units:
        node = SubElement(definitions, "Unit", name=unit)
        base = base_unit(unit)
        if base is not None:
            exponents, factor = base
            attributes = {k: str(exponents[k]) for k in BASE_UNITS if k in exponents}
            if factor != 1.0:
                attributes["factor"] = number_text(factor)
            SubElement(node, "BaseUnit", attributes)
    return definitions


def variable_units(variables: Iterable[FmiVariable]) -> List[str]:
    """The units of the Real variables, each once, in the order of first use."""
    units: List[str] = []
    for variable in variables:
        unit = getattr(variable.port, "unit", "")
        if variable.type_name == "Real" and unit and unit not in units:
            units.append(unit)
    return units


def add_units_categories_and_experiment(root: Element, variables: Iterable[FmiVariable],
                                        categories: Mapping[str, str], block_class: type[Block]) -> None:
    """Append ``UnitDefinitions`` (if a Real variable has a unit), ``LogCategories`` and
    ``DefaultExperiment`` (from the block's ``default_experiment``) to ``root``, in this order."""
    units = variable_units(variables)
    if units:
        root.append(unit_definitions(units))
    element = SubElement(root, "LogCategories")
    for category, description in categories.items():
        SubElement(element, "Category", name=category, description=description)
    experiment = block_class.default_experiment
    SubElement(root, "DefaultExperiment", startTime=str(float(experiment.start_time)),
               stopTime=str(float(experiment.stop_time)), stepSize=str(float(experiment.step_size)))


def range_attributes(variable: FmiVariable) -> Dict[str, str]:
    """``min``/``max`` of a Real or Integer variable whose declaration has them (not of a choice)."""
    attributes: Dict[str, str] = {}
    port = variable.port
    if variable.type_name in ("Real", "Integer") and getattr(port, "choices", None) is None:
        for bound in ("min", "max"):
            value = getattr(port, bound, None)
            if value is not None:
                attributes[bound] = number_text(value) if variable.type_name == "Real" else str(int(value))
    return attributes


def serialize(root: Element) -> bytes:
    """``root`` as a UTF-8 XML document, indented by two spaces, ending in a newline."""
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def signed_model_description(build: Callable[[str], Element]) -> tuple[bytes, str]:
    """``(modelDescription.xml bytes, GUID)`` of the description ``build(guid)`` makes.

    The GUID is a UUID made from the SHA-256 of the description written with an empty GUID, so
    the same description always gets the same GUID (reproducible builds).
    """
    unsigned = serialize(build(""))
    guid = "{" + str(uuid.UUID(bytes=hashlib.sha256(unsigned).digest()[:16], version=5)) + "}"
    return serialize(build(guid)), guid
