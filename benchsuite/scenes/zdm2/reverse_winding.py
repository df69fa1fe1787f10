"""Writes an OBJ with every face's vertex order reversed, so that its fronts face the other way.

    python3 benchsuite/scenes/zdm2/reverse_winding.py IN.obj OUT.obj

zdm2's exporter winds the level's faces clockwise seen from its playable space; reversed, the
fronts face the player, as radiosity's one-sided surfaces need (see README.md here).
"""
import sys

src, dst = sys.argv[1], sys.argv[2]
with open(src, encoding="utf-8") as f, open(dst, "w", encoding="utf-8") as out:
    for line in f:
        if line.startswith("f "):
            corners = line.split()[1:]
            out.write("f " + " ".join(reversed(corners)) + "\n")
        else:
            out.write(line)
