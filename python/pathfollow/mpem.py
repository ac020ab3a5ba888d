"""Reading the multipole electromagnet model (MPEM) calibration files of ETH Zurich's
``mag_manip`` / Tesla framework (the ``mpem`` package's ``ElectromagnetCalibration``).

The layout, as ``ElectromagnetCalibration::loadCalibration`` reads it (MSRL's
``Tesla_core_public``, ``mag_control/mpem/src/electromagnet_calibration.cpp``; the example in
``mpem/include/mpem/electromagnet_calibration.h``; the test calibration
``mag_manip/test/C_Mag_Calibration_06-25-2015.yaml``):

- ``System_Name`` (text) and ``Workspace_Dimensions`` (three ``[min, max]`` pairs, m), both
  required;
- ``Coil_List``: the coils' tags in current order; a tag containing ``Offset`` is the
  current-free field (added to every field), not a coil;
- each coil tag: ``Source_List`` (the sources' tags) and one mapping per source with
  ``Source_Position`` (m), ``Source_Direction`` (normalised on reading, unless its norm is 1
  within 1e-12), and exactly one of
  ``A_Coeff`` / ``B_Coeff`` (the other null, ``~``, empty or absent): the coefficients of
  orders 1, 2, ... of the source's scalar potential, per ampere (T m^(1-n)/A for ``A_n``,
  T m^(n+2)/A for ``B_n``).

Vectors and coefficient lists are flat sequences or sequences of one-element sequences (the
header's example writes ``- [0.224]``); both are read. The model itself (``B = -grad psi``)
is the core's ``MpemModel``; this module only parses and writes (YAML is Python's job here:
PyYAML, the ``mpem`` extra). ``write_mpem`` writes that layout (the header's nested
one-element lists, ``~`` for the absent kind of coefficient, exact floats), so that
``read_mpem`` reads back the same model.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

from .errors import InputError

__all__ = ["read_mpem", "write_mpem"]

# A direction whose norm is 1 within this is kept as written (not divided by its norm again).
_UNIT_TOLERANCE = 1e-12


def _fail(path: str | os.PathLike[str], where: str, message: str) -> InputError:
    error = InputError(f"MPEM calibration {os.fspath(path)!s}: {where}: {message}")
    error.quantity = "MPEM calibration"
    return error


def _is_null(node: Any) -> bool:
    return node is None or node == "~" or (isinstance(node, list) and len(node) == 0)


def _floats(path: str | os.PathLike[str], where: str, node: Any) -> list[float]:
    if not isinstance(node, list):
        raise _fail(path, where, f"expected a list of numbers, got {node!r}")
    out: list[float] = []
    for item in node:
        if isinstance(item, list) and len(item) == 1:
            item = item[0]
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise _fail(path, where, f"expected a number, got {item!r}")
        out.append(float(item))
    return out


def _vector(path: str | os.PathLike[str], where: str, node: Any) -> list[float]:
    values = _floats(path, where, node)
    if len(values) != 3:
        raise _fail(path, where, f"expected three numbers, got {len(values)}")
    return values


def _source(path: str | os.PathLike[str], where: str, node: Any) -> dict[str, Any]:
    if not isinstance(node, dict):
        raise _fail(path, where, "missing or not a mapping")
    a, b = node.get("A_Coeff"), node.get("B_Coeff")
    if not _is_null(a) and not _is_null(b):
        raise _fail(path, where, "both A_Coeff and B_Coeff are given (exactly one is allowed)")
    if _is_null(a) and _is_null(b):
        raise _fail(path, where, "no coefficients (A_Coeff or B_Coeff)")
    direction = _vector(path, f"{where}.Source_Direction", node.get("Source_Direction"))
    norm = sum(x * x for x in direction) ** 0.5
    if not norm > 0.0:
        raise _fail(path, f"{where}.Source_Direction", "zero vector")
    if abs(norm - 1.0) <= _UNIT_TOLERANCE:
        # Already unit (a file write_mpem wrote): kept bit for bit.
        norm = 1.0
    return {
        "position": _vector(path, f"{where}.Source_Position", node.get("Source_Position")),
        "direction": [x / norm for x in direction],
        "a": [] if _is_null(a) else _floats(path, f"{where}.A_Coeff", a),
        "b": [] if _is_null(b) else _floats(path, f"{where}.B_Coeff", b),
    }


def _yaml() -> Any:
    try:
        return importlib.import_module("yaml")
    except ImportError as e:
        raise ImportError(
            "reading or writing an MPEM calibration needs PyYAML: pip install 'pathfollow[mpem]'"
        ) from e


def _nested(values: list[float]) -> list[list[float]]:
    return [[float(v)] for v in values]


def write_mpem(path: str | os.PathLike[str], model: dict[str, Any]) -> None:
    """Writes ``model`` (``read_mpem``'s dict, or ``CoilSystem.rig_parameters`` of an MPEM
    rig: ``name``, ``workspace``, ``coils``, ``offset``) to ``path`` in mag_manip's layout:
    coils ``Coil_1``, ``Coil_2``, ... and ``Offset``, sources ``Src_1``, ...; a source with
    both ``a`` and ``b`` is written as two sources (mag_manip allows one kind per source), one
    with neither is refused (``InputError``). Floats are written exactly."""
    yaml = _yaml()

    def source(where: str, s: dict[str, Any]) -> list[dict[str, Any]]:
        a, b = list(s.get("a", [])), list(s.get("b", []))
        if not a and not b:
            error = InputError(f"MPEM model: {where}: a source without coefficients")
            error.quantity = "MPEM calibration"
            raise error
        common = {
            "Source_Position": _nested(list(s["position"])),
            "Source_Direction": _nested(list(s["direction"])),
        }
        out = []
        if a:
            out.append({"A_Coeff": _nested(a), "B_Coeff": None, **common})
        if b:
            out.append({"A_Coeff": None, "B_Coeff": _nested(b), **common})
        return out

    document: dict[str, Any] = {
        "System_Name": str(model["name"]),
        "Workspace_Dimensions": [[float(lo), float(hi)] for lo, hi in model["workspace"]],
    }
    groups = [(f"Coil_{k + 1}", coil) for k, coil in enumerate(model["coils"])]
    if model.get("offset"):
        groups.append(("Offset", model["offset"]))
    document["Coil_List"] = [tag for tag, _ in groups]
    for tag, sources in groups:
        written = [w for j, s in enumerate(sources) for w in source(f"{tag} source {j}", s)]
        entry: dict[str, Any] = {"Source_List": [f"Src_{j + 1}" for j in range(len(written))]}
        for j, w in enumerate(written):
            entry[f"Src_{j + 1}"] = w
        document[tag] = entry
    with open(path, "w", encoding="utf-8") as f:
        f.write("# Multipole electromagnet model (mag_manip's MPEM layout), written by pathfollow\n")
        yaml.safe_dump(document, f, sort_keys=False, default_flow_style=None)


def read_mpem(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The calibration at ``path`` as plain data: ``name``, ``workspace`` (3 x 2, m),
    ``coils`` (per coil, its sources: ``position`` (m), ``direction``, ``a``, ``b``, per
    ampere) and ``offset`` (the offset's sources, empty without one). Raises ``InputError``
    on a file that does not follow the layout, ``OSError`` when it cannot be read, and
    ``ImportError`` without PyYAML (``pip install pathfollow[mpem]``)."""
    yaml = _yaml()
    with open(path, encoding="utf-8") as f:
        try:
            document = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise _fail(path, "YAML", str(e)) from e
    if not isinstance(document, dict):
        raise _fail(path, "document", "not a mapping")
    name = document.get("System_Name")
    if name is None:
        raise _fail(path, "System_Name", "missing")
    workspace_node = document.get("Workspace_Dimensions")
    if not isinstance(workspace_node, list) or len(workspace_node) != 3:
        raise _fail(path, "Workspace_Dimensions", "expected three [min, max] pairs")
    workspace = []
    for axis, bounds in zip("xyz", workspace_node):
        pair = _floats(path, f"Workspace_Dimensions.{axis}", bounds)
        if len(pair) != 2:
            raise _fail(path, f"Workspace_Dimensions.{axis}", "expected [min, max]")
        workspace.append(pair)
    tags = document.get("Coil_List")
    if not isinstance(tags, list) or not tags:
        raise _fail(path, "Coil_List", "missing or empty")
    coils: list[list[dict[str, Any]]] = []
    offset: list[dict[str, Any]] = []
    for tag in tags:
        coil = document.get(str(tag))
        if not isinstance(coil, dict):
            raise _fail(path, str(tag), "listed in Coil_List but not defined")
        sources = coil.get("Source_List")
        if not isinstance(sources, list) or not sources:
            raise _fail(path, f"{tag}.Source_List", "missing or empty (a coil needs a source)")
        parsed = [_source(path, f"{tag}.{s}", coil.get(str(s))) for s in sources]
        if "Offset" in str(tag):
            offset = parsed
        else:
            coils.append(parsed)
    if not coils:
        raise _fail(path, "Coil_List", "no coil besides the offset")
    return {"name": str(name), "workspace": workspace, "coils": coils, "offset": offset}
