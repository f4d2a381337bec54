"""Every script (scripts/*, .ci/run) answers --help at once: exit 0, its usage on stdout, no
set-up, build or install started, nothing written (in the folder it is called from, in $HOME,
in $TMPDIR or in the checkout). An unknown option is refused as early, with one line naming it.
cargo, rustc, rustup, pip, apt-get, sudo, dpkg-query, gcc and the cross compilers are stubs
that record any call."""

import os
import subprocess
import time

import pytest

from conftest import ROOT

SCRIPTS = sorted(p for p in [*(ROOT / "scripts").iterdir(), ROOT / ".ci" / "run"]
                 if p.is_file() and os.access(p, os.X_OK))
# What a script could start work with; each stub notes its call and fails.
STUBS = ["cargo", "rustc", "rustup", "cargo-zigbuild", "cargo-nextest", "pip", "pip3", "apt-get",
         "apt", "sudo", "dpkg-query", "gcc", "cc", "x86_64-w64-mingw32-gcc", "wine", "qemu-aarch64",
         "git", "unzip", "nice"]
# Folders the checkout's own tools write (and this test's own run may touch meanwhile).
NOT_SOURCES = {".git", "target", ".venv", ".pytest_cache"}
GUARD_S = 5  # a hang guard: help and refusals do no work, so they answer in well under a second


def name(script):
    return str(script.relative_to(ROOT))


def checkout_files():
    files = {}
    for dirpath, dirnames, filenames in os.walk(ROOT):
        if dirpath == str(ROOT):
            dirnames[:] = [d for d in dirnames if d not in NOT_SOURCES]
        for f in filenames:
            p = os.path.join(dirpath, f)
            files[p] = os.stat(p).st_mtime_ns
    return files


@pytest.fixture
def sandbox(tmp_path):
    """An empty working folder, $HOME and $TMPDIR, the stubs first on PATH; checks afterwards
    that nothing was written anywhere and no stub was called."""
    stubs, cwd, home, tmp = (tmp_path / d for d in ("stubs", "cwd", "home", "tmp"))
    for d in (stubs, cwd, home, tmp):
        d.mkdir()
    for tool in STUBS:
        (stubs / tool).write_text(f'#!/bin/sh\necho "{tool} $*" >> "{tmp_path}/called"\nexit 1\n')
        (stubs / tool).chmod(0o755)
    # No PYTHONDONTWRITEBYTECODE: a script that imports our Python must not leave a cache.
    env = {"PATH": f"{stubs}:/usr/bin:/bin", "HOME": str(home), "TMPDIR": str(tmp),
           "LANG": "C.UTF-8"}
    before = checkout_files()

    def run(script, *args):
        t0 = time.monotonic()
        try:
            p = subprocess.run([str(script), *args], cwd=cwd, env=env, capture_output=True,
                               text=True, timeout=GUARD_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{name(script)} {' '.join(args)} still running after {GUARD_S} s: "
                        "it started work")
        return p, time.monotonic() - t0

    yield run
    called = (tmp_path / "called").read_text() if (tmp_path / "called").exists() else ""
    assert called == "", f"started: {called}"
    for d in (cwd, home, tmp):
        assert list(d.iterdir()) == [], f"wrote into {d.name}: {list(d.iterdir())}"
    after = checkout_files()
    assert sorted(set(after) - set(before)) == [], "wrote into the checkout"
    assert [p for p in before if after.get(p) != before[p]] == [], "changed files of the checkout"


def test_every_script_is_found():
    names = {name(s) for s in SCRIPTS}
    assert {"scripts/run", "scripts/test", "scripts/build-fmu", "scripts/sanitize", "scripts/bench",
            "scripts/cosim", "scripts/setup", "scripts/setup-cross", "scripts/fmu-binaries",
            "scripts/vendor-files", "scripts/mingw-link", "scripts/check-reproducible",
            ".ci/run"} <= names


@pytest.mark.parametrize("flag", ["--help", "-h"])
@pytest.mark.parametrize("script", SCRIPTS, ids=name)
def test_help_says_what_and_how_and_does_nothing(sandbox, script, flag):
    p, _ = sandbox(script, flag)
    assert p.returncode == 0, p.stderr
    assert p.stderr == "", p.stderr
    # What it does and how it is called: a paragraph, and the command with its options.
    assert len(p.stdout.split()) >= 25, p.stdout
    assert name(script) in p.stdout, p.stdout
    assert "--help" in p.stdout or "-h," in p.stdout, p.stdout


# mingw-link hands every argument to gcc: it has no options of its own to refuse.
@pytest.mark.parametrize("script", [s for s in SCRIPTS if s.name != "mingw-link"], ids=name)
def test_an_unknown_option_is_one_line_before_any_work(sandbox, script):
    p, _ = sandbox(script, "--no-such-option")
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == "", p.stdout
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and "--no-such-option" in lines[0], p.stderr


def test_the_test_command_refuses_a_disk_without_room_in_one_line_before_any_work(sandbox,
                                                                                  tmp_path):
    """A disk with 1 MiB free (and nothing built yet): scripts/test says so and stops, where it
    would otherwise fail minutes into its builds."""
    stubs = tmp_path / "stubs"
    (stubs / "df").write_text("#!/bin/sh\necho 'Filesystem 1024-blocks Used Available Capacity "
                              "Mounted on'\necho '/dev/x 1000000 999000 1024 100% /x'\n")
    (stubs / "du").write_text("#!/bin/sh\nfor d in \"$@\"; do case \"$d\" in -*) ;; "
                              "*) echo \"0\t$d\" ;; esac; done\n")
    for tool in ("df", "du"):
        (stubs / tool).chmod(0o755)
    p, _ = sandbox(ROOT / "scripts" / "test")
    assert p.returncode == 1, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == "", p.stdout
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and "1 MiB free on /x" in lines[0] and "needs 7168 MiB" in lines[0], \
        p.stderr
