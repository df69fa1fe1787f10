#!/usr/bin/env python3
"""Seeds fuzz/corpus/{obj_loader,json_loader} from scenes/ and tests/data/odd/.

OBJ seeds: each OBJ with its first MTL library appended after a `%%MTL%%` line and its
`mtllib` renamed to scene.mtl (the name the target writes it under); each MTL alone behind a
small lit OBJ. JSON seeds: each JSON scene with its first `obj` renamed to scene.obj and that
OBJ (and its MTL) appended after `%%OBJ%%` / `%%MTL%%` lines. The pipeline target decodes
structured input and starts from an empty corpus.
"""
import json
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent
MTL_SEP = b"\n%%MTL%%\n"
OBJ_SEP = b"\n%%OBJ%%\n"
SOURCES = [ROOT / "scenes", ROOT / "tests" / "data" / "odd", ROOT / "tests" / "data" / "odd" / "sub"]


def obj_with_mtl(path: pathlib.Path) -> bytes:
    data = path.read_bytes()
    m = re.search(rb"mtllib[ \t]+([^\r\n]*?)[ \t]*(\r?\n|$)", data)
    if not m:
        return data
    mtl = (path.parent / m.group(1).decode("utf-8", "replace")).resolve()
    renamed = data[: m.start(1)] + b"scene.mtl" + data[m.end(1):]
    if mtl.is_file():
        return renamed + MTL_SEP + mtl.read_bytes()
    return data


def main() -> None:
    obj_dir = ROOT / "fuzz" / "corpus" / "obj_loader"
    json_dir = ROOT / "fuzz" / "corpus" / "json_loader"
    for d in (obj_dir, json_dir, ROOT / "fuzz" / "corpus" / "pipeline"):
        d.mkdir(parents=True, exist_ok=True)
    lit = b"mtllib scene.mtl\nusemtl light\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    for src in SOURCES:
        for path in sorted(src.iterdir()):
            if not path.is_file():
                continue
            name = f"{src.name}_{path.name}".replace(" ", "_")
            if path.suffix == ".obj":
                (obj_dir / name).write_bytes(obj_with_mtl(path))
            elif path.suffix == ".mtl":
                (obj_dir / name).write_bytes(lit + MTL_SEP + path.read_bytes())
            elif path.suffix == ".json":
                text = path.read_text()
                seed = text.encode()
                refs = [o["obj"] for o in json.loads(text).get("objects", []) if "obj" in o]
                if refs:
                    seed = text.replace(json.dumps(refs[0]), '"scene.obj"', 1).encode()
                    seed += OBJ_SEP + obj_with_mtl(path.parent / refs[0])
                (json_dir / name).write_bytes(seed)


if __name__ == "__main__":
    main()
