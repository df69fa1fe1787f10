"""Makes the Blender add-on zip (Edit ▸ Preferences ▸ Add-ons ▸ Install…):

    python3 tools/blender/build_addon.py --wheel radiosity-*.whl -o radiosity_bake.zip

The zip holds the folder `radiosity_bake/` with, under `radiosity_bake/vendor/`, the `radiosity`
package taken from the wheel (abi3: one wheel serves Blender's Python ≥ 3.9 on the wheel's
platform). The add-on imports an installed `radiosity` first and its vendored copy otherwise.
Without --wheel the zip has no vendored copy and needs the package installed.
"""

import argparse
import os
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(HERE, "radiosity_bake")


def build(wheel, out):
    """Writes the zip `out`; returns the names it holds."""
    names = []
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for root, dirs, files in os.walk(ADDON):
            dirs[:] = sorted(d for d in dirs if d not in ("__pycache__", "vendor"))
            for f in sorted(files):
                if f.endswith((".pyc", ".pyo")):
                    continue
                path = os.path.join(root, f)
                name = os.path.relpath(path, HERE).replace(os.sep, "/")
                z.write(path, name)
                names.append(name)
        if wheel:
            with zipfile.ZipFile(wheel) as w:
                members = [m for m in w.namelist() if m.startswith("radiosity/") and not m.endswith("/")]
                if not any(m.startswith("radiosity/_radiosity") and m.endswith((".so", ".pyd")) for m in members):
                    raise SystemExit(f"error: {wheel}: no compiled radiosity/_radiosity module in the wheel")
                for m in members:
                    name = "radiosity_bake/vendor/" + m
                    z.writestr(name, w.read(m))
                    names.append(name)
    return names


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheel", help="the radiosity wheel whose package to vendor")
    parser.add_argument("-o", "--output", default="radiosity_bake.zip", help="the zip to write")
    args = parser.parse_args()
    if args.wheel and not os.path.isfile(args.wheel):
        sys.exit(f"error: {args.wheel}: no such wheel")
    names = build(args.wheel, args.output)
    print(f"{args.output}: {len(names)} files{' (radiosity vendored)' if args.wheel else ''}")


if __name__ == "__main__":
    main()
