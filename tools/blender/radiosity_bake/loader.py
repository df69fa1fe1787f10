"""Finds the `radiosity` package: the one installed for Blender's Python if any, else the copy
vendored in this add-on's `vendor` folder by tools/blender/build_addon.py."""

import os
import sys

VENDOR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vendor")


def import_radiosity():
    """The `radiosity` module; ImportError saying how to install it when there is none."""
    try:
        import radiosity

        return radiosity
    except ImportError as installed:
        if not os.path.isdir(os.path.join(VENDOR, "radiosity")):
            raise ImportError(
                "the radiosity package is not installed for Blender's Python and this add-on has "
                f"no vendored copy ({installed}); install the add-on zip made by "
                "tools/blender/build_addon.py, or pip install the wheel into Blender's scripts/modules"
            ) from installed
    if VENDOR not in sys.path:
        sys.path.append(VENDOR)
    import radiosity

    return radiosity
