"""The "Bake radiosity" operator: reads the scene, solves it with the radiosity package and
writes the light on each mesh as a colour attribute. Interactive runs are modal (the session
shoots on a thread while a timer shows its progress; Esc stops it, keeping the solution so
far); `execute` (scripts, `blender -b`) solves at once."""

import math
import threading
import time

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import extract, loader, onto

QUALITIES = [
    ("default", "Default", "The library's default estimator quality"),
    ("draft", "Draft", "Faster, noisier form factors"),
    ("high", "High", "Slower, more accurate form factors"),
]
METHODS = [
    ("hemicube", "Hemicube", "Form factors by rasterising a hemicube per shot"),
    ("raycast", "Ray cast", "Form factors by casting rays from each shooter"),
    ("analytic", "Analytic", "Point-to-polygon form factors with ray-cast visibility"),
]
ORIENTATIONS = [
    ("auto", "Auto", "Fronts chosen per connected piece by what each side sees (faces wound against "
                     "their neighbours are turned)"),
    ("as-given", "As given", "Fronts as Blender's normals say"),
    ("two-sided", "Two-sided", "Both sides of every face reflect and receive light"),
]
#: Seconds between the modal operator's progress updates.
TIMER_INTERVAL = 0.1
MAX_REPORTED_WARNINGS = 8


def _settings_props():
    return {
        "elements": IntProperty(name="Elements", default=10000, min=0,
                                description="Target element count of the solver's mesh (0: the library's default)"),
        "stop": FloatProperty(name="Stop", default=0.001, min=1e-9, max=0.999, precision=4, step=0.01,
                              description="Stop shooting when the unshot power falls to this fraction of the emitted"),
        "quality": EnumProperty(name="Quality", items=QUALITIES, default="default"),
        "method": EnumProperty(name="Form factors", items=METHODS, default="hemicube"),
        "orientation": EnumProperty(name="Orientation", items=ORIENTATIONS, default="auto"),
        "attribute": StringProperty(name="Attribute", default="radiosity",
                                    description="Colour attribute written on each mesh (linear radiance)"),
    }


class RadiositySettings(bpy.types.PropertyGroup):
    """The scene's bake settings, which the panel shows and the operator defaults to."""

    __annotations__ = dict(_settings_props(), last_result=StringProperty(name="Last bake", default=""))


class RADIOSITY_OT_bake(bpy.types.Operator):
    """Solve the diffuse light of the visible meshes by radiosity and write it as a colour attribute"""

    bl_idname = "radiosity.bake"
    bl_label = "Bake radiosity"
    bl_options = {"REGISTER", "UNDO"}
    __annotations__ = _settings_props()

    def _options(self, context):
        """The operator's own settings where given, else the scene's."""
        scene_settings = context.scene.radiosity_bake
        return {name: getattr(self if self.properties.is_property_set(name) else scene_settings, name)
                for name in _settings_props()}

    def _start(self, context):
        """Reads the scene and makes the session; returns False after reporting an error."""
        self.bake_options = self._options(context)
        try:
            self.radiosity = loader.import_radiosity()
        except ImportError as e:
            self.report({"ERROR"}, str(e))
            return False
        if not self.bake_options["attribute"]:
            self.report({"ERROR"}, "the attribute name is empty")
            return False
        if context.mode != "OBJECT":
            self.report({"ERROR"}, "bake in Object Mode: an edited mesh would drop the attribute")
            return False
        try:
            scene, meshes, self.warnings = extract.read_scene(self.radiosity, context)
            # The corners as solved, by object name (the user may edit or delete an object
            # while the modal bake runs).
            depsgraph = context.evaluated_depsgraph_get()
            self.meshes = {}
            for obj in meshes:
                prepared = onto.prepare_object(obj, depsgraph)
                if isinstance(prepared, str):
                    self.warnings.append(prepared)
                else:
                    self.meshes[obj.name] = prepared
            self.n_meshes = len(meshes)
            self.warnings += list(scene.warnings)
            o = self.bake_options
            self.session = self.radiosity.Session(
                scene, elements=o["elements"] or None, stop=o["stop"], quality=o["quality"], method=o["method"],
                orientation=o["orientation"])
        except (self.radiosity.RadiosityError, ValueError, TypeError) as e:
            self.report({"ERROR"}, f"radiosity: {e}")
            return False
        self.started = time.perf_counter()
        return True

    def _finish(self, context, cancelled):
        """Writes the attributes and reports; the return value of execute/modal."""
        written, worst = 0, (0.0, None)
        objects = []
        for name in self.meshes:
            obj = bpy.data.objects.get(name)
            if obj is None or obj.type != "MESH":
                self.warnings.append(f"object '{name}' was removed while solving: nothing written")
            else:
                objects.append(obj)
        owners = {}
        for obj in objects:
            owners.setdefault(obj.data.name, []).append(obj.name)
        for mesh_name, names in owners.items():
            if len(names) > 1:
                self.warnings.append(f"mesh '{mesh_name}' is shared by objects {', '.join(names)}: "
                                     f"its attribute holds the light of '{names[-1]}'")
        for obj in objects:
            try:
                result = onto.write_object(self.session, obj, self.meshes[obj.name], self.bake_options["attribute"])
            except (self.radiosity.RadiosityError, ValueError) as e:
                self.warnings.append(f"object '{obj.name}': {e}")
                continue
            if isinstance(result, str):
                self.warnings.append(result)
                continue
            written += 1
            if result[0] > worst[0]:
                worst = (result[0], obj.name)
        for w in self.warnings[:MAX_REPORTED_WARNINGS]:
            self.report({"WARNING"}, w)
        if len(self.warnings) > MAX_REPORTED_WARNINGS:
            self.report({"WARNING"}, f"and {len(self.warnings) - MAX_REPORTED_WARNINGS} more warnings")
        s = self.session
        summary = (f"{'stopped' if cancelled else 'baked'} {written} of {self.n_meshes} objects: "
                   f"{s.shots} shots, unshot {s.unshot_fraction:.2e}, {s.n_elements} elements, "
                   f"{time.perf_counter() - self.started:.1f} s")
        if worst[1] is not None:
            summary += f"; coarsest mesh '{worst[1]}' (relative RMS {worst[0]:.2f})"
        context.scene.radiosity_bake.last_result = summary
        self.report({"INFO"}, summary)
        return {"FINISHED"}

    def execute(self, context):
        if not self._start(context):
            return {"CANCELLED"}
        try:
            self.session.solve()
        except self.radiosity.RadiosityError as e:
            self.report({"ERROR"}, f"radiosity: {e}")
            return {"CANCELLED"}
        except KeyboardInterrupt:
            return self._finish(context, True)
        return self._finish(context, False)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        if not self._start(context):
            return {"CANCELLED"}
        # The session shoots on a thread of its own (the package releases the GIL while
        # solving); the timer only shows its progress, so Blender stays responsive.
        self.progress = {"shots": 0, "unshot": 1.0}
        self.cancel = threading.Event()
        self.failure = None
        self.thread = threading.Thread(target=self._solve_in_background, daemon=True)
        self.thread.start()
        wm = context.window_manager
        self.timer = wm.event_timer_add(TIMER_INTERVAL, window=context.window)
        wm.progress_begin(0, 1000)
        wm.modal_handler_add(self)
        self._status(context)
        return {"RUNNING_MODAL"}

    def _solve_in_background(self):
        def progress(step):
            self.progress = {"shots": step.shots, "unshot": step.unshot_fraction}
            return not self.cancel.is_set()

        try:
            self.session.solve(progress=progress)
        except Exception as e:  # reported by the modal handler on Blender's thread
            self.failure = e

    def _status(self, context):
        stop = max(self.bake_options["stop"], 1e-12)
        shots, unshot = self.progress["shots"], max(self.progress["unshot"], 1e-300)
        done = 0.0 if unshot >= 1.0 else min(1.0, math.log(unshot) / math.log(stop)) if stop < 1 else 1.0
        context.window_manager.progress_update(int(1000 * done))
        context.workspace.status_text_set(
            f"Radiosity: {shots} shots, unshot {unshot:.2e} (stop {stop:g}) — Esc or right-click stops")

    def _end_modal(self, context):
        self.thread.join()
        wm = context.window_manager
        wm.event_timer_remove(self.timer)
        wm.progress_end()
        context.workspace.status_text_set(None)

    def modal(self, context, event):
        if event.type in {"ESC", "RIGHTMOUSE"} and event.value == "PRESS":
            self.cancel.set()
        elif event.type != "TIMER":
            return {"PASS_THROUGH"}
        if self.thread.is_alive() and not self.cancel.is_set():
            self._status(context)
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        if self.failure is not None:
            self.report({"ERROR"}, f"radiosity: {self.failure}")
            return {"CANCELLED"}
        return self._finish(context, self.cancel.is_set())


class RADIOSITY_PT_bake(bpy.types.Panel):
    """Render properties ▸ Radiosity: the bake settings and the button."""

    bl_label = "Radiosity"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"

    def draw(self, context):
        settings = context.scene.radiosity_bake
        layout = self.layout
        layout.use_property_split = True
        for name in ("elements", "stop", "quality", "method", "orientation", "attribute"):
            layout.prop(settings, name)
        layout.operator(RADIOSITY_OT_bake.bl_idname, icon="LIGHT")
        if settings.last_result:
            layout.label(text=settings.last_result)


def menu_entry(self, context):
    self.layout.separator()
    self.layout.operator(RADIOSITY_OT_bake.bl_idname, icon="LIGHT")


CLASSES = (RadiositySettings, RADIOSITY_OT_bake, RADIOSITY_PT_bake)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.radiosity_bake = bpy.props.PointerProperty(type=RadiositySettings)
    bpy.types.TOPBAR_MT_render.append(menu_entry)


def unregister():
    bpy.types.TOPBAR_MT_render.remove(menu_entry)
    del bpy.types.Scene.radiosity_bake
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
