"""Lists the compilation units the wheel's build needs that `cargo test --workspace` does not
build: crates a different feature set or profile would compile a second time after the tests.

    python crates/orient-py/scripts/check_wheel_reuse.py      # from anywhere in the repository

Expected, and not reported: the pyo3 and numpy crates with their own dependencies and the
extension itself (the tests never build them). Anything else makes `.ci/run`'s wheel step
recompile it and everything above it; the output names the crate, so that the "not used by
the code" dependencies of crates/orient-py/Cargo.toml (features) or the dev profile of the
workspace Cargo.toml can make the two builds agree. Exit status 1 when there is such a unit.

It compares cargo's unit graphs (`--unit-graph`, printed without building anything; the flag
is unstable, so the script sets RUSTC_BOOTSTRAP=1 for these two cargo calls only). The wheel's
build is maturin's: `cargo rustc --profile dev --lib` on crates/orient-py.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
# Only the wheel builds these (and their build scripts).
EXPECTED = {"pyo3", "pyo3-ffi", "pyo3-macros", "pyo3-macros-backend", "pyo3-build-config",
            "numpy", "ndarray", "rustc-hash", "target-lexicon", "orient-py"}


def unit_graph(args):
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    out = subprocess.run(["cargo", *args, "-Z", "unstable-options", "--unit-graph"], cwd=ROOT,
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["units"]


def identities(units):
    """Each unit's identity: package, target, mode, features, profile and its dependencies'."""
    memo = {}

    def ident(i):
        if i not in memo:
            u = units[i]
            profile = {k: v for k, v in u["profile"].items() if k != "name"}
            deps = tuple(sorted(ident(d["index"]) for d in u["dependencies"]))
            memo[i] = hash((u["pkg_id"], u["target"]["name"], tuple(u["target"]["kind"]),
                            u["mode"], tuple(u["features"]), json.dumps(profile, sort_keys=True),
                            deps))
        return memo[i]

    return {ident(i): u for i, u in enumerate(units)}


def package(u):
    """The package name of a unit's id (`registry+…#name@version` or `path+file://…/name#…`)."""
    pkg = u["pkg_id"]
    tail = pkg.split("#", 1)[1]
    if "@" in tail:
        return tail.split("@")[0]
    return pkg.split("#", 1)[0].rstrip("/").rsplit("/", 1)[-1]


def main() -> int:
    tests = identities(unit_graph(["test", "--workspace", "--no-run"]))
    wheel = identities(unit_graph(["rustc", "--profile", "dev", "--lib", "--manifest-path",
                                   str(ROOT / "crates" / "orient-py" / "Cargo.toml")]))
    extra = [u for k, u in wheel.items() if k not in tests and package(u) not in EXPECTED]
    print(f"{len(wheel)} units in the wheel's build, {len(extra)} of them not in the tests' build "
          f"(besides pyo3, numpy and the extension)")
    for u in sorted(extra, key=package):
        print(f"  {package(u)} {u['target']['name']} ({u['mode']}), features {u['features']}, "
              f"opt-level {u['profile']['opt_level']}, debuginfo {u['profile']['debuginfo']}")
    return 1 if extra else 0


if __name__ == "__main__":
    sys.exit(main())
