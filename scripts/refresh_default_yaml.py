"""Rewrites the values in config/default.yaml with the defaults the binary reports
(`run --check`), keeping the comments. Usage: python3 scripts/refresh_default_yaml.py [BIN]"""
import re
import subprocess
import sys

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/debug/obstacle_forecaster"
eff = subprocess.run([BIN, "run", "--check", "--ros-args", "-p", "obstacle_topics:=['/uav/pose']"], check=True,
                     capture_output=True, text=True).stdout
values = {}
for line in eff.splitlines()[2:]:
    k, _, v = line.strip().partition(": ")
    values[k] = v
out = []
for line in open("config/default.yaml").read().splitlines():
    m = re.match(r"^(\s+)(\w+): (.*?)(\s+#.*)?$", line)
    if m and m.group(2) in values and m.group(2) != "ros__parameters":
        line = "%s%s: %s%s" % (m.group(1), m.group(2), values[m.group(2)], m.group(4) or "")
    out.append(line)
present = {re.match(r"^\s+(\w+):", l).group(1) for l in out if re.match(r"^\s+(\w+):", l)}
missing = [k for k in values if k not in present and k != "use_sim_time"]
if missing:
    out.append("    # --- engine: keys added since the list above was written ---------------------------------")
    out += ["    %s: %s" % (k, values[k]) for k in missing]
open("config/default.yaml", "w").write("\n".join(out) + "\n")
print("values refreshed; added:", missing)
