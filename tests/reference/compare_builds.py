"""Bitwise comparison of every output of the paper's runs (Figs. 10 and 11, sections, the torque
FMU, lift-off, rest) between two FMU builds: python3 tests/reference/compare_builds.py OLD_DIR NEW_DIR
(each holding TrackedVehicle.fmu and TrackedVehicleTorque.fmu). Exit status: the runs that differ."""
import sys, numpy as np
from fmpy import simulate_fmu, read_model_description
base, new = sys.argv[1], sys.argv[2]
def omegas(n, vn, rs=0.3):
    on = vn / rs; d = on * (n - 1) / (n + 1); return on + d, on - d
runs = []
for vn in (1.0, 5.6):
    ol, orr = omegas(1.69, vn)
    for ns in (0, 10):
        runs.append(("TrackedVehicle", dict(omegaLeft=ol, omegaRight=orr, nSections=ns, u=vn), 20.0))
runs.append(("TrackedVehicleTorque", dict(driveTorqueLeft=900.0, driveTorqueRight=300.0), 20.0))
runs.append(("TrackedVehicleTorque", dict(driveTorqueLeft=2000.0, driveTorqueRight=-500.0, nSections=10, cgHeight=3.0), 10.0))
runs.append(("TrackedVehicle", dict(omegaLeft=20.0, omegaRight=11.0, cgHeight=3.0), 10.0))
runs.append(("TrackedVehicle", dict(omegaLeft=0.0, omegaRight=0.0), 5.0))
bad = 0
for model, sv, t in runs:
    md = read_model_description(f"{base}/{model}.fmu")
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    res = [simulate_fmu(f"{d}/{model}.fmu", stop_time=t, output_interval=0.01, start_values=sv,
                        output=outs, fmi_type="CoSimulation") for d in (base, new)]
    same = all(np.ascontiguousarray(res[0][n]).tobytes() == np.ascontiguousarray(res[1][n]).tobytes() for n in outs)
    print(model, sv, len(res[0]), "points x", len(outs), "outputs:", "bit-identical" if same else "DIFFERENT")
    bad += not same
sys.exit(bad)
