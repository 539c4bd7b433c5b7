#!/usr/bin/python3
"""Plots and tables of the work-precision CSVs of wp.py. Usage:
  bench/work_precision/plot.py CSV [CSV...] [--png bench/results/work_precision/wp-N64.png] [--kappa] [--table]
One panel per case (N, start, mu, sigma): log error against log wall time, one line per method (tolerance
1e-3 .. 1e-10 along the line), the paper's configuration (Cash-Karp, atol 1e-6 paper units, max norm) as a star,
and the agreement of the two references as a dashed line (errors below it are not resolved).
--table prints, for each case and target map error, the fastest run that reaches it, and the default's and the
paper configuration's time for comparison (markdown)."""
import argparse, csv, math, sys
from collections import defaultdict

COLORS = {"ck5": "tab:red", "5dp": "tab:orange", "3bs": "tab:brown", "8vr": "tab:pink", "rodasp": "tab:blue", "rodas5p": "magenta",
          "ra34pw2": "tab:cyan", "rodas3": "tab:purple", "arkimex4": "tab:green", "bdf2": "tab:olive", "bdf4": "tab:gray"}


def load(paths):
    rows = []
    for p in paths:
        rows += list(csv.DictReader(open(p)))
    return rows


def cases(rows):
    c = defaultdict(list)
    for r in rows:
        c[(int(r["N"]), r["start"], float(r["mu"]), float(r["sigma"]))].append(r)
    return dict(sorted(c.items()))


def plot(rows, png, col):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cs = cases(rows)
    n = len(cs)
    nc = min(3, n)
    nr = math.ceil(n / nc)
    fig, axs = plt.subplots(nr, nc, figsize=(5.2 * nc, 4.0 * nr), squeeze=False)
    for ax, ((N, start, mu, sigma), rs) in zip(axs.flat, cs.items()):
        by = defaultdict(list)
        for r in rs:
            if r["status"] == "ok":
                by[r["method"]].append((float(r["wall_s"]), float(r[col]), r["tol"]))
        for m, pts in by.items():
            if m == "paper ck5":
                continue
            pts.sort(key=lambda p: -float(p[2]))
            ax.loglog([p[0] for p in pts], [max(p[1], 1e-16) for p in pts], "o-", ms=3, lw=1.2, color=COLORS.get(m), label=m)
        if "paper ck5" in by:
            w, e, _ = by["paper ck5"][0]
            ax.loglog([w], [max(e, 1e-16)], "*", ms=14, color="k", label="paper (ck5, atol 1e-6)")
        agree = float(rs[0]["ref_agreement"]) if rs[0]["ref_agreement"] not in ("", "nan") else None
        if agree and col == "map_error":
            ax.axhline(agree, ls="--", color="k", lw=0.8, label=f"references agree ({rs[0]['ref_b']})")
        over = sorted({r["method"] for r in rs if r["status"] != "ok"})
        ttl = f"N={N} {start} mu={mu:g} sigma={sigma:g}"
        if over:
            ttl += "\nnot ok: " + ", ".join(over)
        ax.set_title(ttl, fontsize=8)
        ax.set_xlabel("wall time per period [s]", fontsize=8)
        ax.set_ylabel("max |R - R_ref| / L" if col == "map_error" else "max |kappa - kappa_ref| [1/L]", fontsize=8)
        ax.grid(True, which="major", lw=0.3)
        ax.tick_params(labelsize=7)
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    h, l = axs.flat[0].get_legend_handles_labels()
    seen = {}
    for ax in list(axs.flat)[:n]:
        for hh, ll in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(ll if not ll.startswith("references") else "references agree", hh)
    fig.legend(list(seen.values()), list(seen.keys()), loc="lower center", ncol=min(6, len(seen)), fontsize=8)
    m0 = rows[0]
    fig.suptitle(f"one period, work-precision; commit {m0['commit']}\n{m0['machine']} (shared cores)", fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(png, dpi=80)
    print("wrote", png)


def table(rows, targets=(1e-4, 1e-6, 1e-8)):
    print("| N | start | mu | sigma | target error | fastest (method tol: s) | default rodas5p (tol: s) | rodasp (tol: s) | paper ck5: s, error | explicit ck5 (tol: s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (N, start, mu, sigma), rs in cases(rows).items():
        ok = [r for r in rs if r["status"] == "ok"]
        paper = next((r for r in ok if r["method"] == "paper ck5"), None)
        for t in targets:
            reach = [r for r in ok if float(r["map_error"]) <= t and r["method"] != "paper ck5"]
            def best(ms):
                c = [r for r in reach if r["method"] in ms]
                return min(c, key=lambda r: float(r["wall_s"])) if c else None
            f, d5, d, e = best({r["method"] for r in reach}), best({"rodas5p"}), best({"rodasp"}), best({"ck5"})
            fmt = lambda r: f"{r['method']} {r['tol']}: {float(r['wall_s']):.3g}" if r else "not reached"
            fmt2 = lambda r: f"{r['tol']}: {float(r['wall_s']):.3g}" if r else "not reached"
            pp = f"{float(paper['wall_s']):.3g}, {float(paper['map_error']):.1e}" if paper else "-"
            print(f"| {N} | {start} | {mu:g} | {sigma:g} | {t:g} | {fmt(f)} | {fmt2(d5)} | {fmt2(d)} | {pp} | {fmt2(e)} |")


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("csv", nargs="+")
    p.add_argument("--png", default=None)
    p.add_argument("--kappa", action="store_true", help="plot the kappa error instead of the position error")
    p.add_argument("--table", action="store_true")
    a = p.parse_args()
    rows = load(a.csv)
    if a.png:
        plot(rows, a.png, "kappa_error" if a.kappa else "map_error")
    if a.table:
        table(rows)
