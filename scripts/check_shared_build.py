#!/usr/bin/env python3
"""Checks that the benchmark alone and the whole workspace resolve every shared crate with the
same features, so that `make test-train` after `make test` (and `make train` after
`make build`) compiles only burn and the training crate, not a second copy of everything.

Cargo resolves features for the packages a command selects; the training crate's burn turns on
features of crates the benchmark uses too, and Cargo.toml turns them on for the benchmark as
well. This compares `cargo tree -p langgrasp` with `cargo tree --workspace` and names every
crate whose features differ, with the line to add to Cargo.toml. Exit 1 on a difference."""
import subprocess
import sys


def features(selection):
    out = subprocess.run(
        ["cargo", "tree", "--locked", *selection, "-e", "normal,build", "--prefix", "none",
         "--no-dedupe", "-f", "{p}|{f}"],
        check=True, capture_output=True, text=True).stdout
    found = {}
    for line in out.splitlines():
        if "|" not in line:
            continue
        package, feats = line.split("|", 1)
        found.setdefault(package.strip(), set()).update(f for f in feats.split(",") if f)
    return found


def main():
    alone = features(["-p", "langgrasp"])
    workspace = features(["--workspace"])
    drift = [(p, sorted(workspace[p] - alone[p])) for p in sorted(alone)
             if p in workspace and workspace[p] != alone[p]]
    for package, missing in drift:
        name, version = package.split()[:2]
        print(f"{name} {version}: the training crate turns on {', '.join(missing)}; add "
              f"`{name} = {{ version = \"{version.lstrip('v')}\", features = {missing} }}` to the "
              "shared-build list in Cargo.toml", file=sys.stderr)
    if drift:
        return 1
    print(f"check-shared-build: {len(alone)} crates, the same features for the benchmark and "
          "the workspace")
    return 0


if __name__ == "__main__":
    sys.exit(main())
