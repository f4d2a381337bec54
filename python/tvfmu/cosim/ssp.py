"""An SSP 1.0 description (.ssp: a zip with SystemStructure.ssd and the FMUs under resources/)
of the coupled drivetrain + vehicle system, for tools that read SSP (libcosim reads it too:
``CosimExecution.from_ssp_file``). Parameters go in as an inline ssv:ParameterSet per component.

    python -m tvfmu.cosim.ssp {speed|torque} out.ssp
"""
import argparse
import sys
import zipfile
from xml.sax.saxutils import quoteattr

from ..fmu import main_guard, read_model_description
from .systems import System, fmu_path

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _params(p):
    out = []
    for k, v in p.items():
        if isinstance(v, bool):
            val = f'<ssv:Boolean value="{str(v).lower()}"/>'
        elif k == "nSections":
            val = f'<ssv:Integer value="{int(v)}"/>'
        else:
            val = f'<ssv:Real value="{float(v)!r}"/>'
        out.append(f'              <ssv:Parameter name={quoteattr(k)}>{val}</ssv:Parameter>')
    return "\n".join(out)


def write_ssp(system: System, path, step=0.01, t_end=8.0):
    comps, fmus = [], []
    for name, mid, params in (("drive", system.drive_id, system.drive_params()),
                              ("vehicle", system.vehicle_id, system.vehicle_params())):
        md = read_model_description(fmu_path(mid))
        used = {c.src_var for c in system.connections if c.src == name}
        used |= {c.dst_var for c in system.connections if c.dst == name}
        conns = "\n".join(
            f'          <ssd:Connector name="{v.name}" kind="{v.causality}"><ssc:Real/></ssd:Connector>'
            for v in md.modelVariables if v.name in used)
        comps.append(f'''      <ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="resources/{mid}.fmu">
        <ssd:Connectors>
{conns}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="{name}-parameters">
              <ssv:Parameters>
{_params(params)}
              </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>''')
        fmus.append(mid)
    links = "\n".join(f'      <ssd:Connection startElement="{c.src}" startConnector="{c.src_var}" '
                      f'endElement="{c.dst}" endConnector="{c.dst_var}"/>' for c in system.connections)
    ssd = f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}" version="1.0" name="DriveVehicle_{system.causality}">
  <ssd:System name="DriveVehicle_{system.causality}" description="Drivetrain + tracked vehicle, {system.causality} causality">
    <ssd:Elements>
{chr(10).join(comps)}
    </ssd:Elements>
    <ssd:Connections>
{links}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{t_end!r}"/>
</ssd:SystemStructureDescription>
'''
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for mid in fmus:
            z.write(fmu_path(mid), f"resources/{mid}.fmu")
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m tvfmu.cosim.ssp", description=__doc__.split("\n")[0])
    ap.add_argument("causality", choices=("speed", "torque"), help="which pair of FMUs to couple")
    ap.add_argument("out", help="the .ssp file to write")
    a = ap.parse_args(argv)
    print(f"wrote {write_ssp(System(a.causality), a.out)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main_guard("python -m tvfmu.cosim.ssp", main))
