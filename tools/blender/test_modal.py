"""Test of the add-on's interactive (modal) bake, which needs Blender's window, so a display:

    xvfb-run -a blender --factory-startup --enable-event-simulate \
        --python tools/blender/test_modal.py -- --zip radiosity_bake.zip

Invokes "Bake radiosity" as a click would (INVOKE_DEFAULT) twice: on a floor under a point
light, which must run to its stop and write the attribute; then on the Cornell box with a stop
it cannot reach in the time, sending Esc after 2 s, which must stop it with the solution so far
written on every object. Prints PASS/FAIL lines; exits 1 on a failure (NUMPY_SITE as for
test_addon.py).
"""

import importlib.util
import os
import sys
import time

import bpy

_spec = importlib.util.spec_from_file_location(
    "test_addon", os.path.join(os.path.dirname(os.path.abspath(__file__)), "test_addon.py"))
helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(helpers)

STATE = {"case": None, "t0": None}


def argument_zip():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return os.path.abspath(argv[argv.index("--zip") + 1])


def invoke(stop):
    window = bpy.context.window_manager.windows[0]
    areas = [a for a in window.screen.areas if a.type == "VIEW_3D"] or list(window.screen.areas)
    with bpy.context.temp_override(window=window, area=areas[0]):
        result = bpy.ops.radiosity.bake("INVOKE_DEFAULT", elements=20000, stop=stop)
    helpers.check(result == {"RUNNING_MODAL"}, f"{STATE['case']}: invoke returned {result}")
    STATE.update(t0=time.time(), window=window, sent=False)


def start_floor():
    STATE["case"] = "floor"
    helpers.reset()
    helpers.floor_grid(0.5)
    helpers.lamp("POINT", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), energy=100.0, shadow_soft_size=0.0)
    invoke(0.001)


def start_cornell():
    STATE["case"] = "cornell"
    helpers.reset()
    mtl = helpers.read_mtl(os.path.join(helpers.ROOT, "scenes", "cornell_box.mtl"))
    materials = {name: helpers.principled(name, m["Kd"], m["Ke"]) for name, m in mtl.items()}
    for name, (vertices, faces, material) in helpers.read_obj(os.path.join(helpers.ROOT, "scenes", "cornell_box.obj")).items():
        helpers.mesh_object(name, [helpers.z_up(v) for v in vertices], faces, materials[material])
    invoke(1e-9)


def finished():
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    return bool(meshes) and all("radiosity" in o.data.color_attributes for o in meshes)


def quit_with_result():
    print(f"FAILED {len(helpers.FAILURES)} checks" if helpers.FAILURES else "ALL PASSED", flush=True)
    sys.stdout.flush()
    os._exit(1 if helpers.FAILURES else 0)


def poll():
    elapsed = time.time() - STATE["t0"]
    result = bpy.context.scene.radiosity_bake.last_result
    if STATE["case"] == "cornell" and not STATE["sent"] and elapsed > 2.0:
        STATE["window"].event_simulate(type="ESC", value="PRESS")
        STATE["sent"] = True
    if finished() and result:
        if STATE["case"] == "floor":
            helpers.check(result.startswith("baked 1 of 1"), f"floor: ran to its stop ({result})")
            start_cornell()
            return 0.2
        helpers.check(STATE["sent"] and result.startswith("stopped 8 of 8"),
              f"cornell: Esc stopped it and kept the solution so far on every object ({result})")
        quit_with_result()
    if elapsed > 60:
        helpers.check(False, f"{STATE['case']}: no result after 60 s")
        quit_with_result()
    return 0.2


def main():
    bpy.ops.preferences.addon_install(filepath=argument_zip(), overwrite=True)

    def begin():
        start_floor()
        bpy.app.timers.register(poll, first_interval=0.5, persistent=True)

    bpy.app.timers.register(begin, first_interval=1.0)


main()
