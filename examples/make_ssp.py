#!/usr/bin/env python3
"""Packs the formation FMUs into an SSP 1.0 archive that starts from a run's resolved state.

    python examples/make_ssp.py results/paper2_sec42_hybrid4_elliptic/parameters.json \
        --fmu-dir target/fmu/fmi2 --out formation.ssp
    python examples/make_ssp.py results/paper2_sec42_hybrid4_elliptic/parameters.json \
        --fmi 3 --out formation_fmi3.ssp          # the FMI 3.0 FMUs of target/fmu/fmi3

Input: the `parameters.json` a master wrote (`lorentz-formation` or `examples/fmpy_master.py`):
{"plant": {...}, "controller": {...} | null, "comm_step": h, "stop_time": T}, the plant
parameters including the deputy's initial state as the master placed it.

Output: a zip with SystemStructure.ssd, resources/FormationPlant.fmu and (closed loop)
resources/HybridLqrController.fmu (FMI 2.0 or, `--fmi 3`, FMI 3.0: the SSD is SSP 1.0 either way,
the FMI 3 types Float64 / Int64 written as the SSP 1.0 connector and parameter types Real /
Integer). The SSD

* connects plant rho_*, rhodot_*, r_c_*, v_c_*, r_d_*, v_d_* -> controller inputs of the same names and
  controller q_m, dv_*, impulse_count -> plant inputs of the same names;
* declares the controller's e_pos_*, e_vel_*, rho_ref_*, rhodot_ref_*, J, next_impulse_time and
  the plant's f_L_*, dv_total, impulses_applied as (unconnected) output connectors, so engines
  that only record connectors log them too;
* binds the parameter values inline (ssd:ParameterBindings / ssd:ParameterValues /
  ssv:ParameterSet named "initial"), typed from the FMUs' modelDescription.xml: the form libcosim
  (first set = default) and ecos (`init(parameter_set="initial")`) read;
* seeds the controller's inputs with the plant's initial outputs (computed by instantiating the
  plant FMU, FMI 2 or 3, with fmpy in initialization mode). Engines that evaluate the controller before the
  first connection transfer (the initialization iterations of libcosim and ecos) would otherwise
  see r_c = 0, for which the elliptic reference (eq. 16 divides by |r_c|) and thus q_m are NaN,
  which the plant refuses (`--no-seed` to leave them out);
* has a DefaultExperiment (start 0, stop = stop_time) with libcosim's
  osp:FixedStepAlgorithm annotation (baseStepSize = comm_step; written as the nearest nanosecond
  plus half a nanosecond, since libcosim truncates it to whole nanoseconds);
* carries on the ssd:System OMSimulator's vendor annotation (ssc:Annotation type
  "org.openmodelica": oms:Annotations / oms:SimulationInformation / oms:FixedStepMaster with
  description "oms-ma", stepSize = comm_step and relativeTolerance), from which OMSimulator takes
  the system type (a weakly coupled, fixed-step co-simulation system); without it OMSimulator
  cannot import the SSD ("Unable to add System").

The SSD validates against the SSP 1.0 XML schemas (tests/python/test_ssp_schema.py).

fmpy.ssp.simulation.simulate_ssp ignores the SSD's parameter bindings; `fmpy_parameter_set()`
turns them into the ParameterSet argument it takes (names "component.variable", typed values;
fmpy's own .ssv reader would turn "false" into True).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import zipfile
from decimal import Decimal
from pathlib import Path
from xml.sax.saxutils import quoteattr

PLANT_FMU = "FormationPlant.fmu"
CONTROLLER_FMU = "HybridLqrController.fmu"
PARAMETER_SET = "initial"
AXES = ("x", "y", "z")
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    # OMSimulator's namespace for its vendor annotations (the targetNamespace of its oms.xsd)
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
#: ssc:Annotation types of the two vendor annotations
OSP_ANNOTATION = "com.opensimulationplatform"
OMS_ANNOTATION = "org.openmodelica"
#: OMSimulator's fixed-step master algorithm of weakly coupled (co-simulation) systems
OMS_MASTER = "oms-ma"
#: relativeTolerance of the oms:FixedStepMaster (OMSimulator's own default, 1e-4; the FMUs are
#: fixed-step co-simulation FMUs and do not use it)
OMS_RELATIVE_TOLERANCE = 1e-4


def names(*bases: str) -> list[str]:
    return [f"{b}_{a}" for b in bases for a in AXES]


#: plant output -> controller input (same names)
MEASUREMENTS = names("rho", "rhodot", "r_c", "v_c", "r_d", "v_d")
#: controller output -> plant input (same names)
COMMANDS = ["q_m", *names("dv"), "impulse_count"]
#: controller outputs exposed for logging only
CONTROLLER_LOGGED = [*names("e_pos", "e_vel", "rho_ref", "rhodot_ref"), "J", "next_impulse_time"]
#: plant outputs exposed for logging only
PLANT_LOGGED = [*names("f_L"), "dv_total", "impulses_applied"]


#: fmpy's variable type names (FMI 2 and FMI 3) -> the SSP 1.0 type element names.
SSP_TYPES = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int64": "Integer",
             "Boolean": "Boolean"}


def _variables(fmu: Path) -> dict:
    from fmpy import read_model_description
    md = read_model_description(str(fmu), validate=False)
    return {v.name: v for v in md.modelVariables}


def _ssp_type(var, where: str) -> str:
    try:
        return SSP_TYPES[var.type]
    except KeyError:
        raise TypeError(f"{where}: variables of type {var.type} are not supported") from None


def fmi_version(fmu: Path) -> int:
    """The FMU's major FMI version (2 or 3)."""
    from fmpy import read_model_description
    v = read_model_description(str(fmu), validate=False).fmiVersion
    major = int(v.split(".")[0])
    if major not in (2, 3):
        raise ValueError(f"{fmu}: fmiVersion {v} is not supported")
    return major


def _fmt(value, ty: str, where: str) -> str:
    if ty == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{where}: {value!r} is not a number")
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"{where}: {v} is not finite")
        return repr(v)
    if ty == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{where}: {value!r} is not an integer")
        return str(value)
    if ty == "Boolean":
        if not isinstance(value, bool):
            raise TypeError(f"{where}: {value!r} is not a boolean")
        return "true" if value else "false"
    raise TypeError(f"{where}: variables of type {ty} are not supported")


def plant_initial_outputs(plant_fmu: Path, params: dict, stop: float) -> dict:
    """The plant's measurement outputs at t = 0 for these parameters (fmpy, initialization mode;
    FMI 2 or FMI 3 after the FMU's fmiVersion)."""
    import shutil
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(plant_fmu), validate=False)
    fmi3 = md.fmiVersion.startswith("3")
    vars_ = {v.name: v for v in md.modelVariables}
    unzipdir = extract(str(plant_fmu))
    fmu = (FMU3Slave if fmi3 else FMU2Slave)(guid=md.guid, unzipDirectory=unzipdir,
                                            modelIdentifier=md.coSimulation.modelIdentifier,
                                            instanceName="plant_seed")
    try:
        fmu.instantiate()
        if not fmi3:
            fmu.setupExperiment(startTime=0.0, stopTime=stop)
        set_real = fmu.setFloat64 if fmi3 else fmu.setReal
        set_int = fmu.setInt64 if fmi3 else fmu.setInteger
        for k in sorted(params):
            v = vars_[k]
            ty = _ssp_type(v, f"plant.{k}")
            if ty == "Real":
                set_real([v.valueReference], [float(params[k])])
            elif ty == "Integer":
                set_int([v.valueReference], [int(params[k])])
            elif ty == "Boolean":
                fmu.setBoolean([v.valueReference], [bool(params[k])])
        if fmi3:
            fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
        else:
            fmu.enterInitializationMode()
        vrs = [vars_[n].valueReference for n in MEASUREMENTS]
        values = fmu.getFloat64(vrs) if fmi3 else fmu.getReal(vrs)
        fmu.exitInitializationMode()
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    return dict(zip(MEASUREMENTS, values))


def _decimal(x: float) -> str:
    """`x` as an xs:decimal literal (no exponent, as oms.xsd types stepSize and relativeTolerance)
    that reads back as the same double."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"{x} is not finite")
    text = format(Decimal(repr(x)), "f")
    if float(text) != x:  # pragma: no cover - repr round-trips, and so does its plain form
        raise ValueError(f"{x!r}: {text} does not read back")
    return text


def oms_annotation(step: float, relative_tolerance: float = OMS_RELATIVE_TOLERANCE,
                   indent: str = "    ") -> list[str]:
    """The lines of the ssd:Annotations element that OMSimulator reads on an ssd:System.

    OMSimulator looks only at the first ssc:Annotation of the system's ssd:Annotations, so this one
    must stay first there."""
    return [f"{indent}<ssd:Annotations>",
            f'{indent}  <ssc:Annotation type="{OMS_ANNOTATION}">',
            f"{indent}    <oms:Annotations>",
            f"{indent}      <oms:SimulationInformation>",
            f'{indent}        <oms:FixedStepMaster description="{OMS_MASTER}" '
            f'stepSize="{_decimal(step)}" relativeTolerance="{_decimal(relative_tolerance)}"/>',
            f"{indent}      </oms:SimulationInformation>",
            f"{indent}    </oms:Annotations>",
            f"{indent}  </ssc:Annotation>",
            f"{indent}</ssd:Annotations>"]


def _connector(name: str, kind: str, ty: str) -> str:
    return f'          <ssd:Connector name={quoteattr(name)} kind="{kind}"><ssc:{ty}/></ssd:Connector>'


def _component(name: str, source: str, variables: dict, connectors: list[tuple[str, str]],
               params: dict) -> str:
    lines = [f'      <ssd:Component name={quoteattr(name)} source={quoteattr(source)} '
             f'type="application/x-fmu-sharedlibrary">', "        <ssd:Connectors>"]
    for var, kind in connectors:
        if var not in variables:
            raise KeyError(f"{source}: no variable {var}")
        lines.append(_connector(var, kind, _ssp_type(variables[var], f"{name}.{var}")))
    lines.append("        </ssd:Connectors>")
    if params:
        lines += ["        <ssd:ParameterBindings>", "          <ssd:ParameterBinding>",
                  "            <ssd:ParameterValues>",
                  f'              <ssv:ParameterSet version="1.0" name="{PARAMETER_SET}">',
                  "                <ssv:Parameters>"]
        for k in sorted(params):
            if k not in variables:
                raise KeyError(f"{source}: no variable {k}")
            ty = _ssp_type(variables[k], f"{name}.{k}")
            value = _fmt(params[k], ty, f"{name}.{k}")
            lines.append(f"                  <ssv:Parameter name={quoteattr(k)}>"
                         f"<ssv:{ty} value={quoteattr(value)}/></ssv:Parameter>")
        lines += ["                </ssv:Parameters>", "              </ssv:ParameterSet>",
                  "            </ssd:ParameterValues>", "          </ssd:ParameterBinding>",
                  "        </ssd:ParameterBindings>"]
    lines.append("      </ssd:Component>")
    return "\n".join(lines)


def build_ssd(parameters: dict, fmu_dir: Path, name: str = "formation", seed: bool = True) -> str:
    """The SystemStructure.ssd text for a parameters.json dict (FMUs of either FMI version)."""
    fmu_dir = Path(fmu_dir)
    plant_fmu = fmu_dir / PLANT_FMU
    plant_vars = _variables(plant_fmu)
    plant_params = dict(parameters["plant"])
    ctrl_params = parameters.get("controller")
    stop = float(parameters["stop_time"])
    h = float(parameters["comm_step"])
    closed = ctrl_params is not None

    plant_conn = [(n, "output") for n in MEASUREMENTS + PLANT_LOGGED]
    if closed:
        plant_conn += [(n, "input") for n in COMMANDS]
    elements = [_component("plant", f"resources/{PLANT_FMU}", plant_vars, plant_conn, plant_params)]
    connections = []
    if closed:
        ctrl_vars = _variables(fmu_dir / CONTROLLER_FMU)
        ctrl_conn = ([(n, "input") for n in MEASUREMENTS] +
                     [(n, "output") for n in COMMANDS + CONTROLLER_LOGGED])
        ctrl_all = dict(ctrl_params)
        if seed:
            ctrl_all.update(plant_initial_outputs(plant_fmu, plant_params, stop))
        elements.append(_component("controller", f"resources/{CONTROLLER_FMU}", ctrl_vars,
                                   ctrl_conn, ctrl_all))
        connections = ([("plant", n, "controller", n) for n in MEASUREMENTS] +
                       [("controller", n, "plant", n) for n in COMMANDS])

    step_ns = round(h * 1e9)
    base_step = repr((step_ns + 0.5) * 1e-9) if step_ns >= 1 else repr(h)
    xmlns = " ".join(f'xmlns:{k}="{v}"' for k, v in NS.items())
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<ssd:SystemStructureDescription {xmlns} version="1.0" name={quoteattr(name)} '
           'generationTool="lorentz_formation examples/make_ssp.py">',
           '  <ssd:System name="formation" description="Lorentz-augmented formation flight: '
           'FormationPlant and HybridLqrController">',
           "    <ssd:Elements>", *elements, "    </ssd:Elements>"]
    if connections:
        out.append("    <ssd:Connections>")
        out += [f'      <ssd:Connection startElement="{a}" startConnector="{b}" endElement="{c}" '
                f'endConnector="{d}"/>' for a, b, c, d in connections]
        out.append("    </ssd:Connections>")
    # ssd:Annotations is the last child of an ssd:System in the SSP 1.0 schema.
    out += oms_annotation(h)
    out += ["  </ssd:System>",
            f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop!r}">',
            "    <ssd:Annotations>",
            f'      <ssc:Annotation type="{OSP_ANNOTATION}">',
            f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{base_step}"/></osp:Algorithm>',
            "      </ssc:Annotation>",
            "    </ssd:Annotations>",
            "  </ssd:DefaultExperiment>",
            "</ssd:SystemStructureDescription>", ""]
    return "\n".join(out)


def make_ssp(parameters, out, fmu_dir, name: str | None = None, seed: bool = True,
             fmi: int | None = None) -> Path:
    """Writes the SSP `out` from `parameters` (a parameters.json path or its dict) and the FMUs in
    `fmu_dir`; returns the path. `fmi` (2 or 3), when given, must be the FMUs' FMI version."""
    if not isinstance(parameters, dict):
        parameters = json.loads(Path(parameters).read_text())
    fmu_dir, out = Path(fmu_dir), Path(out)
    fmus = [fmu_dir / PLANT_FMU]
    if parameters.get("controller") is not None:
        fmus.append(fmu_dir / CONTROLLER_FMU)
    versions = {f.name: fmi_version(f) for f in fmus}
    if len(set(versions.values())) != 1 or (fmi is not None and set(versions.values()) != {int(fmi)}):
        want = "" if fmi is None else f" (FMI {fmi} asked for)"
        raise ValueError(f"FMI versions of the FMUs in {fmu_dir}: {versions}{want}")
    ssd = build_ssd(parameters, fmu_dir, name or out.stem, seed)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(fmu_dir / PLANT_FMU, f"resources/{PLANT_FMU}")
        if parameters.get("controller") is not None:
            z.write(fmu_dir / CONTROLLER_FMU, f"resources/{CONTROLLER_FMU}")
    return out


def fmpy_parameter_set(ssp):
    """The SSD's inline parameter bindings as the `parameter_set` fmpy's simulate_ssp takes."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd
    convert = {"Real": float, "Integer": int, "Boolean": lambda s: s.strip().lower() in ("true", "1")}
    ps = ParameterSet(name=PARAMETER_SET)
    for comp in find_components(read_ssd(str(ssp)).system):
        for binding in comp.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    ps.parameters.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                                                   value=convert[p.type](p.value)))
    return ps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Write an SSP of the formation FMUs from a parameters.json")
    ap.add_argument("parameters", help="parameters.json written by a master run")
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                    help="FMI version of the FMUs to pack (default 2)")
    ap.add_argument("--fmu-dir", help="folder of the FMUs (default target/fmu/fmi2 or target/fmu/fmi3)")
    ap.add_argument("--out", default="formation.ssp")
    ap.add_argument("--name", help="SSD name (default: the output file's stem)")
    ap.add_argument("--no-seed", action="store_true",
                    help="do not seed the controller inputs with the plant's initial outputs")
    args = ap.parse_args(argv)
    fmu_dir = args.fmu_dir or f"target/fmu/fmi{args.fmi}"
    path = make_ssp(args.parameters, args.out, fmu_dir, args.name, seed=not args.no_seed, fmi=args.fmi)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
