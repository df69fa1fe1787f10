#!/usr/bin/env python3
"""Checks that the workspace's declared minimum Rust (rust-version) is true of its dependencies.

clippy's `incompatible_msrv` lint (on by default, denied in CI) checks our own use of the
standard library against the same number; this script checks that no crate in the build needs a
newer compiler than we declare. Language features (let chains need 1.88) can only be checked by
building with that compiler, which this machine cannot fetch.
"""
import json
import subprocess
import sys


def version(text):
    return tuple(int(part) for part in text.split("."))[:3] + (0,) * (3 - len(text.split(".")))


def main():
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--locked"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    used = {node["id"] for node in meta["resolve"]["nodes"]}
    ours = {p["id"]: p for p in meta["packages"] if p["id"] in meta["workspace_members"]}
    declared = {p["rust_version"] for p in ours.values()}
    if len(declared) != 1 or None in declared:
        sys.exit(f"error: workspace crates declare rust-version {sorted(map(str, declared))}: want one")
    minimum = declared.pop()
    too_new = [
        f"{p['name']} {p['version']} needs Rust {p['rust_version']}"
        for p in meta["packages"]
        if p["id"] in used and p.get("rust_version") and version(p["rust_version"]) > version(minimum)
    ]
    if too_new:
        sys.exit(f"error: rust-version = {minimum}, but\n  " + "\n  ".join(too_new))
    print(f"rust-version {minimum}: no dependency needs a newer compiler ({len(used)} crates)")


if __name__ == "__main__":
    main()
