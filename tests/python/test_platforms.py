"""Every platform's binary, run (docs/platforms.md): each FMU carries binaries/linux64 and
binaries/win64 (scripts/build-fmu), the aarch64-linux library lies beside them; the linux
libraries need glibc <= 2.17; the win64 DLL needs only Windows 10 system DLLs and exports exactly
the FMI 2.0 (CS and ME) and FMI 3.0 APIs; one GUID serves every platform. A C host built from one
source for each platform (tests/c/trajectory.c; win64 under wine, aarch64 under qemu-user) runs
the same plans: the Fig. 10 and Fig. 11 turns, a varied-input run, an FMU-state save/restore and
bad calls; the results agree with linux64's to 1e-12 relative. A state serialized on one platform
continues the same trajectory on another. tests/c/host.c (the misuse checks) runs on each
platform too.

FMI 3.0 the same way: tests/c/trajectory3.c runs the FMI 3.0 FMUs' x86_64-linux, x86_64-windows
and aarch64-linux binaries (the same three libraries): the same Co-Simulation plans (their steps
bit-identical to FMI 2.0's of the platform), Model Exchange driven by the host's RK4 and Euler
with event handling (a lift-off), directional derivatives (zero where <ModelStructure> lists no
dependency), FMU states saved, serialized, deserialized and restored, traced logging, and misuses
(unknown value references, NULL arrays, wrong states, the other interface's functions), each an
fmi3Error with one log line; every platform agrees with x86_64-linux to 1e-12 relative, and an
FMI 3.0 FMU state moves between platforms as an FMI 2.0 one does.

Without the cross binaries (scripts/build-fmu --native) these tests skip, unless
TVFMU_PLATFORMS_REQUIRED=1 (scripts/test sets it), when they fail."""

import functools
import math
import os
import re
import shutil
import struct
import subprocess
import threading
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from conftest import fmi2_functions, fmi2_headers, fmi3_functions

ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
MODELS = ["TrackedVehicle", "TrackedVehicleTorque", "Drivetrain", "DrivetrainTorque"]
GLIBC_FLOOR = (2, 17)
REL = 1e-12
# C math functions a platform's libm would answer differently in the last bits.
MATH = {"sin", "cos", "tan", "sincos", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p",
        "pow", "atan", "atan2", "asinh", "acosh", "atanh", "sinh", "cosh", "tanh", "cbrt", "hypot",
        "_hypot"}
# What a Windows 10 machine has: system DLLs only, no MinGW runtime (libgcc_s, libwinpthread).
WINDOWS10_DLLS = {"kernel32.dll", "ntdll.dll", "bcryptprimitives.dll", "advapi32.dll",
                  "msvcrt.dll", "ws2_32.dll", "userenv.dll", "bcrypt.dll", "shell32.dll",
                  "ole32.dll", "secur32.dll", "api-ms-win-core-synch-l1-2-0.dll"}
# Per unit of an input: offset and amplitude of its sine in the varied-input runs (sprocket
# speeds for a few m/s, drive torques that move the vehicle, a steer ratio that turns).
SIGNAL = {"rad/s": (12.0, 4.0), "N.m": (1500.0, 1500.0), "m/s": (4.0, 1.5), "1": (1.4, 0.3)}
CACHE = Path(os.environ.get("TVFMU_CROSS_CACHE",
                            Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
                            / "tvfmu-cross"))


def need(what, ok):
    if not ok:
        if os.environ.get("TVFMU_PLATFORMS_REQUIRED") == "1":
            pytest.fail(f"missing: {what}")
        pytest.skip(f"missing: {what} (scripts/build-fmu builds and installs it)")


def fmu(model):
    path = FMU_DIR / f"{model}.fmu"
    need(path, path.exists())
    return path


def need_win64(model):
    """The FMU, where it carries its win64 binary (what the full scripts/build-fmu installs)."""
    with zipfile.ZipFile(fmu(model)) as z:
        need(f"binaries/win64 in {model}.fmu", f"binaries/win64/{model}.dll" in z.namelist())
    return fmu(model)


def guid_of(model):
    with zipfile.ZipFile(fmu(model)) as z:
        return re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)


def objdump(*args):
    tool = shutil.which("objdump")
    need("objdump (binutils)", tool)
    return subprocess.run([tool, *map(str, args)], capture_output=True, text=True,
                          check=True).stdout


# -- the binaries: where they are, what they need ------------------------------------------------

@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    """{platform: library path} of TrackedVehicle.fmu (aarch64-linux from beside the FMUs)."""
    d = tmp_path_factory.mktemp("libs")
    with zipfile.ZipFile(fmu("TrackedVehicle")) as z:
        names = set(z.namelist())
        need("binaries/win64 in TrackedVehicle.fmu", "binaries/win64/TrackedVehicle.dll" in names)
        z.extractall(d, [n for n in names if n.startswith("binaries/")])
    aarch64 = FMU_DIR / "aarch64-linux" / "libtracked_vehicle.so"
    need(aarch64, aarch64.exists())
    return {"linux64": d / "binaries/linux64/TrackedVehicle.so",
            "win64": d / "binaries/win64/TrackedVehicle.dll", "aarch64-linux": aarch64}


@pytest.mark.parametrize("model", MODELS)
def test_each_fmu_carries_linux64_and_win64(model):
    with zipfile.ZipFile(fmu(model)) as z:
        elf = z.read(f"binaries/linux64/{model}.so")
        need(f"binaries/win64 in {model}.fmu", f"binaries/win64/{model}.dll" in z.namelist())
        pe = z.read(f"binaries/win64/{model}.dll")
    # ELF, 64-bit, x86-64 (e_machine 62); PE32+ for x86-64 (machine 0x8664).
    assert elf[:5] == b"\x7fELF\x02" and struct.unpack_from("<H", elf, 18)[0] == 62
    assert pe[:2] == b"MZ"
    at = struct.unpack_from("<I", pe, 0x3C)[0]
    assert pe[at:at + 4] == b"PE\0\0" and struct.unpack_from("<H", pe, at + 4)[0] == 0x8664


@pytest.mark.parametrize("platform", ["linux64", "aarch64-linux"])
def test_linux_libraries_need_glibc_2_17_at_most(libs, platform):
    text = objdump("-T", libs[platform])
    versions = {tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_(\d+(?:\.\d+)+)", text)}
    assert versions, "no GLIBC symbol versions found: not a glibc-linked library?"
    assert max(versions) <= GLIBC_FLOOR, sorted(versions)
    # The math functions are the library's own (src/one_libm.rs), none from the system's libm.
    imported = set(re.findall(r"\*UND\*\s+\S+\s+\S+\s+(\w+)", text))
    assert "malloc" in imported and not imported & MATH, imported & MATH


def test_win64_dll_imports_only_windows10_system_dlls(libs):
    text = objdump("-p", libs["win64"])
    imported = {m.lower() for m in re.findall(r"DLL Name: (\S+)", text)}
    assert "kernel32.dll" in imported
    assert imported <= WINDOWS10_DLLS, imported - WINDOWS10_DLLS
    functions = set(re.findall(r"^\s+[0-9a-f]+\s+\d+\s+(\w+)$", text, re.M))
    assert "calloc" in functions and not functions & MATH, functions & MATH


def test_win64_dll_exports_exactly_the_fmi_api(libs):
    text = objdump("-p", libs["win64"])
    table = text.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    exported = sorted(re.findall(r"\]\s+(\S+)", table))
    # One binary serves both interfaces every FMU declares, and FMI 3.0.
    fmi2 = [s for s in exported if s.startswith("fmi2")]
    assert fmi2 == sorted(fmi2_functions("Co-Simulation", "Model Exchange"))
    assert sorted(set(exported) - set(fmi2)) == sorted(fmi3_functions())  # and nothing else


# -- running them ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    """{platform: (command prefix, compile function)}: how to build and run a C host."""
    headers = fmi2_headers()
    need("fmi-sys's FMI 2.0 headers in the cargo registry", headers)
    headers3 = Path(headers).parent.parent / "fmi-standard3" / "headers"
    need("fmi-sys's FMI 3.0 headers in the cargo registry", headers3.is_dir())
    d = tmp_path_factory.mktemp("hosts")
    wine = shutil.which("wine")
    qemu = shutil.which("qemu-aarch64")
    for tool in ("x86_64-w64-mingw32-gcc", "aarch64-linux-gnu-gcc", "cc"):
        need(tool, shutil.which(tool))
    need("wine", wine)
    need("qemu-aarch64", qemu)
    # The stand-in for the bcryptprimitives.dll that wine 8.0 lacks, beside the win64 hosts.
    subprocess.run(["x86_64-w64-mingw32-gcc", "-O2", "-shared", "-o", str(d / "bcryptprimitives.dll"),
                    str(ROOT / "tests/c/win/bcryptprimitives.c"), "-ladvapi32"], check=True)
    prefix = CACHE / "wineprefix"
    prefix.mkdir(parents=True, exist_ok=True)
    wine_env = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEDLLOVERRIDES":
                "mscoree,mshtml="}
    platforms = {
        "linux64": (["cc", "-ldl"], [], None),
        "win64": (["x86_64-w64-mingw32-gcc", f"-I{ROOT / 'tests/c/win'}",
                   "-D__USE_MINGW_ANSI_STDIO=1", "-static"], [wine], wine_env),
        "aarch64-linux": (["aarch64-linux-gnu-gcc", "-ldl"],
                          [qemu, "-L", "/usr/aarch64-linux-gnu"], None),
    }

    lock = threading.Lock()  # hosts run two at a time (in_parallel): one builds, the other waits
    def build(platform, source):
        cc, run, env = platforms[platform]
        exe = d / f"{Path(source).stem}-{platform}{'.exe' if platform == 'win64' else ''}"
        with lock:
            if not exe.exists():
                subprocess.run([cc[0], "-O1", "-Wall", "-Werror", "-o", str(exe),
                                str(ROOT / "tests/c" / source), f"-I{headers}", f"-I{headers3}",
                                *cc[1:], "-lm"], check=True)
        return run + [str(exe)], env

    # One wineserver for the module, and wine's services started once without our pipes: each
    # host then ends when it does (about 2.5 s sooner: else its wineserver and services start
    # with it and hold its output open until they time out).
    wineserver = shutil.which("wineserver")
    if wineserver:
        subprocess.run([wineserver, "-p"], env=wine_env)
        subprocess.run([wine, "winepath", "-w", "/"], env=wine_env, stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    yield build
    if wineserver:
        subprocess.run([wineserver, "-k"], env=wine_env)


def native_path(platform, path):
    """A path as the host on `platform` names it (wine: the Z: drive)."""
    return "Z:" + str(path).replace("/", "\\") if platform == "win64" else str(path)


def in_parallel(job, items):
    """{name: rows} of `job(item) -> (name, rows)` over `items`, two processes at a time (a
    wine or qemu host spends most of its time starting up)."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(job, items))


def run_host(hosts, platform, source, *args, timeout=900):
    cmd, env = hosts(platform, source)
    p = subprocess.run(cmd + [native_path(platform, a) if isinstance(a, Path) else a for a in args],
                       capture_output=True, text=True, timeout=timeout, env=env)
    return p


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
def test_c_host_misuse_checks(hosts, libs, platform):
    """tests/c/host.c, unchanged: a simulation, every misuse one error line, state round trip."""
    p = run_host(hosts, platform, "host.c", libs[platform], guid_of("TrackedVehicle"))
    assert p.returncode == 0 and "OK: 0 failures" in p.stdout, p.stdout[-4000:] + p.stderr[-2000:]


# -- plans for tests/c/trajectory.c ---------------------------------------------------------------

def variables(model):
    from fmpy import read_model_description

    md = read_model_description(str(fmu(model)))
    return md, {v.name: v for v in md.modelVariables}


def plan_start(model, start=(), inputs=()):
    """Instantiate, set start values, initialise with the default experiment's tolerance."""
    md, by_name = variables(model)
    lines = [f"inst {md.guid}"]
    lines += [f"set {by_name[k].valueReference} {v!r}" for k, v in start]
    lines += [f"setup {float(md.defaultExperiment.tolerance)!r} 0.0", "init"]
    lines += [f"set {by_name[k].valueReference} {v!r}" for k, v in inputs]
    outs = [v.valueReference for v in md.modelVariables
            if v.type == "Real" and v.causality == "output"][:64]
    return lines + ["exit", "watch " + " ".join(map(str, outs))]


def fixed_steer(n, Vn, seconds, h=0.01):
    from tvfmu.kinematics import sprocket_speeds

    _, by_name = variables("TrackedVehicle")
    wl, wr = sprocket_speeds(n, Vn, float(by_name["sprocketRadius"].start))
    return plan_start("TrackedVehicle", start=[("u", Vn)],
                      inputs=[("omegaLeft", wl), ("omegaRight", wr)]) + [
        f"steps {round(seconds / h)} {h!r}"]


def varied(model, seconds=6.0, h=0.01, every=0.25):
    """Each input a different slow sine around its start value, set every `every` seconds."""
    md, by_name = variables(model)
    ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    lines = plan_start(model, start=[("u", 3.0)] if model.startswith("TrackedVehicle") else ())
    k = round(every / h)
    for j in range(round(seconds / every)):
        t = j * every
        for i, v in enumerate(ins):
            base, amp = SIGNAL.get(v.unit or "", (float(v.start or 0.0), 0.5))
            lines.append(f"set {v.valueReference} {base + amp * math.sin(0.9 * t + 1.3 * i)!r}")
        lines.append(f"steps {k} {h!r}")
    return lines


def save_restore_bad(model, h=0.01):
    """Save, run on, restore, run the same steps again; then bad calls (each one error line)."""
    md, by_name = variables(model)
    ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    lines = varied(model, seconds=1.0) + ["save", "steps 50 0.01", "restore", "steps 50 0.01"]
    lines += [f"set {ins[0].valueReference} nan", f"set {ins[0].valueReference} inf",
              "set 4000000000 1.0", "steps 1 -0.01", "terminate", "steps 1 0.01", "reset",
              "setup 1e-6 0.0", "init", "exit", "steps 3 0.01"]
    return lines


PLANS = {
    "fig10": lambda: fixed_steer(1.69, 1.0, 35.0),
    "fig11": lambda: fixed_steer(1.69, 5.6, 30.0),
    "save_restore_bad": lambda: save_restore_bad("TrackedVehicle"),
    **{f"varied_{m}": (lambda m=m: varied(m)) for m in MODELS},
}


def parse(stdout):
    """[(kind, exact fields, values)]: values are the doubles of the T lines."""
    rows = []
    for line in stdout.splitlines():
        if line.startswith("T "):
            f = line.split()
            rows.append(("T", tuple(f[1:3]),
                         [struct.unpack("<d", struct.pack("<Q", int(x, 16)))[0] for x in f[3:]]))
        else:
            rows.append((line, (), []))
    return rows


def assert_agree(got, want, what):
    assert len(got) == len(want), f"{what}: {len(got)} lines, linux64 {len(want)}"
    worst = 0.0
    for i, (g, w) in enumerate(zip(got, want)):
        assert g[:2] == w[:2], f"{what}, line {i}: {g[:2]} != linux64's {w[:2]}"
        for a, b in zip(g[2], w[2]):
            assert math.isfinite(a) == math.isfinite(b), f"{what}, line {i}: {a} vs {b}"
            if a != b:
                err = abs(a - b) / max(abs(a), abs(b))
                worst = max(worst, err)
                assert err <= REL, f"{what}, line {i}: {a!r} vs linux64's {b!r} ({err:.1e})"
    return worst


@pytest.fixture(scope="module")
def linux64_runs(hosts, libs, tmp_path_factory):
    d = tmp_path_factory.mktemp("plans")
    out = {}
    for name, make in PLANS.items():
        plan = d / f"{name}.txt"
        plan.write_text("\n".join(make()) + "\n")
        model = name.split("_", 1)[1] if name.startswith("varied_") else "TrackedVehicle"
        lib = libs["linux64"] if model == "TrackedVehicle" else extract(model, d)
        p = run_host(hosts, "linux64", "trajectory.c", lib, plan)
        assert p.returncode == 0 and p.stdout.endswith("END\n"), p.stdout[-3000:] + p.stderr
        out[name] = (plan, model, parse(p.stdout))
    return out


def extract(model, d):
    """The library of `model` (the FMU's binaries; aarch64: the one library of all models)."""
    with zipfile.ZipFile(fmu(model)) as z:
        z.extract(f"binaries/linux64/{model}.so", d)
        z.extract(f"binaries/win64/{model}.dll", d)
    return d / f"binaries/linux64/{model}.so"


def test_linux64_plans_are_meaningful(linux64_runs):
    """The reference runs themselves: instantiated with the FMU's GUID, stepped, bad calls
    refused with one log line each."""
    for name, (_, _, rows) in linux64_runs.items():
        assert rows[0][0] == "I ok", name
        steps = [r for r in rows if r[0] == "T"]
        assert len(steps) >= 100 and all(r[1] == ("0", "0") for r in steps[:100]), name
    rows = linux64_runs["save_restore_bad"][2]
    logs = [r[0] for r in rows if r[0].startswith("L ")]
    assert len(logs) >= 5 and all(line.startswith("L 3 ") for line in logs), logs
    # The restored run repeats the 50 steps after the save exactly (100 steps before it).
    t = [r for r in rows if r[0] == "T"]
    assert len(t) == 205
    assert [r[2] for r in t[100:150]] == [r[2] for r in t[150:200]]


@pytest.fixture(scope="module")
def platform_runs(hosts, libs, linux64_runs):
    """{plan: rows} of trajectory.c on a platform, run once per platform (on first use)."""

    @functools.cache
    def run(platform):
        def one(item):
            name, (plan, model, _) = item
            if platform == "win64":
                lib = plan.parent / f"binaries/win64/{model}.dll"
                if model == "TrackedVehicle":
                    lib = libs["win64"]
            else:
                lib = libs["aarch64-linux"]
            p = run_host(hosts, platform, "trajectory.c", lib, plan)
            assert p.returncode == 0 and p.stdout.endswith("END\n"), \
                p.stdout[-3000:] + p.stderr[-2000:]
            return name, parse(p.stdout)
        return in_parallel(one, linux64_runs.items())

    return run


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
def test_platform_runs_agree_with_linux64(linux64_runs, platform_runs, platform):
    worst = {}
    for name, rows in platform_runs(platform).items():
        worst[name] = assert_agree(rows, linux64_runs[name][2], f"{platform} {name}")
    print(f"{platform}: largest relative difference from linux64 per plan: {worst}")
    # Beyond the 1e-12: one math library on every platform (src/one_libm.rs) makes the bits
    # the same; a difference means a math function that still comes from the platform.
    assert set(worst.values()) == {0.0}, worst


@pytest.mark.parametrize("host", ["trajectory.c", "trajectory3.c"])
@pytest.mark.parametrize("there", ["win64", "aarch64-linux"])
def test_fmu_state_moves_between_platforms(hosts, libs, request, tmp_path, there, host):
    """Saved on linux64, restored on `there` (and back), the run continues as it would have;
    through FMI 2.0 (trajectory.c) and FMI 3.0 (trajectory3.c, the FMI 3.0 FMU's binaries)."""
    plan, lib = (lambda lines: lines), libs
    if host == "trajectory3.c":
        libs3 = request.getfixturevalue("libs3")
        plan = lambda lines: as_fmi3("TrackedVehicle", lines)  # noqa: E731
        lib = {p: libs3[p, "TrackedVehicle"] for p in FMI3_FOLDER}
    head = plan(fixed_steer(1.69, 5.6, 2.0))
    tail = ["steps 150 0.01"]
    for src, dst in (("linux64", there), (there, "linux64")):
        blob = tmp_path / f"state-{src}.bin"
        writer = tmp_path / f"write-{src}.txt"
        writer.write_text("\n".join(head + ["save", f"write {native_path(src, blob)}"] + tail) + "\n")
        reader = tmp_path / f"read-{dst}.txt"
        reader.write_text("\n".join(plan(plan_start("TrackedVehicle"))
                                    + [f"read {native_path(dst, blob)}"] + tail) + "\n")
        a = run_host(hosts, src, host, lib[src], writer)
        assert a.returncode == 0, a.stdout[-2000:] + a.stderr[-2000:]
        b = run_host(hosts, dst, host, lib[dst], reader)
        assert b.returncode == 0, b.stdout[-2000:] + b.stderr[-2000:]
        # The reader starts from the default start values: only the restored state makes its
        # run the writer's continuation.
        want = [r for r in parse(a.stdout) if r[0] == "T"][-150:]
        got = [r for r in parse(b.stdout) if r[0] == "T"]
        assert len(got) == 150
        assert_agree(got, want, f"state {src} -> {dst}")


# -- FMI 3.0: tests/c/trajectory3.c on every platform ---------------------------------------------

FMI3_FOLDER = {"linux64": "x86_64-linux", "win64": "x86_64-windows",
               "aarch64-linux": "aarch64-linux"}


def fmu3(model):
    path = FMU_DIR / "fmi3" / f"{model}.fmu"
    need(path, path.exists())
    return path


@pytest.fixture(scope="module")
def libs3(tmp_path_factory):
    """{(platform, model): that platform's library in the FMI 3.0 FMU of the model}."""
    d = tmp_path_factory.mktemp("libs3")
    out = {}
    for model in MODELS:
        with zipfile.ZipFile(fmu3(model)) as z:
            for platform, folder in FMI3_FOLDER.items():
                name = f"binaries/{folder}/{model}.{'dll' if platform == 'win64' else 'so'}"
                need(f"{name} in fmi3/{model}.fmu", name in z.namelist())
                out[platform, model] = Path(z.extract(name, d))
    return out


def as_fmi3(model, lines, interface="cs", method="rk4"):
    """An FMI 2.0 plan for trajectory3.c: instantiated with the FMI 3.0 FMU's
    instantiationToken (which names the same variables by the same value references); for
    Model Exchange, Event Mode left after initialisation and the steps the host's `method`."""
    from fmpy import read_model_description

    md3 = read_model_description(str(fmu3(model)))
    _, by_name = variables(model)
    for v in md3.modelVariables:
        assert v.name not in by_name or v.valueReference == by_name[v.name].valueReference, v.name
    out = []
    for line in lines:
        if line.startswith("inst "):
            line = f"{interface} {md3.instantiationToken}"
        elif line.startswith("steps ") and interface == "me":
            line = f"{method} " + line.split(" ", 1)[1]
        out.append(line)
        if line.startswith("watch ") and interface == "me":
            out.append("events")
    return out


def jacobian_plan(model, interface):
    """A varied run, then the directional derivatives (CS: of the outputs on the inputs; ME: of
    the state derivatives and outputs on the states and inputs), then 10 more steps."""
    md, _ = variables(model)
    ins = [v.valueReference for v in md.modelVariables
           if v.causality == "input" and v.type == "Real"]
    outs = [u.variable.valueReference for u in md.outputs if u.variable.type == "Real"][:32]
    states = [d.variable.derivative.valueReference for d in md.derivatives]
    ders = [d.variable.valueReference for d in md.derivatives]
    if interface == "cs":
        dd = f"dd {' '.join(map(str, outs))} / {' '.join(map(str, ins))}"
    else:
        dd = (f"dd {' '.join(map(str, ders + outs))} / {' '.join(map(str, states + ins))}")
    return as_fmi3(model, varied(model, seconds=1.0) + [dd, "steps 10 0.01"], interface)


def misuse_plan(interface):
    """Save, run on, serialize-deserialize-restore, run the same steps again; then misuses of
    each kind, each an fmi3Error with one log line, after which the instance is in state Error
    (FMI 3.0.2, section 2.2.4) and the saved FMU state restores it; after fmi3Terminate and a
    misuse, fmi3Reset makes it run again."""
    lines = as_fmi3("TrackedVehicle", varied("TrackedVehicle", seconds=0.5), interface)
    step = "steps" if interface == "cs" else "rk4"
    lines += ["save", f"{step} 20 0.01", "roundtrip", f"{step} 20 0.01"]
    # Unknown value references (set, get, derivative), NULL arrays, wrong states, and the other
    # interface's functions.
    bad = ["set 4000000000 1.0", "get 4000000000", "getnull", "setnull", "dd 4000000000 / 0",
           "exit", "init", *(["rk4 1 0.01", "events"] if interface == "cs"
                             else ["steps 1 0.01", "events"])]
    for line in bad:
        lines += [line, "restore", f"{step} 1 0.01"]
    again = ["reset", "setup 1e-6 0.0", "init", "exit"] + (["events"] if interface == "me" else [])
    return lines + ["terminate", f"{step} 1 0.01"] + again + [f"{step} 3 0.01"]


def lift_off(interface):
    """TrackedVehicle turning hard with a high centre of mass: the inner track lifts off."""
    return as_fmi3("TrackedVehicle", plan_start(
        "TrackedVehicle", start=[("u", 6.0), ("cgHeight", 2.0)],
        inputs=[("omegaLeft", 30.0), ("omegaRight", 14.0)]) + ["steps 300 0.01"], interface)


PLANS3 = {
    **{f"cs_{name}": (lambda make=make, name=name: as_fmi3(
        name.split("_", 1)[1] if name.startswith("varied_") else "TrackedVehicle", make()))
       for name, make in PLANS.items()},
    "me_fig11": lambda: as_fmi3("TrackedVehicle", PLANS["fig11"](), "me"),
    "me_fig10_euler": lambda: as_fmi3("TrackedVehicle", PLANS["fig10"](), "me", "euler"),
    **{f"me_varied_{m}": (lambda m=m: as_fmi3(m, varied(m), "me")) for m in MODELS},
    "me_lift_off": lambda: lift_off("me"),
    "cs_lift_off": lambda: lift_off("cs"),
    **{f"{i}_jacobian_{m}": (lambda m=m, i=i: jacobian_plan(m, i))
       for m in MODELS for i in ("cs", "me")},
    "cs_misuse": lambda: misuse_plan("cs"),
    "me_misuse": lambda: misuse_plan("me"),
    # Every call traced to the host's logger (the messages' numbers formatted alike everywhere).
    **{f"{i}_logging": (lambda i=i: as_fmi3("TrackedVehicle", (lambda p: p[:1] + ["log"] + p[1:])(
        varied("TrackedVehicle", seconds=0.5)), i)) for i in ("cs", "me")},
}


def model_of(name):
    return next((m for m in sorted(MODELS, key=len, reverse=True) if name.endswith(m)),
                "TrackedVehicle")


@pytest.fixture(scope="module")
def runs3(hosts, libs3, tmp_path_factory):
    """{platform: {plan: rows}} of trajectory3.c, each platform run once (on first use)."""
    d = tmp_path_factory.mktemp("plans3")
    for name, make in PLANS3.items():  # each ends with fmi3Terminate (then fmi3FreeInstance)
        (d / f"{name}.txt").write_text("\n".join(make() + ["terminate"]) + "\n")

    @functools.cache
    def run(platform):
        def one(name):
            p = run_host(hosts, platform, "trajectory3.c", libs3[platform, model_of(name)],
                         d / f"{name}.txt")
            assert p.returncode == 0 and p.stdout.endswith("END\n"), \
                f"{platform} {name}:\n" + p.stdout[-3000:] + p.stderr[-2000:]
            return name, parse(p.stdout)
        return in_parallel(one, PLANS3)

    run.plans = d
    return run


def steps_of(rows):
    return [r for r in rows if r[0] == "T"]


def test_fmi3_x86_64_linux_runs_are_meaningful(runs3, linux64_runs):
    """The reference runs: every plan instantiated with the token and stepped; the FMI 3.0 CS
    trajectories are FMI 2.0's, bit for bit; ME agrees with CS; the directional derivatives are
    finite and not all zero; lift-off events are handled; each misuse is one fmi3Error with one
    log line naming the function; FMU states restore exactly."""
    runs = runs3("linux64")
    for name, rows in runs.items():
        assert rows[0][0] == "I ok" and rows[-2][0] == "S 0", name  # instantiated, terminated
        t = steps_of(rows)
        assert len(t) >= 20 and all(r[1] == ("0", "0") for r in t[:20]), name
        # An FMI 3.0 host reads FMI 3.0's names: of functions, arguments, interfaces.
        names2 = [r[0] for r in rows if r[0].startswith("L ")
                  and re.search(r"fmi2|vUnknown_ref|vKnown_ref|dvKnown|dvUnknown", r[0])]
        assert not names2, (name, names2)
    for name, (_, _, want) in linux64_runs.items():
        assert_agree(steps_of(runs[f"cs_{name}"]), steps_of(want), f"FMI 3 vs 2, {name}")
        assert [r[2] for r in steps_of(runs[f"cs_{name}"])] == [r[2] for r in steps_of(want)]
    # ME (the host's RK4, h = 10 ms) against CS (the FMU's integrator at the default tolerance).
    me, cs = steps_of(runs["me_fig11"])[-1], steps_of(runs["cs_fig11"])[-1]
    assert me[1] == cs[1] == ("0", "0") and me[2][0] == cs[2][0] == pytest.approx(30.0)
    n = len(cs[2])
    scale = max(abs(x) for x in cs[2][1:n])
    gap = max(abs(a - b) for a, b in zip(me[2][1:n], cs[2][1:n])) / scale
    print(f"ME (RK4, 10 ms) vs CS after the 30 s of Fig. 11: {gap:.1e} of scale")
    assert gap < 1e-6
    for m in MODELS:
        from fmpy import read_model_description

        md3 = read_model_description(str(fmu3(m)))
        deps = {u.variable.valueReference: {d.valueReference for d in u.dependencies}
                for u in md3.outputs + md3.derivatives}
        for i in ("cs", "me"):
            plan = (runs3.plans / f"{i}_jacobian_{m}.txt").read_text().splitlines()
            unknowns, knowns = (list(map(int, part.split())) for part in next(
                line for line in plan if line.startswith("dd "))[3:].split("/"))
            d = [r[0].split() for r in runs[f"{i}_jacobian_{m}"] if r[0].startswith("D ")]
            assert len(d) == len(knowns) and all(r[1] == "0" for r in d), (m, i)
            # Column j: the sensitivities to knowns[j]; zero where <ModelStructure> lists no
            # dependency, finite everywhere, and not all zero where it lists them.
            listed = []
            for known, row in zip(knowns, d):
                for unknown, x in zip(unknowns, row[2:]):
                    value = struct.unpack("<d", bytes.fromhex(x)[::-1])[0]
                    assert math.isfinite(value), (m, i, unknown, known)
                    if known in deps[unknown]:
                        listed.append(value)
                    else:
                        assert value == 0.0, (m, i, unknown, known, value)
            # (TrackedVehicleTorque's outputs depend on no input: CS lists none.)
            assert any(listed) or (i, m) == ("cs", "TrackedVehicleTorque"), (m, i)
    for i in ("cs", "me"):
        traced = [r[0] for r in runs[f"{i}_logging"] if r[0].startswith("L 0 logAll fmi3")]
        assert len(traced) > 50 and any("fmi3SetFloat64(" in line for line in traced), traced[:5]
    # Lift-off: an event indicator (the last two values of a T line) changes sign, and Event
    # Mode is entered for it after the one that leaves initialisation.
    events = [r[0] for r in runs["me_lift_off"] if r[0].startswith("E ")]
    assert len(events) >= 2 and all(e.split()[1] == "0" for e in events), events
    z = [r[2][-2:] for r in steps_of(runs["me_lift_off"])]
    assert any((a > 0) != (b > 0) for y, w in zip(z, z[1:]) for a, b in zip(y, w))
    for interface in ("cs", "me"):
        rows = runs[f"{interface}_misuse"]
        # The 20 steps after the save, again after the serialize-deserialize-set round trip,
        # and the first of them after each misuse and restore.
        t = steps_of(rows)
        # (one misuse is a step, of the other interface; one more after fmi3Terminate)
        assert len(t) == 50 + 20 + 20 + 9 + 1 + 1 + 3, interface
        assert [r[2] for r in t[50:70]] == [r[2] for r in t[70:90]], interface
        after = [r for r in t[90:100] if r[1] == ("0", "0")]
        assert len(after) == 9 and all(r[2] == t[50][2] for r in after), interface
        lines = [r[0] for r in rows]
        errors = [i for i, r in enumerate(rows) if r[1][:1] == ("3",)
                  or r[0].split()[:2] in (["S", "3"], ["G", "3"], ["E", "3"], ["D", "3"])]
        logs = [i for i, line in enumerate(lines) if line.startswith("L ")]
        assert len(errors) == 10, (interface, [lines[i] for i in errors])
        # Each error right after its one log line, which names an FMI 3.0 function.
        assert [i - 1 for i in errors] == logs, (interface, lines[-40:])
        assert all(lines[i].startswith("L 3 ") and " fmi3" in lines[i] for i in logs), logs
        assert steps_of(rows)[-1][1] == ("0", "0"), interface  # running again after fmi3Reset


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
def test_fmi3_platform_runs_agree_with_x86_64_linux(runs3, platform_runs, platform):
    """trajectory3.c on the platform's FMI 3.0 binary: every plan as on x86_64-linux (statuses
    and log lines exactly, values to 1e-12 relative, in fact bit for bit), and the CS
    trajectories as FMI 2.0's of the same platform (trajectory.c, the same binary)."""
    got, want = runs3(platform), runs3("linux64")
    worst = {name: assert_agree(got[name], want[name], f"{platform} FMI 3 {name}")
             for name in PLANS3}
    print(f"{platform} FMI 3.0: largest relative difference from x86_64-linux per plan: {worst}")
    assert set(worst.values()) == {0.0}, worst
    for name, rows in platform_runs(platform).items():
        assert_agree(steps_of(got[f"cs_{name}"]), steps_of(rows), f"{platform} FMI 3 vs 2 {name}")
        assert [r[2] for r in steps_of(got[f"cs_{name}"])] == [r[2] for r in steps_of(rows)]


# -- the C-API fuzzer on win64 ------------------------------------------------------------------

FUZZ_SEED = "5eed" * 16  # fixed: the same call sequences on every run
FUZZ_CASES = "200"  # call sequences per model: the same cases on every run


def test_fuzzer_runs_on_win64(hosts, tmp_path):
    """tests/fuzz_c_api/ built for win64 (through tests/c-api: without the fmi crate's
    dependencies) and run under wine, seeded: random call sequences, bad input among them,
    never crash, and every error status comes with a log line there too."""
    import json

    hosts("win64", "host.c")  # wine set up, and the stand-in DLL built
    # As scripts/build-fmu builds win64: rustup's std, else std (and test) from Debian's sources.
    build = subprocess.run(
        ["bash", "-c", ". scripts/setup-cross >&2 && std=() &&"
         " if [ $TVFMU_STD_x86_64_pc_windows_gnu = build-std ]; then"
         " export RUSTC_BOOTSTRAP=1 RUSTC=/usr/bin/rustc PATH=/usr/bin:$PATH;"
         " std=(-Zbuild-std=std,panic_unwind,test); fi && exec env"
         " BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu=-I$TVFMU_CLANG_INCLUDE"
         " CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=$PWD/scripts/mingw-link"
         " cargo test --quiet -p tvfmu-c-api-tests --target x86_64-pc-windows-gnu"
         " --test fuzz_c_api --no-run"
         " \"${std[@]}\" --message-format=json --target-dir target/cross/win64-test"],
        cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert build.returncode == 0, build.stderr[-3000:]
    exe = [json.loads(line)["executable"] for line in build.stdout.splitlines()
           if '"executable":"' in line and "fuzz_c_api" in line][-1]
    shutil.copy(Path(hosts("win64", "host.c")[0][-1]).parent / "bcryptprimitives.dll",
                Path(exe).parent)
    env = {**hosts("win64", "host.c")[1], "TVFMU_FUZZ_SEED": FUZZ_SEED,
           "TVFMU_FUZZ_CASES": FUZZ_CASES}
    p = subprocess.run([shutil.which("wine"), exe, "--test-threads=1", "--nocapture"],
                       capture_output=True, text=True, timeout=900, env=env)
    out = p.stdout + p.stderr
    assert p.returncode == 0 and "1 passed" in out, out[-4000:]
    calls = [int(n) for n in re.findall(r"fuzz: \w+: \d+ sequences, (\d+) calls in", out)]
    assert len(calls) == len(MODELS) and min(calls) > 1000, out[-2000:]
    print("\n".join(line for line in out.splitlines() if line.startswith("fuzz:")))
