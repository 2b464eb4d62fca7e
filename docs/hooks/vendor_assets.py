"""Copy the JavaScript the site loads into ``docs/assets/vendor/`` (run by hand; not a hook).

The site must work with no network (opened from ``site/`` as files, or served on a machine
without internet), so nothing is loaded from a CDN: the scripts come from the npm registry
once, here, pinned, and are committed with their licences.

* ``iframe-worker`` (MIT): the shim that lets the search's Web Worker run from ``file://``
  pages. mkdocs-material's ``offline`` plugin would otherwise add it from unpkg.com to every
  page; it adds nothing when ``extra.polyfills`` already names an ``iframe-worker`` script.
* ``katex`` (MIT): renders the math that ``pymdownx.arithmatex`` marks (``$...$``), with
  its fonts (woff2 only: every browser that runs the site reads woff2).

Usage: ``python docs/hooks/vendor_assets.py`` (needs ``npm``), then rebuild the site.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

PACKAGES = {"iframe-worker": "1.0.4", "katex": "0.19.1"}
VENDOR = Path(__file__).resolve().parents[1] / "assets" / "vendor"
FILES = {
    "iframe-worker": ["shim/index.js", "LICENSE"],
    "katex": [
        "dist/katex.min.js",
        "dist/katex.min.css",
        "LICENSE",
    ],
}


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        for name, version in PACKAGES.items():
            out = subprocess.run(
                ["npm", "pack", f"{name}@{version}", "--silent"],
                cwd=tmp,
                check=True,
                capture_output=True,
                text=True,
            )
            with tarfile.open(Path(tmp) / out.stdout.strip().splitlines()[-1]) as tar:
                tar.extractall(Path(tmp) / name, filter="data")
            package = Path(tmp) / name / "package"
            target = VENDOR / name
            shutil.rmtree(target, ignore_errors=True)
            for rel in FILES[name]:
                dest = target / Path(rel).name
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(package / rel, dest)
            if name == "katex":
                (target / "fonts").mkdir()
                for font in sorted((package / "dist" / "fonts").glob("*.woff2")):
                    shutil.copy2(font, target / "fonts" / font.name)
            print(f"{name} {version} -> {target.relative_to(VENDOR.parents[1])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
