"""Prints the RIHS01 type hash rosidl generates for every message of an interface package, as JSON
{type name: hash}. Uses rosidl's own code (rosidl_adapter's .msg -> .idl conversion and
rosidl_generator_type_description's hashing), with the type descriptions of the dependencies that the
ros-jazzy-* message wheels install under <venv>/share.

Usage: rosidl_hash.py PACKAGE_DIR PACKAGE_NAME
"""
import contextlib
import json
import pathlib
import sys
import tempfile

from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_generator_type_description import generate_type_hash


def main():
    pkg_dir, pkg = pathlib.Path(sys.argv[1]), sys.argv[2]
    share = pathlib.Path(sys.prefix) / "share"
    out = pathlib.Path(tempfile.mkdtemp())
    idl_dir = out / "idl"
    (idl_dir / "msg").mkdir(parents=True)
    tuples = []
    for m in sorted((pkg_dir / "msg").glob("*.msg")):
        # rosidl_adapter reports each file on stdout: keep stdout for the result
        with contextlib.redirect_stdout(sys.stderr):
            convert_msg_to_idl(pkg_dir, pkg, m.relative_to(pkg_dir), idl_dir / "msg")
        tuples.append(f"{idl_dir}:msg/{m.stem}.idl")
    deps = [d.name for d in share.iterdir() if (d / "msg").is_dir()]
    args = {"package_name": pkg, "output_dir": str(out / "gen"), "idl_tuples": tuples,
            "include_paths": [f"{d}:{share / d}" for d in deps]}
    (out / "args.json").write_text(json.dumps(args))
    hashes = {}
    for f in generate_type_hash(str(out / "args.json")):
        top = json.loads(f.read_text())["type_hashes"][0]
        hashes[top["type_name"]] = top["hash_string"]
    print(json.dumps(hashes, sort_keys=True))


if __name__ == "__main__":
    main()
