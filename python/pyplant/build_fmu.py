"""Build target/fmu/pyplant.fmu with pythonfmu, then fix its modelDescription.xml.

    python python/pyplant/build_fmu.py [--dest target/fmu/pyplant.fmu]

pythonfmu's XML lacks what fmpy.validate_fmu and the FMI 2.0 standard ask for; this script
adds, from the variable table in interface.py:
- <UnitDefinitions> and a `unit` on every Real,
- <ModelStructure><InitialUnknowns> (every output and calculated parameter: all are
  initial="calculated"),
- `dependencies=""` on the outputs: they are latched at the end of each step, so none
  depends directly on an input at the same communication point.
"""

import argparse
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_DEST = REPO / "target" / "fmu" / "pyplant.fmu"
# The package files the FMU needs at run time (copied into resources/pyplant/).
PACKAGE_FILES = ("__init__.py", "interface.py", "plant.py", "road.py")

if str(HERE.parent) not in sys.path:
    sys.path.insert(0, str(HERE.parent))

from pyplant.interface import BY_NAME, CALCULATED, OUTPUT, UNITS  # noqa: E402

_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def fix_model_description(xml_bytes: bytes) -> bytes:
    root = ET.fromstring(xml_bytes)
    for element in root.iter():  # drop pythonfmu's indentation; it is re-indented below
        if element.text is not None and not element.text.strip():
            element.text = None
        element.tail = None
    variables = root.find("ModelVariables")
    used_units = []
    for sv in variables.findall("ScalarVariable"):
        var = BY_NAME[sv.get("name")]
        real = sv.find("Real")
        if real is not None and var.unit:
            real.set("unit", var.unit)
            if var.unit not in used_units:
                used_units.append(var.unit)
    # <UnitDefinitions> goes right after <CoSimulation> (FMI 2.0 schema order).
    units = ET.Element("UnitDefinitions")
    for name in used_units:
        unit = ET.SubElement(units, "Unit", name=name)
        spec = UNITS[name]
        attrs = {b: str(spec[b]) for b in _BASE_UNITS if b in spec}
        if "factor" in spec:
            attrs["factor"] = repr(spec["factor"])
        ET.SubElement(unit, "BaseUnit", attrs)
    children = list(root)
    root.insert(children.index(root.find("CoSimulation")) + 1, units)
    # ModelStructure: Outputs without direct feedthrough, InitialUnknowns = the outputs.
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = ET.SubElement(structure, "Outputs")
    initial = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        causality = BY_NAME[sv.get("name")].causality
        if causality == OUTPUT:
            ET.SubElement(outputs, "Unknown", index=str(index), dependencies="")
            initial.append(index)
        elif causality == CALCULATED:
            initial.append(index)  # calculated parameters are initial unknowns too
    unknowns = ET.SubElement(structure, "InitialUnknowns")
    for index in initial:
        ET.SubElement(unknowns, "Unknown", index=str(index))
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8")


def rewrite_fmu(path: Path):
    """Replace modelDescription.xml inside the FMU (a zip cannot replace one member)."""
    tmp = path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = fix_model_description(data)
            dst.writestr(item.filename, data)
    tmp.replace(path)


def build(dest: Path = DEFAULT_DEST) -> Path:
    from pythonfmu.builder import FmuBuilder

    dest = Path(dest).resolve()
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pyplant_build_") as tmp:
        stage = Path(tmp)
        shutil.copy2(HERE / "pyplant_fmu.py", stage)
        package = stage / "pyplant"
        package.mkdir()
        for name in PACKAGE_FILES:
            shutil.copy2(HERE / name, package)
        built = FmuBuilder.build_FMU(stage / "pyplant_fmu.py", dest=dest, project_files=[package])
    rewrite_fmu(Path(built))
    return Path(built)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dest", default=str(DEFAULT_DEST), help="FMU file to write")
    args = parser.parse_args()
    path = build(Path(args.dest))
    print(path)


if __name__ == "__main__":
    main()
