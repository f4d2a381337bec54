"""Every platform's binary, run (docs/platforms.md): each FMU carries binaries/linux64 and
binaries/win64 (scripts/build-fmu), the aarch64-linux library lies beside them; the linux
libraries need glibc <= 2.17; the win64 DLL needs only Windows 10 system DLLs and exports exactly
the FMI 2.0 CS API; one GUID serves every platform. A C host built from one source for each
platform (tests/c/trajectory.c; win64 under wine, aarch64 under qemu-user) runs the same plans:
the Fig. 10 and Fig. 11 turns, a varied-input run, an FMU-state save/restore and bad calls; the
results agree with linux64's to 1e-12 relative. A state serialized on one platform continues the
same trajectory on another. tests/c/host.c (the misuse checks) runs on each platform too.

Without the cross binaries (scripts/build-fmu --native) these tests skip, unless
TVFMU_PLATFORMS_REQUIRED=1 (scripts/test sets it), when they fail."""

import math
import os
import re
import shutil
import struct
import subprocess
import zipfile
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

    def build(platform, source):
        cc, run, env = platforms[platform]
        exe = d / f"{Path(source).stem}-{platform}{'.exe' if platform == 'win64' else ''}"
        if not exe.exists():
            subprocess.run([cc[0], "-O1", "-Wall", "-Werror", "-o", str(exe),
                            str(ROOT / "tests/c" / source), f"-I{headers}", *cc[1:], "-lm"],
                           check=True)
        return run + [str(exe)], env

    return build


def native_path(platform, path):
    """A path as the host on `platform` names it (wine: the Z: drive)."""
    return "Z:" + str(path).replace("/", "\\") if platform == "win64" else str(path)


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

    wl, wr = sprocket_speeds(n, Vn)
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


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
def test_platform_runs_agree_with_linux64(hosts, libs, linux64_runs, platform, tmp_path):
    worst = {}
    for name, (plan, model, want) in linux64_runs.items():
        if platform == "win64":
            lib = plan.parent / f"binaries/win64/{model}.dll"
            if model == "TrackedVehicle":
                lib = libs["win64"]
        else:
            lib = libs["aarch64-linux"]
        p = run_host(hosts, platform, "trajectory.c", lib, plan)
        assert p.returncode == 0 and p.stdout.endswith("END\n"), p.stdout[-3000:] + p.stderr[-2000:]
        worst[name] = assert_agree(parse(p.stdout), want, f"{platform} {name}")
    print(f"{platform}: largest relative difference from linux64 per plan: {worst}")
    # Beyond the 1e-12: one math library on every platform (src/one_libm.rs) makes the bits
    # the same; a difference means a math function that still comes from the platform.
    assert set(worst.values()) == {0.0}, worst


@pytest.mark.parametrize("there", ["win64", "aarch64-linux"])
def test_fmu_state_moves_between_platforms(hosts, libs, tmp_path, there):
    """Saved on linux64, restored on `there` (and back), the run continues as it would have."""
    head = fixed_steer(1.69, 5.6, 2.0)
    tail = ["steps 150 0.01"]
    for src, dst in (("linux64", there), (there, "linux64")):
        blob = tmp_path / f"state-{src}.bin"
        writer = tmp_path / f"write-{src}.txt"
        writer.write_text("\n".join(head + ["save", f"write {native_path(src, blob)}"] + tail) + "\n")
        reader = tmp_path / f"read-{dst}.txt"
        reader.write_text("\n".join(plan_start("TrackedVehicle")
                                    + [f"read {native_path(dst, blob)}"] + tail) + "\n")
        a = run_host(hosts, src, "trajectory.c", libs[src], writer)
        assert a.returncode == 0, a.stdout[-2000:] + a.stderr[-2000:]
        b = run_host(hosts, dst, "trajectory.c", libs[dst], reader)
        assert b.returncode == 0, b.stdout[-2000:] + b.stderr[-2000:]
        # The reader starts from the default start values: only the restored state makes its
        # run the writer's continuation.
        want = [r for r in parse(a.stdout) if r[0] == "T"][-150:]
        got = [r for r in parse(b.stdout) if r[0] == "T"]
        assert len(got) == 150
        assert_agree(got, want, f"state {src} -> {dst}")


# -- compatibility information ---------------------------------------------------------------------

def test_vendor_files_pass_fmpys_validator(tmp_path):
    """scripts/vendor-files writes the cross-check layout; fmpy's own validator accepts it."""
    import sys

    for m in MODELS:
        fmu(m)
    subprocess.run([sys.executable, str(ROOT / "scripts/vendor-files"), str(tmp_path)], check=True,
                   capture_output=True, timeout=600)
    p = subprocess.run([sys.executable, "-m", "fmpy.cross_check.validate_vendor_repo",
                        str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0 and "0 problems found" in p.stdout, p.stdout + p.stderr
    assert f"Validated {2 * len(MODELS)} FMUs" in p.stdout, p.stdout
    for platform in ("linux64", "win64"):
        d = tmp_path / "fmus/2.0/cs" / platform / "tracked-vehicle-fmu"
        (version,) = [v.name for v in d.iterdir()]
        for m in MODELS:
            files = {f.name for f in (d / version / m).iterdir()}
            assert files == {f"{m}.fmu", f"{m}_in.csv", f"{m}_ref.csv", f"{m}_ref.opt",
                             "ReadMe.md"}
            ref = (d / version / m / f"{m}_ref.csv").read_text().splitlines()
            # The reference moves: not a flat line of start values.
            assert len(ref) > 100 and len(set(r.split(",", 1)[1] for r in ref[1:])) > 50


# -- the C-API fuzzer on win64 ------------------------------------------------------------------

FUZZ_SEED = "5eed" * 16  # fixed: the same call sequences on every run
FUZZ_CASES = "200"  # call sequences per model: the same cases on every run


def test_fuzzer_runs_on_win64(hosts, tmp_path):
    """tests/fuzz_c_api.rs built for win64 and run under wine, seeded: random call sequences,
    bad input among them, never crash, and every error status comes with a log line there too."""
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
         " cargo test --quiet --target x86_64-pc-windows-gnu --test fuzz_c_api --no-run"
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


def test_merge_mode_adds_this_machines_platform(tmp_path):
    """scripts/build-fmu --merge (what a Mac runs for darwin64), here with linux64: an FMU
    without this platform gets this machine's library; one that has it is left alone."""
    src = fmu("TrackedVehicle")
    bare = tmp_path / "TrackedVehicle.fmu"
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(bare, "w") as out:
        for info in z.infolist():
            if not info.filename.startswith("binaries/linux64"):
                out.writestr(info, z.read(info))
    p = subprocess.run([str(ROOT / "scripts/build-fmu"), "--merge", str(bare)], cwd=ROOT,
                       capture_output=True, text=True, timeout=1200)
    assert p.returncode == 0, p.stdout + p.stderr
    native = (ROOT / "target/release/libtracked_vehicle.so").read_bytes()
    with zipfile.ZipFile(bare) as z:
        assert z.read("binaries/linux64/TrackedVehicle.so") == native
        assert "binaries/win64/TrackedVehicle.dll" in z.namelist()
        assert z.read("modelDescription.xml") == zipfile.ZipFile(src).read("modelDescription.xml")
    before = bare.read_bytes()
    p = subprocess.run([str(ROOT / "scripts/build-fmu"), "--merge", str(bare)], cwd=ROOT,
                       capture_output=True, text=True, timeout=1200)
    assert p.returncode != 0 and "not replaced" in p.stderr and bare.read_bytes() == before
