"""The Linux binaries of the FMUs load on old glibc: the library packed in every FMU requires no
GLIBC_ version above the baseline (2.17: Debian 8+, Ubuntu 14.04+, RHEL 7+), read from its ELF
version-needs section (.gnu.version_r) with a parser of our own (no binutils needed).

fmu_build links against the baseline with cargo-zigbuild when it is installed (scripts/setup.sh
puts it in .venv), and otherwise falls back to the plain cargo build, whose library needs the build
machine's glibc. So:
- with cargo-zigbuild installed, or in CI (CI set, where setup.sh must have installed it), the
  packed library must be the baseline build: at most GLIBC_2.17, identical to the zigbuild output,
  and fmu_build must say it built for the baseline; an accidental fallback fails here;
- without it (a developer machine with cargo alone), the baseline check is skipped with the
  version the plain build needs, and the fallback itself is tested: the FMUs still build.
FMU_BUILD_GLIBC=X.Y checks against that baseline instead; FMU_BUILD_GLIBC=native skips.
"""

from __future__ import annotations

import ctypes
import os
import platform
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest

import helpers

LIB = "liblorentz_formation.so"
TRIPLE = f"{platform.machine()}-unknown-linux-gnu"
BASELINE_ENV = os.environ.get("FMU_BUILD_GLIBC") or "2.17"
FMUS = [f"fmi{v}/{m}.fmu" for v in (2, 3) for m in ("FormationPlant", "HybridLqrController")]
PLATFORM_DIR = {"fmi2": "linux64", "fmi3": "x86_64-linux"}

pytestmark = pytest.mark.skipif(platform.system() != "Linux" or platform.machine() != "x86_64",
                                reason="the glibc baseline concerns the x86_64 Linux binaries")

SHT_GNU_VERNEED = 0x6FFFFFFE
SHT_GNU_VERSYM = 0x6FFFFFFF
SHT_DYNSYM = 11


# ---------------------------------------------------------------------------------------------
# ELF version needs
# ---------------------------------------------------------------------------------------------

def _sections(elf: bytes) -> list[tuple[int, int, int, int, int, int]]:
    """(sh_type, sh_offset, sh_size, sh_link, sh_info, sh_entsize) of every section of a
    little-endian ELF64 file."""
    assert elf[:4] == b"\x7fELF", "not an ELF file"
    assert elf[4] == 2 and elf[5] == 1, "not a little-endian ELF64 file"
    shoff, = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
    out = []
    for i in range(shnum):
        _, kind, _, _, off, size, link, info, _, entsize = struct.unpack_from(
            "<IIQQQQIIQQ", elf, shoff + i * shentsize)
        out.append((kind, off, size, link, info, entsize))
    return out


def _cstr(elf: bytes, at: int) -> str:
    return elf[at:elf.index(b"\0", at)].decode()


def version_needs(elf: bytes) -> dict[int, tuple[str, str]]:
    """The version-needs entries of the ELF: {version index: (file, version name)}, e.g.
    {3: ("libc.so.6", "GLIBC_2.2.5")}. The index is what .gnu.version gives each symbol."""
    secs = _sections(elf)
    needs = {}
    for kind, off, _, link, count, _ in secs:
        if kind != SHT_GNU_VERNEED:
            continue
        strtab = secs[link][1]
        vn = off
        for _ in range(count):                 # Elf64_Verneed
            _, cnt, file, aux, nxt = struct.unpack_from("<HHIII", elf, vn)
            va = vn + aux
            for _ in range(cnt):               # Elf64_Vernaux
                _, _, other, name, vnext = struct.unpack_from("<IHHII", elf, va)
                needs[other] = (_cstr(elf, strtab + file), _cstr(elf, strtab + name))
                va += vnext
            if nxt == 0:
                break
            vn += nxt
    return needs


def versioned_imports(elf: bytes) -> list[tuple[str, str]]:
    """(symbol, version name) of every undefined dynamic symbol bound to a needed version."""
    secs = _sections(elf)
    needs = version_needs(elf)
    dynsym = next(s for s in secs if s[0] == SHT_DYNSYM)
    versym = next(s for s in secs if s[0] == SHT_GNU_VERSYM)
    strtab = secs[dynsym[3]][1]
    out = []
    for i in range(dynsym[2] // dynsym[5]):
        name, _, _, shndx, _, _ = struct.unpack_from("<IBBHQQ", elf, dynsym[1] + i * dynsym[5])
        ver, = struct.unpack_from("<H", elf, versym[1] + 2 * i)
        if shndx == 0 and (ver & 0x7FFF) in needs:
            out.append((_cstr(elf, strtab + name), needs[ver & 0x7FFF][1]))
    return out


def glibc_key(name: str) -> tuple[int, ...] | None:
    """GLIBC_2.3.4 -> (2, 3, 4); None for GLIBC_PRIVATE and non-glibc versions."""
    if not name.startswith("GLIBC_"):
        return None
    try:
        return tuple(int(p) for p in name[len("GLIBC_"):].split("."))
    except ValueError:
        return None


def max_glibc(elf: bytes) -> str:
    return max((v for _, v in version_needs(elf).values() if glibc_key(v)), key=glibc_key)


# ---------------------------------------------------------------------------------------------
# What is expected here
# ---------------------------------------------------------------------------------------------

def zigbuild_installed() -> str | None:
    """The cargo-zigbuild fmu_build would find ($CARGO_ZIGBUILD, PATH, .venv/bin), if any."""
    if "CARGO_ZIGBUILD" in os.environ:
        p = os.environ["CARGO_ZIGBUILD"]
        return p if os.access(p, os.X_OK) else None
    venv = helpers.ROOT / ".venv" / "bin" / "cargo-zigbuild"
    return shutil.which("cargo-zigbuild") or (str(venv) if os.access(venv, os.X_OK) else None)


def baseline_required() -> bool:
    """The baseline build is required where its tool is installed, and always in CI."""
    if BASELINE_ENV == "native":
        return False
    return bool(zigbuild_installed()) or bool(os.environ.get("CI"))


def packed_library(fmu: Path) -> bytes:
    with zipfile.ZipFile(fmu) as z:
        return z.read(f"binaries/{PLATFORM_DIR[fmu.parent.name]}/{fmu.stem}.so")


def fmu_build(out: Path, **env: str) -> subprocess.CompletedProcess:
    """`cargo run --release -p fmu_build -- --out OUT` with `env` added; raises if it fails."""
    cmd = [shutil.which("cargo") or "cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--out", str(out)]
    p = subprocess.run(cmd, cwd=helpers.ROOT, env={**os.environ, **env}, capture_output=True, text=True,
                       timeout=900)
    assert p.returncode == 0, f"fmu_build failed ({p.returncode}):\n{p.stdout}\n{p.stderr}"
    return p


# ---------------------------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------------------------

def test_elf_parser_agrees_with_readelf(fmu_dir):
    """Our .gnu.version_r reader gives what binutils' readelf -V gives (where it is installed)."""
    readelf = shutil.which("readelf")
    if readelf is None:
        pytest.skip("readelf (binutils) not installed: nothing to compare the parser with")
    libs = [packed_library(fmu_dir / FMUS[0])]
    plain = helpers.TARGET_DIR / "dist" / LIB
    if plain.is_file():
        libs.append(plain.read_bytes())
    for i, elf in enumerate(libs):
        path = fmu_dir / f"elf{i}.so"
        path.write_bytes(elf)
        text = subprocess.run([readelf, "-V", "-W", str(path)], capture_output=True, text=True,
                              check=True).stdout
        section = text[text.index(".gnu.version_r"):]
        theirs = {(int(line.split("Version:")[1]), line.split("Name:")[1].split()[0])
                  for line in section.splitlines() if "Name:" in line}
        ours = {(idx, name) for idx, (_, name) in version_needs(elf).items()}
        assert ours == theirs and ours


def test_packed_binaries_need_at_most_the_baseline_glibc(fmu_dir):
    """Every packed library is the same file and needs no GLIBC_ version above the baseline."""
    if BASELINE_ENV == "native":
        pytest.skip("FMU_BUILD_GLIBC=native: no glibc baseline asked for")
    libs = {name: packed_library(fmu_dir / name) for name in FMUS}
    assert len(set(libs.values())) == 1, "the FMUs pack different libraries"
    elf = libs[FMUS[0]]
    highest = max_glibc(elf)
    files = sorted({f for f, _ in version_needs(elf).values()})
    print(f"packed library: highest {highest}; needs {', '.join(files)}")
    base = glibc_key(f"GLIBC_{BASELINE_ENV}")
    above = sorted({f"{s}@{v}" for s, v in versioned_imports(elf) if glibc_key(v) and glibc_key(v) > base})
    if glibc_key(highest) > base and not baseline_required():
        pytest.skip(f"cargo-zigbuild not installed: the plain build's library needs {highest} "
                    f"({', '.join(above)}); scripts/setup.sh installs the baseline tools")
    assert glibc_key(highest) <= base, (
        f"the packed library needs {highest} > GLIBC_{BASELINE_ENV}: {', '.join(above)}")


def test_packed_binary_is_the_baseline_build(fmu_dir, tmp_path):
    """Where cargo-zigbuild is installed (and in CI), the FMUs carry the zigbuild output and
    fmu_build says it built for the baseline: no silent fallback to the plain build."""
    if not baseline_required():
        pytest.skip("cargo-zigbuild not installed (PATH, .venv/bin) and not in CI: "
                    "fmu_build falls back to the plain cargo build")
    assert zigbuild_installed(), "CI without cargo-zigbuild: scripts/setup.sh did not install it"
    p = fmu_build(tmp_path)
    assert f"fmu_build: glibc baseline {BASELINE_ENV}:" in p.stderr, p.stderr
    assert "plain cargo build" not in p.stderr, p.stderr
    baseline_lib = helpers.TARGET_DIR / TRIPLE / "dist" / LIB
    assert baseline_lib.is_file(), f"no zigbuild output at {baseline_lib}"
    for name in FMUS:
        assert packed_library(fmu_dir / name) == baseline_lib.read_bytes(), name
        assert packed_library(tmp_path / name) == baseline_lib.read_bytes(), name
    # The baseline library loads here and answers through its C ABI.
    lib = ctypes.CDLL(str(baseline_lib))
    lib.fmi2GetVersion.restype = ctypes.c_char_p
    lib.fmi3GetVersion.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0"
    assert lib.fmi3GetVersion().startswith(b"3.")


def test_fallback_to_plain_cargo_without_the_tool(tmp_path):
    """Without cargo-zigbuild the FMUs still build, with plain cargo, and fmu_build says so."""
    p = fmu_build(tmp_path, CARGO_ZIGBUILD=str(tmp_path / "absent" / "cargo-zigbuild"),
                  FMU_BUILD_GLIBC="2.17")
    assert "fmu_build: plain cargo build, no glibc baseline: cargo-zigbuild not found" in p.stderr, p.stderr
    assert "requires at most GLIBC_" in p.stderr, p.stderr
    plain = (helpers.TARGET_DIR / "dist" / LIB).read_bytes()
    for name in FMUS:
        assert packed_library(tmp_path / name) == plain, name
    print(f"plain build's library: highest {max_glibc(plain)}")
