#!/usr/bin/env python3
"""Writes docs/validation.md (and its images under docs/validation/) from the JSON and EXR
files that the `validation` example writes:

    cargo run --release -p radiosity --example validation -- \
        scenes/cornell_box.json cornell_box target/validation hemicube analytic raycast
    cargo run --release -p radiosity --example validation -- \
        scenes/spot_gallery.json spot_gallery target/validation hemicube analytic raycast
    python3 tools/reference/make_validation.py target/validation

Needs numpy, matplotlib and mitsuba (only to read the EXR files)."""

import glob
import json
import os
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
DOCS = os.path.join(ROOT, "docs")
IMG = os.path.join(DOCS, "validation")


def read_exr(path):
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def png(path, img, scale):
    from PIL import Image

    x = np.clip(img * scale, 0, None)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    Image.fromarray((np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)).save(path)


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "validation")
    os.makedirs(IMG, exist_ok=True)
    runs = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(src, "*.json")))]
    scenes = []
    for r in runs:
        if r["scene"] not in scenes:
            scenes.append(r["scene"])
    out = ["# Validation against a path tracer", "",
           "How close radiosity's solutions are to an independent reference: Mitsuba 3's `path`",
           "integrator (unbounded depth) run on the same scene files by",
           "[`tools/reference/reference.py`](../tools/reference/reference.py); its numbers, seeds and",
           "commands are in [`tests/data/reference/`](../tests/data/reference/README.md). The tests",
           "in `crates/radiosity/tests/cornell*.rs` and `faces.rs` assert these figures, all of them in CI. This page is",
           "made by `tools/reference/make_validation.py` from the output of the `validation` example:",
           "", "```sh",
           "cargo run --release -p radiosity --example validation -- scenes/cornell_box.json cornell_box target/validation hemicube analytic raycast",
           "cargo run --release -p radiosity --example validation -- scenes/spot_gallery.json spot_gallery target/validation hemicube analytic raycast",
           "cargo run --release -p radiosity --example validation -- tests/data/cornell_faces/cornell_faces.json cornell_faces target/validation hemicube analytic raycast",
           "cargo run --release -p radiosity --example validation -- tests/data/furnished_room/furnished_room.json furnished_room target/validation hemicube",
           "cargo run --release -p radiosity --example validation -- tests/data/open_scene/open_scene.json open_scene target/validation hemicube",
           "python3 tools/reference/make_validation.py target/validation", "```", "",
           "The last three scenes have every planar face as its own object (issue 20): per-object "
           "means hide faces that only their neighbours light, and these tables do not. The "
           "open scene's `pillar_top` receives no light at all (reference exactly 0) and is left "
           "out of the worst-face figure.", "",
           "Errors are ours / reference − 1 per channel (R, G, B); the reference's standard error is",
           "about 0.1% or less per object. Every run is at the scene's own settings (a `method:N`",
           "run would target N elements instead); times are one solve on a 2-core machine. Point",
           "errors compare the leaf element containing each reference point.", ""]
    for scene in scenes:
        stem = os.path.splitext(os.path.basename(scene))[0]
        sr = [r for r in runs if r["scene"] == scene]
        out += [f"## `{scene}`", ""]
        for r in sr:
            pts = np.array([p["error"] for p in r["points"]]).reshape(-1, 3)
            pw = np.abs(pts).max(1)
            out += [f"### {r['method']}: {r['elements']} elements, {r['patches']} patches, "
                    f"{r['shots']} shots, {r['solve_seconds']:.1f} s", "",
                    "| object | reference B (W·m⁻²) | ours | error |", "| --- | --- | --- | --- |"]
            for o in r["objects"]:
                f3 = lambda v: "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
                out.append(f"| {o['name']} | {f3(o['reference'])} | {f3(o['ours'])} | "
                           + ", ".join(f"{100 * e:+.2f}%" for e in o["error"]) + " |")
            objs = [o for o in r["objects"] if min(o["reference"]) > 0]
            worst = max(objs, key=lambda o: max(abs(e) for e in o["error"]))
            line = (f"Worst of {len(objs)} objects: {worst['name']}, "
                    f"{100 * max(abs(e) for e in worst['error']):.2f}%. ")
            if len(pw):
                line += (f"Surface points ({len(pw)}): median |error| {100 * np.median(pw):.2f}%, "
                         f"worst {100 * pw.max():.2f}% (on {r['points'][int(pw.argmax())]['object']}). ")
            if r["render_relative_rmse"] >= 0:
                line += (f"Render: relative RMSE {100 * r['render_relative_rmse']:.2f}% "
                         f"(reference noise {100 * r['reference_image_noise']:.2f}%).")
            out += ["", line, ""]
        # Images: reference, ours (first run), difference; per-face references have none.
        ref_exr = os.path.join(ROOT, "tests", "data", "reference", stem, "image.exr")
        if not os.path.exists(ref_exr) or not all(
                os.path.exists(os.path.join(src, f"{stem}_{r['method']}.exr")) for r in sr):
            continue
        ref = read_exr(ref_exr)
        scale = 0.18 / max(np.median(ref.mean(-1)), 1e-12)
        png(os.path.join(IMG, f"{stem}_reference.png"), ref, scale)
        cells = [f"![reference](validation/{stem}_reference.png)"]
        heads = ["Mitsuba 3 (reference)"]
        for r in sr:
            ours = read_exr(os.path.join(src, f"{stem}_{r['method']}.exr"))
            png(os.path.join(IMG, f"{stem}_{r['method']}.png"), ours, scale)
            diff = np.abs(ours - ref).mean(-1) / max(ref.mean(), 1e-12)
            fig = plt.figure(figsize=(ref.shape[1] / 100, ref.shape[0] / 100), dpi=100)
            ax = fig.add_axes([0, 0, 1, 1])
            ax.imshow(diff, cmap="magma", vmin=0, vmax=0.5)
            ax.axis("off")
            fig.savefig(os.path.join(IMG, f"{stem}_{r['method']}_difference.png"))
            plt.close(fig)
            cells += [f"![{r['method']}](validation/{stem}_{r['method']}.png)",
                      f"![difference](validation/{stem}_{r['method']}_difference.png)"]
            heads += [f"ours ({r['method']})", f"|ours − ref| / mean ref ({r['method']}, 0 to 0.5)"]
        out += ["Same exposure for all images (sRGB); the difference is per pixel, scaled by the "
                "reference's mean radiance.", "", "| " + " | ".join(heads) + " |",
                "|" + " --- |" * len(heads), "| " + " | ".join(cells) + " |", ""]
        # Convergence.
        fig, ax = plt.subplots(figsize=(6.4, 4))
        for r in sr:
            c = r["convergence"]
            t = [max(x["seconds"], 1e-3) for x in c]
            line, = ax.loglog(t, [max(x["rms_error"], 1e-5) for x in c], label=f"{r['method']} ({r['elements']} el.)")
            ax.loglog(t, [max(x["rms_error_ambient"], 1e-5) for x in c], "--", color=line.get_color())
        ax.set_xlabel("solve time (s)")
        ax.set_ylabel("RMS per-object error vs reference")
        ax.set_title(f"{stem}: solid B, dashed B + ambient term")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(IMG, f"{stem}_convergence.png"), dpi=100)
        plt.close(fig)
        out += [f"![convergence](validation/{stem}_convergence.png)", "",
                "RMS over objects and channels of the per-object error, against solve time, as shooting "
                "proceeds (solid: radiosity shot so far; dashed: with the ambient term of Cohen et al. 1988).", ""]
    # Written by hand from the tests' output (textured_box.rs, sky_room.rs, gltf.rs, orientation.rs).
    out += [
        '## Assets as users bring them: textures, a sky, glTF',
        '',
        'Checked by their own tests in CI, each against an independent reference:',
        '',
        '- **Textured box** (`tests/data/textured_box`, `crates/radiosity/tests/textured_box.rs`): a',
        '  closed box whose floor, back and right walls read a checker `map_Kd` (repeating, scaled and',
        '  clamped), against Mitsuba 3 reading the same OBJ/MTL, texture coordinates and PNG with its own',
        '  parser and decoder. Hemicube at 20,000 elements (19,140 leaves): every object within 0.98%',
        '  (the untextured ceiling, lit only by what the textured walls reflect; the textured surfaces',
        "  within 0.15%, the untextured side walls' colour bleeding within 0.06%), 40 points median",
        '  0.75%, worst 3.07%. At the default 7,450 leaves the objects are the same but one ceiling point',
        '  near a corner reads 5.3% low (the mesh, not the textures). The render is not compared: Gouraud',
        "  shading of element values blurs the checker's edges (14% relative RMSE).",
        '- **A room lit through a window** (`scenes/sky_room.json`, `crates/radiosity/tests/sky_room.rs`):',
        '  a CIE overcast sky and a sun, against Mitsuba with the same sky as an environment map black',
        '  below the horizon. Hemicube at 12,000 elements: objects within 1.57% (the block under the',
        "  sun's shadow edges), 50 points within 4.76%. At the scene's default 6,800 elements the block",
        "  reads 2.2% high in blue (the meshing of the sun's shadow edges, not the sky's noise). The",
        "  render is not compared: the reference image's own noise is 4.1%. The sky itself meets its",
        '  closed forms (`crates/radiosity-solve/tests/sky.rs`): πL on an open floor, πL/2 on a wall,',
        "  7πL_z/9 under an overcast sky, a shaft's view factor to its opening within 0.5%.",
        "- **glTF against OBJ** (`crates/radiosity/tests/gltf.rs`): Blender 3.4's glTF export of",
        "  `scenes/cornell_box_triangles.obj` solves to the OBJ's per-object radiosity within 3.0e-5",
        "  (the floor; the rest within 1.4e-5), once its objects are in the OBJ's order. Before a fix",
        "  to the hemicube's rasteriser it was 6.2e-5: Blender's node rotations leave the walls' top",
        "  edges 6e-5 above the ceiling's plane, and a wall patch touching a ceiling shooter's plane,",
        "  clipped to two vertices a rounding apart, covered no pixel. In Blender's own (alphabetical)",
        "  order they differ by up to 2.3e-3 (the short block): the form factors' seeded sampling",
        '  follows patch indices, so a reordered scene is another sample of the same estimate.',
        '- **Winding** (`crates/radiosity/tests/orientation.rs`): the Cornell box (quads and triangles)',
        '  with every face reversed, or only the light and one block, bakes with `--orientation auto`',
        "  to the correctly wound box's per-object radiosity within 1e-3, turning exactly those objects.",
        "",
        "## Assets out: the light on the user's mesh and in lightmaps",
        '',
        'Checked from the written files alone, read back with the gltf crate',
        '(`crates/radiosity/tests/onto.rs`, `crates/radiosity/tests/lightmap.rs`):',
        '',
        "- **`--onto input`, glTF** (Blender's export of the Cornell box): every node, position, normal,",
        "  UV and index equal to the input's bit for bit; per object, `_RADIANCE` integrated over the",
        "  input's own triangles is the element bake's mean within 1e-4 (the hat-weighted projection",
        "  keeps means exactly) and Mitsuba's within 0.33% (the short block; the rest within 0.19%).",
        "  Four corners cannot hold a wall's shading: the report's relative RMS says 29-51% for the",
        '  walls and floor, 10-18% for the blocks.',
        '- **Closed forms**: a unit floor a unit below a black lamp of radiance 1 reads',
        '  L = ρ · Le · F = 0.09991 (F = 0.19982) within 0.033% as glTF (the same mesh placed again far',
        '  away gets its own copy and no light) and within 0.074% as OBJ (its `v/vt/vn` corners kept);',
        "  the furnace's uniform solution lands on any triangulation of its walls within the test's 0.2% bound, relative",
        '  RMS below 1e-3.',
        '- **Textured materials**: on the textured box as Blender exports it, texture × factor × `COLOR_0`',
        '  (what a viewer shows under KHR_materials_unlit) integrated over the floor from the file alone',
        "  is the floor's mean radiance within 0.95%.",
        '- **Lightmaps**: per object, the atlas read bilinearly through its coordinates is the element',
        "  solution's mean within 0.50% (the back wall; one 512² atlas, or one atlas per object at 0.3",
        "  texels per mm); across the blocks' 26 chart seams the lightmap jumps at most 0.44% of the",
        "  level more than the solution does a quarter texel either side; through an author's own",
        '  `TEXCOORD_1` the closed form above within 0.028%. Blender 3.4 imports the lightmapped `.glb`',
        '  with both UV maps, the atlas, and an emission shader reading the second map.',
        '- The Khronos glTF-Validator reports 0 errors and 0 warnings on every output above.',
        '',
    ]
    out += ["## Known disagreements", "",
            "- Points on the Cornell box's blocks read low on average, 1.2-1.8% with every method",
            "  (worst 4.1% with the hemicube, 3.2% analytic, 3.6% ray-cast), as the analytic method's",
            "  exact solve of the same mesh does: the default mesh's own error on the blocks' sides.",
            "  Every point of every method is within the 5% the tests hold them to.",
            "- Coarser than the default mesh the Cornell box drifts: at 5,000 elements its ceiling",
            "  reads 2.4% high with the analytic method (the hemicube within 0.42%), at 2,000 the",
            "  short block 2.4% low with the hemicube: the light's patch is wider there than the",
            "  blocks' penumbrae it casts (`examples/validation` with `hemicube:5000`, say).",
            "- Faces of the Cornell box's blocks that the lamp does not reach read up to 2.5% off at the",
            "  default mesh (the short block's side facing −z), while the lamp's direct light on every face",
            "  is within 0.35% of the path tracer stopped after one bounce (`reference.py --max-depth 2`,",
            "  `tests/data/reference/cornell_faces_direct`, the test `every_face_takes_the_lamps_direct_",
            "  light_as_the_path_tracer_does`): the error is in the bounces. It shrinks with the patches,",
            "  not the elements (worst face with 6 mm elements on the default patches 2.0%; patches of",
            "  50, 35 and 25 mm with 13 mm elements 1.46%, 1.31% and 1.52%), so smaller patches alone do",
            "  not reach issue 20's 1%. Two candidates measured and ruled out: weighting the near field's",
            "  leaves by whether the receiver sees each (worst face 2.40% against 2.49%), and shooting",
            "  every patch with the full-tier estimator (3.0%: the coarse tiers' reciprocity values are",
            "  closer).",
            "- A furnace of the Cornell box (`tests/data/cornell_furnace`: closed, every surface emitting",
            "  Le = 1 and reflecting 0.5, so B = 2π on every surface a ray reaches) holds its closed form",
            "  with the blocks standing in it: every face within 0.22% at the default mesh (0.39% at 2,000",
            "  elements, the test), the floor under the blocks at its emission alone. So the transport",
            "  at the contact lines conserves light; the lit box's per-face errors come from how the bounce",
            "  light varies over the patches, which a furnace, uniform everywhere, does not exercise.",
            "- The Cornell box lit by its floor alone (`tests/data/cornell_floor_glow`: the floor emits",
            "  Le = 1 and reflects nothing, the blocks reflect 0.5, all else is black) isolates the light",
            "  the blocks take from the floor they stand on. The short block's side facing +x and the tall",
            "  block's facing −z, which take much of theirs from floor patches the other block stands on,",
            "  read 2.0% and 2.9% dark with the hemicube (analytic: 0.25% and 0.20%). Such a partly buried",
            "  patch drew its hemicube from one point beside the box and could not be cut into several",
            "  eyes; cut into parts that each look from their own open part, with its near field's rays",
            "  2.5 times as deep, every face is within 0.49% (the test `the_floor_alone_lights_every_",
            "  block_face_as_the_path_tracer_does`; the shipped Cornell box moves by at most 0.02% per",
            "  object). On the lit box those two faces move from −1.05% and −1.25% to −1.15% and −1.42%:",
            "  what remains of their error there comes from elsewhere.",
            "- Bounce light off a shadowed floor, alone (the lit box with only the floor reflecting, 0.5,",
            "  and the blocks 0.001): the short block's side facing −z reads +3.3% with the hemicube and",
            "  +4.3% analytic, but integrating our own floor solution exactly over that face gives +1.0%",
            "  (the floor's shadow as the mesh resolves it). So 2.3% is the shot's: weighting every",
            "  receiver within 8 patch radii by the floor leaves' exact form factors (the near field's",
            "  weighting, 2 radii by default) reproduces the exact integral to 1e-4, and without the far",
            "  receivers' power rescale (`near.rs`, `far_scale`) the default near field reads +0.6%. On",
            "  the lit box, 4 radii cut the worst face from 2.49% to 1.90% for about 30% more solve time",
            "  (no rescale: 2.01%), but they turn the open scene's ground under its table from −5.2% to",
            "  −10.3% and −10.8%, its table top's underside from +2.2% to −5.3% and −5.8%: the rescale hides a deficit there",
            "  that exact weighting without visibility leaves, so neither is landed.",
            ""]
    with open(os.path.join(DOCS, "validation.md"), "w") as f:
        f.write("\n".join(out))
    print("wrote docs/validation.md")


if __name__ == "__main__":
    main()
