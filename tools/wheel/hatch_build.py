"""Hatchling hooks of the impact_fmu wheel (hatchling's custom-hook
interface: a metadata hook and a build hook, both found in this file).

- the version is the workspace's one version (docs_site.project_version);
- the wheel holds every dist/*.fmu and dist/*.ssp under impact_fmu/fmus/
  and the catalogue, built here by docs_site.build, under impact_fmu/docs/;
- the tag is py3-none-<platform> for the platform the FMUs' binaries run
  on: Python-version independent (the package is pure Python and the FMUs
  are loaded by the user's master, not imported), but not any platform.

dist/ is the project's, or the folder named by IMPACT_FMU_DIST.
"""

from __future__ import annotations

import os
import pathlib
import re
import shutil
import sys
import tempfile
import zipfile

from hatchling.builders.hooks.plugin.interface import BuildHookInterface
from hatchling.metadata.plugin.interface import MetadataHookInterface

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "docs-site"))
import docs_site  # noqa: E402

# The archives the wheel ships, besides the site.
ARCHIVE_PATTERNS = ("*.fmu", "*.ssp")
# A glibc symbol version an ELF binary needs (its .gnu.version_r names).
GLIBC_VERSION = re.compile(rb"GLIBC_2\.([0-9]+)")


def dist_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("IMPACT_FMU_DIST", ROOT / "dist"))


def linux_x86_64_tag(binaries: list[bytes]) -> str:
    """PEP 600's manylinux_2_N_x86_64, N the newest glibc symbol version any
    binary needs. The binaries link only libc, libm, libgcc_s and the
    loader (readelf -d), all in the manylinux policy's allowed set."""
    minor = max((int(m) for data in binaries for m in GLIBC_VERSION.findall(data)), default=17)
    return f"manylinux_2_{minor}_x86_64"


def platform_tag(fmus: list[pathlib.Path]) -> str:
    """The wheel platform tag of the FMUs' binaries (FMI 2.0 section 2.1.6
    names the folders: binaries/linux64, win64, darwin64, ...)."""
    binaries: dict[str, list[bytes]] = {}
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as archive:
            for name in archive.namelist():
                parts = name.split("/")
                if len(parts) == 3 and parts[0] == "binaries" and parts[2]:
                    binaries.setdefault(parts[1], []).append(archive.read(name))
    if set(binaries) != {"linux64"}:
        raise RuntimeError(f"FMU binaries for {sorted(binaries)}: only linux64 has a wheel tag here; add the others")
    return linux_x86_64_tag(binaries["linux64"])


class CustomMetadataHook(MetadataHookInterface):
    def update(self, metadata: dict) -> None:
        metadata["version"] = docs_site.project_version(ROOT)


class CustomBuildHook(BuildHookInterface):
    def initialize(self, version: str, build_data: dict) -> None:
        dist = dist_dir()
        fmus = sorted(dist.glob("*.fmu"))
        if not fmus:
            raise RuntimeError(f"no .fmu in {dist}: run `make fmus` first")
        archives = sorted(p for pattern in ARCHIVE_PATTERNS for p in dist.glob(pattern))
        for archive in archives:
            build_data["force_include"][str(archive)] = f"impact_fmu/fmus/{archive.name}"
        self._site = pathlib.Path(tempfile.mkdtemp(prefix="impact-fmu-docs-"))
        docs_site.build(dist, self._site / "docs", ROOT)
        build_data["force_include"][str(self._site / "docs")] = "impact_fmu/docs"
        build_data["pure_python"] = False
        build_data["tag"] = f"py3-none-{platform_tag(fmus)}"

    def finalize(self, version: str, build_data: dict, artifact_path: str) -> None:
        shutil.rmtree(self._site, ignore_errors=True)
