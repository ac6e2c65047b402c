"""Regenerates docs/parameters.md from src/node/params.rs, src/engine/config.rs and the defaults
printed by `obstacle_forecaster run --check`. Usage: python3 scripts/gen_parameters_doc.py BIN"""
import re
import subprocess
import sys

import yaml

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/debug/obstacle_forecaster"
out_yaml = subprocess.run([BIN, "run", "--check", "--ros-args", "-p", "obstacle_topics:=['/uav/pose']"],
                          check=True, capture_output=True, text=True).stdout
d = yaml.safe_load(out_yaml)["obstacle_forecaster"]["ros__parameters"]
src = open("src/node/params.rs").read()
node = re.findall(r'spec\(\s*"(\w+)",\s*(.*?),\s*"([^"]*)",\s*(true|false),\s*"((?:[^"\\]|\\.)*)",?\s*\)', src, re.S)
cfg = open("src/engine/config.rs").read()
body = cfg[cfg.index("pub struct EngineConfig"):cfg.index("impl Default for EngineConfig")]
eng, doc = [], []
for line in body.splitlines():
    l = line.strip()
    if l.startswith("///"):
        doc.append(l[3:].strip())
    elif l.startswith("pub "):
        m = re.match(r"pub (\w+): (.*),", l)
        if m:
            eng.append((m.group(1), " ".join(doc)))
        doc = []
    elif l.startswith("// ---"):
        doc = []


def ty(v):
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "double"
    if isinstance(v, str):
        return "string"
    return "string[]" if not v or isinstance(v[0], str) else "double[]"


def fmt(v):
    if isinstance(v, list):
        return "[" + ", ".join(("'%s'" % x) if isinstance(x, str) else ("%.4g" % x) for x in v) + "]"
    if isinstance(v, str):
        return "'%s'" % v
    if isinstance(v, bool):
        return str(v).lower()
    return str(v)


def unit_of(k):
    for suf, u in [("_per_s", "1/s"), ("_mps2", "m/s²"), ("_mps", "m/s"), ("_s", "s")]:
        if k.endswith(suf):
            return u
    return "-"


def esc(s):
    return s.replace("|", "\\|").replace('\\"', '"')


head = open("scripts/parameters_head.md").read()
out = [head.rstrip("\n"), "", "## Node parameters", "",
       "| name | type | default | unit | run time | description |", "|---|---|---|---|---|---|"]
for name, _default, unit, rt, desc in node:
    out.append("| `%s` | %s | `%s` | %s | %s | %s |" % (name, ty(d[name]), fmt(d[name]), unit,
                                                      "yes" if rt == "true" else "no", esc(desc)))
out += ["", "## Engine parameters", "",
        "The engine's keys (`src/engine/config.rs`, the same names as `eval --config FILE`); all may be set at",
        "run time.", "", "| name | type | default | unit | description |", "|---|---|---|---|---|"]
for k, desc in eng:
    out.append("| `%s` | %s | `%s` | %s | %s |" % (k, ty(d[k]), fmt(d[k]), unit_of(k), esc(desc)))
out.append(open("scripts/parameters_tail.md").read().rstrip("\n"))
open("docs/parameters.md", "w").write("\n".join(out) + "\n")
print(len(node), "node keys,", len(eng), "engine keys")
