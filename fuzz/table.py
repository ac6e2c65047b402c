"""Prints the figures of libFuzzer runs as a Markdown table: one row per log given
(`fuzz/run.sh run TARGET RUNS > fuzz/logs/TARGET.log 2>&1`), from its last status line and its
final statistics (`-print_final_stats=1`). Usage: python3 fuzz/table.py fuzz/logs/*.log"""
import os
import re
import sys

print("| target | executions | exec/s | time s | coverage (edges) | features | corpus | peak RSS MB | result |")
print("|---|---|---|---|---|---|---|---|---|")
for path in sys.argv[1:]:
    text = open(path, errors="replace").read()
    status = re.findall(r"^#(\d+)\s+\w+\s+cov: (\d+) ft: (\d+) corp: (\d+)/(\S+)", text, re.M)
    stats = dict(re.findall(r"^stat::(\w+):\s+(\d+)", text, re.M))
    done = re.search(r"^Done (\d+) runs in (\d+) second", text, re.M)
    crash = re.search(r"Test unit written to (\S+)", text)
    execs, cov, ft, corp, size = status[-1] if status else ("?",) * 5
    runs = stats.get("number_of_executed_units", done.group(1) if done else execs)
    secs = done.group(2) if done else "?"
    result = "crash: " + os.path.basename(crash.group(1)) if crash else ("done" if done else "stopped")
    print(f"| {os.path.basename(path)[:-4]} | {int(runs):,} | {stats.get('average_exec_per_sec', '?')} | {secs} | "
          f"{cov} | {ft} | {corp} ({size}) | {stats.get('peak_rss_mb', '?')} | {result} |")
