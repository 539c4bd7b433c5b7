#!/usr/bin/python3
"""Stiff and extreme cases (issue #6): every run must either complete with finite output and bounded bond strain,
or stop with a diagnosis that says what happened and what to change, leaving no output file under its final name.
Usage (from the repository root; one benchmark at a time on the shared VM):

  nice -n 10 bench/extreme/matrix.py [--build build-wp] [--timeout 60] [--budget 20000] [--out bench/results/extreme/matrix.csv]

Design (a full cross product is 4 x 3 x 3 x 4 x 4 x 6 = 3456 runs per integrator, not affordable):
  one factor at a time around the base point N = 32, mu = 1.7e5, K = 16, sigma = 0.75, flow periodic, start straight:
    mu in {1e4, 1.7e5, 6.8e7, 1e8}, K in {1, 16, 1e3}, N in {8, 256, 1024}, sigma in {0.1, 0.5, 3, 10},
    flow in {periodic, steady, extension, none}, start in {straight, buckled, very_buckled, ring (ends 1.05 d apart),
    ring (ends 0.6 d apart: overlapping), hairpin (arms 1 d apart)};
  plus the corners at N = 8: mu in {1e4, 1e8} x K in {1, 1e3} x sigma in {0.1, 10} x every flow x start in
  {straight, ring 1.05};
  each with the default implicit integrator (rodasp, rtol 1e-10) and the paper's Cash-Karp (options/paper-cashkarp.opts)
  under the step budget --budget. One forcing period, 4 snapshots, -integ_monitor_summary.
Outcome per run: complete (exit 0, status complete, every snapshot finite, monitor max strain <= -integ_max_strain),
diagnosed (non-zero exit, a "time integration ..." diagnosis, no file under the final name and no temporary file),
timeout (not run to completion in --timeout s; recorded separately, not a failure), BAD (anything else)."""
import argparse, csv, glob, os, platform, re, subprocess, sys, tempfile, time
import numpy as np
import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
import starts  # noqa: E402

BASE = dict(N=32, mu="1.7e5", K="16", sigma="0.75", flow="periodic", start="straight")
LEVELS = dict(mu=["1e4", "1.7e5", "6.8e7", "1e8"], K=["1", "16", "1e3"], N=[8, 256, 1024], sigma=["0.1", "0.5", "3", "10"],
              flow=["periodic", "steady", "extension", "none"],
              start=["straight", "buckled", "very_buckled", "ring:1.05", "ring:0.6", "hairpin:1"])
INTEGRATORS = {"rodasp": [], "paper-ck5": ["-options_file", "options/paper-cashkarp.opts"]}


def design():
    pts, seen = [], set()
    def add(p, part):
        key = tuple(sorted(p.items()))
        if key not in seen:
            seen.add(key)
            pts.append((part, dict(p)))
    add(BASE, "base")
    for f, lv in LEVELS.items():
        for v in lv:
            add({**BASE, f: v}, f"ofat:{f}")
    for mu in ["1e4", "1e8"]:
        for K in ["1", "1e3"]:
            for sigma in ["0.1", "10"]:
                for flow in LEVELS["flow"]:
                    for start in ["straight", "ring:1.05"]:
                        add(dict(N=8, mu=mu, K=K, sigma=sigma, flow=flow, start=start), "corner")
    return pts


def classify(rc, txt, out, timed_out, timeout):
    tmp = glob.glob(out + ".tmp.*")
    exists = os.path.exists(out)
    res = dict(max_strain="", min_distance="", steps="", diagnosis="", file_left="")
    mon = [(float(a), float(b)) for a, b in re.findall(r"max bond strain ([0-9.e+-]+), min bead distance ([0-9.e+-]+) d", txt)]
    steps = [int(s) for s in re.findall(r"integ summary \[[^]]*\]: (\d+) steps", txt)]
    if mon:
        res["max_strain"] = f"{max(m[0] for m in mon):.3e}"
        res["min_distance"] = f"{min(m[1] for m in mon):.3f}"
        res["steps"] = sum(steps)
    if exists:
        st = h5py.File(out, "r")["trajectory"].attrs["status"]
        st = st.decode() if isinstance(st, bytes) else str(st)
        res["file_left"] = st
    if timed_out:
        res["outcome"] = f"timeout (not run to completion in {timeout:g} s)"
        if exists and not st.startswith("partial"):
            res["outcome"] = "BAD: timeout left a non-partial file"
        return res
    if rc == 0:
        if not exists:
            res["outcome"] = "BAD: exit 0 without a file"
            return res
        with h5py.File(out, "r") as f:
            g = f["trajectory"]
            finite = np.isfinite(g["positions"][...]).all() and np.isfinite(g["curvature"][...]).all()
        bounded = mon and max(m[0] for m in mon) <= 10
        res["outcome"] = "complete" if finite and bounded and res["file_left"] == "complete" else "BAD: complete run not finite/bounded"
        return res
    m = re.search(r"PETSC ERROR: (time integration [^\n]*)", txt)
    if m:
        d = m.group(1)
        res["diagnosis"] = d[:400]
        kind = ("strain guard" if "exceeds -integ_max_strain" in d else "non-finite state" if "non-finite" in d
                else "step budget" if "step budget" in d else "step collapse" if "collapsed" in d else "other")
        res["outcome"] = f"diagnosed: {kind}"
        if tmp:
            res["outcome"] = "BAD: diagnosed but a temporary file was left"
        elif exists and not res["file_left"].startswith("partial"):
            res["outcome"] = "BAD: diagnosed but a complete-looking file was left"
        return res
    m = re.search(r"PETSC ERROR: ([^\n]*)", txt)
    res["diagnosis"] = (m.group(1) if m else txt[-300:])[:400]
    res["outcome"] = f"BAD: exit {rc} without a time-integration diagnosis"
    return res


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--build", default="build-wp")
    p.add_argument("--timeout", type=float, default=60)
    p.add_argument("--budget", type=int, default=20000)
    p.add_argument("--out", default=os.path.join(HERE, "..", "results", "extreme", "matrix.csv"))
    p.add_argument("--only", default="", help="only design parts starting with this (e.g. corner, ofat:mu)")
    a = p.parse_args()
    exe = os.path.join(a.build, "orbitevolve")
    tmp = tempfile.mkdtemp(prefix="extreme-")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    rev = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    print(f"# extreme matrix: commit {rev}, {platform.node()}, {os.cpu_count()} cores, {cpu}, "
          f"{time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}, timeout {a.timeout:g} s, budget {a.budget}", flush=True)
    fields = ["part", "N", "mu", "K", "sigma", "flow", "start", "integrator", "outcome", "wall_s", "steps", "max_strain",
              "min_distance", "file_left", "diagnosis", "commit"]
    fh = open(a.out, "w", newline="")
    w = csv.DictWriter(fh, fieldnames=fields)
    w.writeheader()
    counts, t_all, k = {}, time.time(), 0
    for part, pt in design():
        if a.only and not part.startswith(a.only):
            continue
        init = []
        if pt["start"] != "straight":
            shape, _, gap = pt["start"].partition(":")
            sf = os.path.join(tmp, f"{shape}{gap}-{pt['N']}.h5")
            if not os.path.exists(sf):
                starts.make(shape, pt["N"], sf, a.build, float(gap or 1.05))
            init = ["-init", f"file:{sf}:1"]
        for name, opts in INTEGRATORS.items():
            k += 1
            out = os.path.join(tmp, f"run{k}.h5")
            cmd = [exe, "-N", str(pt["N"]), "-mu", pt["mu"], "-K", pt["K"], "-sigma", pt["sigma"], "-flow", pt["flow"]] + init + opts + [
                "-integ_ts_max_steps", str(a.budget), "-periods", "1", "-strobe", "4", "-integ_monitor_summary", "-quiet",
                "-progress", "0", "-o", out]
            t0 = time.time()
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
                rc, txt, to = r.returncode, r.stdout + r.stderr, False
            except subprocess.TimeoutExpired as e:
                rc, txt, to = -9, (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or ""), True
            wall = time.time() - t0
            res = classify(rc, txt, out, to, a.timeout)
            for f in glob.glob(out + "*"):
                os.remove(f)
            row = dict(part=part, integrator=name, wall_s=f"{wall:.2f}", commit=rev, **pt, **res)
            w.writerow({f: row.get(f, "") for f in fields})
            fh.flush()
            counts[res["outcome"].split(":")[0] if not res["outcome"].startswith("diagnosed") else res["outcome"]] = counts.get(
                res["outcome"].split(":")[0] if not res["outcome"].startswith("diagnosed") else res["outcome"], 0) + 1
            print(f"{part:12s} N={pt['N']:<5} mu={pt['mu']:6s} K={pt['K']:4s} sigma={pt['sigma']:4s} {pt['flow']:9s} "
                  f"{pt['start']:12s} {name:9s} {res['outcome'][:60]:40s} {wall:6.1f} s strain {res['max_strain']}", flush=True)
    fh.close()
    print(f"wrote {a.out}: {k} runs in {time.time() - t_all:.0f} s; outcomes {counts}", flush=True)


if __name__ == "__main__":
    main()
