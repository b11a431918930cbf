#!/usr/bin/env python3
"""Charts of tetvr stats files (tetvr render --stats), as PNG and SVG.

  per_rank_breakdown  stacked bars of the eleven time components per rank (Plates 3, 4)
  merge_by_rank       merge work and segments merged in against rank (the hot-spot pattern of section 7)
  scaling             frame time, speedup and efficiency against P, from several files (Figures 8, 9)
  imbalance           the time delay due to imbalanced load against P (Figure 10)
  threads             per thread of each rank: scan, merge and other busy time, and the
                      threads' imbalance (max/mean busy) per frame (runs with 2+ threads)

Usage: plot_stats.py --out DIR stats.json [more.json ...]
"""
import argparse, json, os, sys

import matplotlib
matplotlib.use("Agg")
# Text in SVGs as text (searchable, editable), not outlines.
matplotlib.rcParams["svg.fonttype"] = "none"
import matplotlib.pyplot as plt

COMPONENTS = ["t_init", "t_scvt", "t_merge", "t_misc", "t_copy", "t_poll", "t_send", "t_recv",
              "send_wait", "recv_wait", "sync_wait"]
WAITS = ("send_wait", "recv_wait", "sync_wait")


def die(msg):
    """Bad input: one line naming the file, exit 2 (docs/cli.md), no traceback."""
    print(msg, file=sys.stderr)
    sys.exit(2)


def load(path):
    try:
        with open(path) as f:
            j = json.load(f)
    except OSError as e:
        die(f"tetvr plot: {path}: cannot open ({e.strerror})")
    except json.JSONDecodeError as e:
        die(f"tetvr plot: {path}: not JSON ({e.msg} at line {e.lineno})")
    if "frames" not in j or not j["frames"] or "ranks" not in j["frames"][0]:
        die(f"tetvr plot: {path}: not a tetvr stats file (no frames with per-rank data)")
    return j


def per_rank_means(j):
    """Mean over frames of every component, per rank."""
    frames = j["frames"]
    P = len(frames[0]["ranks"])
    comp = [[0.0] * P for _ in COMPONENTS]
    merged = [0.0] * P
    for f in frames:
        for r, rk in enumerate(f["ranks"]):
            for i, c in enumerate(COMPONENTS):
                comp[i][r] += rk["components"][c] / len(frames)
            merged[r] += rk["counters"]["segments_merged_in"] / len(frames)
    return P, comp, merged


# The inputs' (device, inode): no chart may overwrite one (docs/cli.md), by
# any name, symlink or hard link.
INPUTS = {}


def refuse_inputs(path):
    try:
        st = os.stat(path)
    except OSError:
        return
    src = INPUTS.get((st.st_dev, st.st_ino))
    if src is not None:
        die(f"tetvr plot: --out: {path} is an input of this run" +
            ("" if src == path else f" (the same file as {src})") + ": refusing to overwrite it")


def save(fig, out, name):
    for ext in ("png", "svg"):
        refuse_inputs(os.path.join(out, f"{name}.{ext}"))
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=110, bbox_inches="tight")
    plt.close(fig)


def title_of(j):
    s = j.get("settings", {})
    return (f"{os.path.basename(j.get('mesh', '?'))}, {j['machine']['ranks']} ranks, "
            f"{s.get('interleave', '?')} interleave, buffer depth {s.get('buffer_depth', '?')}, "
            f"poll every {s.get('poll_interval', '?')} cells")


def breakdown(j, out, suffix):
    P, comp, _ = per_rank_means(j)
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * P + 3), 4.5))
    bottom = [0.0] * P
    cmap = plt.get_cmap("tab20")
    for i, c in enumerate(COMPONENTS):
        ax.bar(range(P), comp[i], bottom=bottom, label=c, color=cmap(i))
        bottom = [b + v for b, v in zip(bottom, comp[i])]
    ax.set_xlabel("rank")
    ax.set_xticks(range(P) if P <= 32 else range(0, P, max(1, P // 16)))
    ax.set_ylabel("time per frame (s), mean over frames")
    ax.set_title("Where the time goes, per rank\n" + title_of(j), fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save(fig, out, "per_rank_breakdown" + suffix)


def merge_by_rank(j, out, suffix):
    P, comp, merged = per_rank_means(j)
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * P + 3), 4))
    ax.plot(range(P), comp[COMPONENTS.index("t_merge")], "o-", color="tab:red", label="t_merge (s)")
    ax.set_xlabel("rank")
    ax.set_xticks(range(P) if P <= 32 else range(0, P, max(1, P // 16)))
    ax.set_ylabel("merge time per frame (s)", color="tab:red")
    ax2 = ax.twinx()
    ax2.plot(range(P), [m / 1e6 for m in merged], "s--", color="tab:blue", label="segments merged in (millions)")
    ax2.set_ylabel("segments merged into the rank's pixels (millions)", color="tab:blue")
    ax.set_title("Merge work against rank (image-space load)\n" + title_of(j), fontsize=9)
    save(fig, out, "merge_by_rank" + suffix)


def scaling(runs, out):
    pts = []
    for j in runs:
        P = j["machine"]["ranks"]
        t = sum(f["time_s"] for f in j["frames"]) / len(j["frames"])
        busy = []
        for f in j["frames"]:
            b = [rk["wall_s"] - sum(rk["components"][w] for w in WAITS) for rk in f["ranks"]]
            busy.append(max(b) - sum(b) / len(b))
        pts.append((P, t, sum(busy) / len(busy)))
    pts.sort()
    Ps = [p[0] for p in pts]
    base = next((p for p in pts if p[0] == 1), pts[0])
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(Ps, [p[1] for p in pts], "o-")
    ax[0].set_xlabel("ranks P")
    ax[0].set_ylabel("mean frame time (s)")
    ax[0].set_title("Rendering time against P")
    ax[0].set_xscale("log", base=2)
    sp = [base[1] * base[0] / p[1] for p in pts]
    ax[1].plot(Ps, sp, "o-", label="speedup")
    ax[1].plot(Ps, Ps, ":", color="gray", label="ideal")
    ax[1].set_xlabel("ranks P")
    ax[1].set_ylabel("speedup over P = %d" % base[0])
    ax1b = ax[1].twinx()
    ax1b.plot(Ps, [s / p * base[0] * 100 for s, p in zip(sp, Ps)], "s--", color="tab:green", label="efficiency")
    ax1b.set_ylabel("parallel efficiency (%)", color="tab:green")
    ax1b.set_ylim(0, 110)
    ax[1].set_title("Speedup and parallel efficiency")
    ax[1].legend(loc="upper left", fontsize=8)
    save(fig, out, "scaling")
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(Ps, [p[2] * 1000 for p in pts], "o-", color="tab:purple")
    ax.set_xlabel("ranks P")
    ax.set_ylabel("delay (ms): max - mean of busy time over ranks")
    ax.set_title("Time delay due to imbalanced load")
    save(fig, out, "imbalance")


def threads(j, out, suffix):
    frames = j["frames"]
    T = len(frames[0]["ranks"][0].get("threads", []))
    if T < 2:
        return
    P = len(frames[0]["ranks"])
    labels, scan, merge, other = [], [], [], []
    for r in range(P):
        for t in range(T):
            s = m = b = 0.0
            for f in frames:
                th = f["ranks"][r]["threads"][t]
                s += th["t_scvt"] / len(frames)
                m += th["t_merge"] / len(frames)
                b += th["busy_s"] / len(frames)
            labels.append(f"r{r}.t{t}")
            scan.append(s), merge.append(m), other.append(max(0.0, b - s - m))
    fig, ax = plt.subplots(1, 2, figsize=(max(8, 0.4 * P * T + 6), 4))
    x = range(len(labels))
    ax[0].bar(x, scan, label="t_scvt", color="tab:blue")
    ax[0].bar(x, merge, bottom=scan, label="t_merge", color="tab:red")
    ax[0].bar(x, other, bottom=[a + b for a, b in zip(scan, merge)], label="other busy", color="tab:gray")
    ax[0].set_xticks(list(x), labels, rotation=90 if P * T > 16 else 0, fontsize=7)
    ax[0].set_xlabel("rank.thread")
    ax[0].set_ylabel("busy time per frame (s), mean over frames")
    ax[0].set_title("Each thread's work", fontsize=9)
    ax[0].legend(fontsize=7)
    imb = [max(rk["thread_imbalance"] for rk in f["ranks"]) for f in frames]
    ax[1].plot(range(len(frames)), imb, "o-", color="tab:purple")
    ax[1].axhline(1.0, color="gray", linestyle=":")
    ax[1].set_xlabel("frame")
    ax[1].set_ylabel("max/mean busy, worst rank")
    ax[1].set_title(f"{T} threads per rank, bands of {j.get('settings', {}).get('band_rows', '?')} rows", fontsize=9)
    fig.suptitle(title_of(j), fontsize=9)
    save(fig, out, "threads" + suffix)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="plots")
    ap.add_argument("stats", nargs="+")
    a = ap.parse_args()
    for p in a.stats:
        try:
            st = os.stat(p)
            INPUTS[(st.st_dev, st.st_ino)] = p
        except OSError:
            pass  # (load() reports it)
    refuse_inputs(a.out)
    if os.path.exists(a.out) and not os.path.isdir(a.out):
        die(f"tetvr plot: --out {a.out}: not a folder")
    runs = [load(p) for p in a.stats]
    # Every chart's name, checked before any is drawn.
    for k, j in enumerate(runs):
        machine = j.get("machine") if isinstance(j, dict) else None
        ranks = machine.get("ranks", "?") if isinstance(machine, dict) else "?"
        suffix = "" if len(runs) == 1 else f"_P{ranks}_{k}"
        for name in ("per_rank_breakdown", "merge_by_rank", "threads"):
            for ext in ("png", "svg"):
                refuse_inputs(os.path.join(a.out, f"{name}{suffix}.{ext}"))
    for name in ("scaling", "imbalance"):
        for ext in ("png", "svg"):
            refuse_inputs(os.path.join(a.out, f"{name}.{ext}"))
    os.makedirs(a.out, exist_ok=True)
    for k, j in enumerate(runs):
        try:
            suffix = "" if len(runs) == 1 else f"_P{j['machine']['ranks']}_{k}"
            breakdown(j, a.out, suffix)
            merge_by_rank(j, a.out, suffix)
            threads(j, a.out, suffix)
        except (KeyError, TypeError, ValueError, IndexError) as e:
            die(f"tetvr plot: {a.stats[k]}: not a tetvr stats file of schema tetvr-stats/1 ({type(e).__name__}: {e})")
    try:
        scaling(runs, a.out)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        die(f"tetvr plot: the stats files lack what the scaling chart needs ({type(e).__name__}: {e})")
    print("wrote", ", ".join(sorted(os.listdir(a.out))))


if __name__ == "__main__":
    main()
