"""The Blender add-on run headless: tools/blender/test_addon.py inside Debian's Blender on a
Cornell box built in Blender (per-object means within 1% of the package's own solution, the
colour attributes on the original meshes) and on a floor under a point light and a sun (the
closed form within 1%), with the add-on installed from a zip that vendors the wheel's package.

Needs `blender` on PATH and RADIOSITY_WHEEL naming the wheel to vendor; skipped otherwise.
"""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy
import pytest

ROOT = Path(__file__).resolve().parents[3]
BLENDER = shutil.which("blender")
WHEEL = os.environ.get("RADIOSITY_WHEEL")

pytestmark = [
    pytest.mark.skipif(BLENDER is None, reason="blender is not on PATH (apt-get install blender)"),
    pytest.mark.skipif(not WHEEL, reason="RADIOSITY_WHEEL is unset: it names the wheel the add-on zip vendors"),
]


def numpy_only_site(tmp_path):
    """A folder holding only this interpreter's numpy, for a Blender whose Python lacks it,
    without the rest of this site-packages (an installed radiosity would hide the vendored one)."""
    site = tmp_path / "numpy_site"
    site.mkdir()
    packages = Path(numpy.__file__).resolve().parent.parent
    for name in ("numpy", "numpy.libs"):
        if (packages / name).exists():
            (site / name).symlink_to(packages / name)
    return site


def addon_zip_and_env(tmp_path):
    """The add-on's zip (vendoring the wheel) and Blender's environment for it."""
    sys.path.insert(0, str(ROOT / "tools" / "blender"))
    import build_addon

    addon = tmp_path / "radiosity_bake.zip"
    build_addon.build(WHEEL, str(addon))
    env = dict(os.environ, BLENDER_USER_SCRIPTS=str(tmp_path / "scripts"), NUMPY_SITE=str(numpy_only_site(tmp_path)))
    return addon, env


def test_addon_bakes_in_blender_as_the_package_solves(tmp_path):
    addon, env = addon_zip_and_env(tmp_path)
    start = time.perf_counter()
    run = subprocess.run(
        [BLENDER, "-b", "--factory-startup", "--python-exit-code", "1",
         "--python", str(ROOT / "tools" / "blender" / "test_addon.py"), "--", "--zip", str(addon)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=240,
    )
    elapsed = time.perf_counter() - start
    log = run.stdout + run.stderr
    assert run.returncode == 0 and "ALL PASSED" in run.stdout, log
    assert "object 'subdivided': its modifiers change the topology" in log, "no warning for the subdivided cube:\n" + log
    assert "radiosity_bake/vendor" in run.stdout, "the add-on did not use its vendored package:\n" + log
    assert elapsed < 60, f"the Blender test took {elapsed:.0f} s (budget 60 s)"


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run is not on PATH (apt-get install xvfb)")
def test_the_interactive_bake_shows_progress_and_stops_on_escape(tmp_path):
    addon, env = addon_zip_and_env(tmp_path)
    run = subprocess.run(
        ["xvfb-run", "-a", BLENDER, "--factory-startup", "--enable-event-simulate", "--python-exit-code", "1",
         "--python", str(ROOT / "tools" / "blender" / "test_modal.py"), "--", "--zip", str(addon)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=240,
    )
    log = run.stdout + run.stderr
    assert run.returncode == 0 and "FAIL" not in run.stdout and "PASS" in run.stdout, log
