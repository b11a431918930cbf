"""Fuzzing the viewer's message handler (messages.handle) with Hypothesis: random
text, random JSON, and structured messages (render with its surfaces, field, preset, range) whose
members are drawn from valid, extreme and wrong values, alone and in
sequences, on a real Engine and Viewer (viewer_harness.py). Every message
must get its answer (an error that says what is wrong, a reply, or a frame
within the size limit), with no internal error and nothing left queued.

Under pytest: a short, derandomised run, and every finding kept in
viewer_fuzz_findings/ replayed. The long run (issue 26: at least 30
CPU-minutes) is this file as a program:

    nice -n 10 build/pyenv/bin/python python/tests/test_viewer_fuzz.py --seconds 1800 [--seed N]

It prints the cases run and the CPU time used, and writes each failing
sequence (as Hypothesis shrinks it) to viewer_fuzz_findings/ as JSON:
{"messages": [text, ...], "why": ...}.
"""
import argparse
import faulthandler
import glob
import hashlib
import json
import math
import os
import resource
import sys
import time

import pytest

hypothesis = pytest.importorskip("hypothesis") if __name__ != "__main__" else __import__("hypothesis")
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from viewer_harness import Harness  # noqa: E402

FINDINGS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "viewer_fuzz_findings")
VIEWS = ["+x", "-x", "+y", "-y", "+z", "-z", "iso"]

# --- values: valid, extreme, wrong ------------------------------------------------------
finite = st.floats(allow_nan=False, allow_infinity=False)
extreme = st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1.7976931348623157e308, 5e-324, 2 ** 53, -1])
number = st.one_of(finite, extreme, st.integers(-2 ** 70, 2 ** 70), st.floats(-10, 10))
scalar = st.one_of(st.none(), st.booleans(), number, st.floats(), st.text(max_size=20))
any_json = st.recursive(scalar, lambda c: st.one_of(st.lists(c, max_size=6), st.dictionaries(st.text(max_size=8), c, max_size=6)),
                        max_leaves=30)
vec3 = st.one_of(st.lists(st.one_of(st.floats(-5, 5), number), min_size=3, max_size=3), any_json)


def maybe(strategy):
    """A member's value: mostly from `strategy`, sometimes any JSON at all."""
    return st.one_of(strategy, strategy, strategy, any_json)


camera = st.fixed_dictionaries(
    {"position": maybe(vec3), "focal_point": maybe(vec3), "view_up": maybe(vec3)},
    optional={"view_angle": maybe(st.one_of(st.floats(0, 180), number)), "parallel_projection": maybe(st.booleans()),
              "parallel_scale": maybe(number), "extra": any_json})
opacity = st.lists(st.lists(st.one_of(st.floats(-1, 3), number), min_size=2, max_size=2), min_size=0, max_size=300)
colors = st.lists(st.lists(st.one_of(st.floats(-1, 3), number), min_size=4, max_size=4), min_size=0, max_size=300)
tf = st.fixed_dictionaries(
    {"opacity": maybe(opacity), "unit_distance": maybe(st.one_of(st.floats(1e-6, 10), number))},
    optional={"colors": maybe(colors), "colormap": maybe(st.sampled_from(["viridis", "Cool to Warm", "Jet", "nope", ""])),
              "range": maybe(st.lists(number, min_size=2, max_size=2)),
              "background": maybe(st.lists(st.floats(-0.5, 1.5), min_size=3, max_size=3))})
size = st.one_of(st.lists(st.integers(-2, 80), min_size=2, max_size=2), st.lists(number, min_size=0, max_size=3), any_json)
field = st.one_of(st.sampled_from(["linear", "quadratic", "", "nope"]), any_json)

iso = st.fixed_dictionaries({"field": field, "value": maybe(st.one_of(st.floats(-1, 3), number))})
surfaces = st.fixed_dictionaries(
    {}, optional={"boundary": maybe(st.booleans()), "iso": maybe(st.lists(maybe(iso), max_size=6)),
                  "opacity": maybe(st.one_of(st.floats(-0.5, 1.5), number))})
render = st.fixed_dictionaries(
    {"type": st.just("render"), "camera": maybe(camera)},
    optional={"seq": maybe(st.integers(-2 ** 60, 2 ** 60)), "quality": maybe(st.sampled_from(["still", "interactive", "x"])),
              "size": size, "field": field, "tf": st.one_of(st.none(), maybe(tf)),
              "surfaces": st.one_of(st.none(), maybe(surfaces))})
range_msg = st.fixed_dictionaries({"type": st.just("range")}, optional={"field": field})
field_msg = st.fixed_dictionaries({"type": st.just("field")}, optional={"field": field})
preset = st.fixed_dictionaries(
    {"type": st.just("preset")},
    optional={"view": maybe(st.sampled_from(VIEWS)), "parallel": maybe(st.booleans()),
              "aspect": maybe(st.one_of(st.floats(1e-4, 1e4), number)), "field": field})
other = st.fixed_dictionaries({"type": st.one_of(st.text(max_size=10), any_json)}, optional={"x": any_json})
structured = st.one_of(render, render, field_msg, preset, range_msg, other, any_json)


def dumps(obj) -> str:
    return json.dumps(obj)  # NaN and Infinity appear as the non-standard tokens a hostile page can send


nesting = st.builds(lambda n, opener, closer, mid: opener * n + mid + closer * n,
                    st.integers(1, 40000), *[st.just(c) for c in ("[", "]")], st.sampled_from(["", "1", '"x"']))
deep_object = st.builds(lambda n: '{"type": "render", "camera": ' + '{"a": ' * n + "1" + "}" * n + "}",
                        st.integers(1, 20000))
message = st.one_of(st.builds(dumps, structured), st.builds(dumps, structured), st.text(max_size=200), nesting, deep_object,
                    st.builds(dumps, any_json))
sequence = st.lists(message, min_size=1, max_size=6)

_harness = None
LAST = {"texts": None, "messages": 0, "inflight": None}


def harness() -> Harness:
    global _harness
    if _harness is None:
        _harness = Harness()
    return _harness


def run_one(texts):
    LAST["texts"] = texts
    if LAST["inflight"]:  # the long run: what a crash of the process would leave behind
        with open(LAST["inflight"], "w") as f:
            json.dump({"messages": texts, "why": "the process died on it"}, f)
    harness().check(texts)
    LAST["messages"] += len(texts)
    LAST["texts"] = None


def _property(texts):
    run_one(texts)


def quick_settings(**kw):
    return settings(deadline=None, database=None, suppress_health_check=list(HealthCheck), **kw)


@quick_settings(max_examples=150, derandomize=True)
@given(sequence)
def test_handler_fuzz_quick(texts):
    run_one(texts)


def finding_files():
    return sorted(glob.glob(os.path.join(FINDINGS, "*.json")))


@pytest.mark.parametrize("path", finding_files(), ids=os.path.basename)
def test_findings_replay(path):
    with open(path) as f:
        case = json.load(f)
    harness().check(case["messages"])


def keep_finding(texts, why: str) -> str:
    os.makedirs(FINDINGS, exist_ok=True)
    blob = json.dumps({"messages": texts, "why": why}, indent=1)
    path = os.path.join(FINDINGS, "found_" + hashlib.sha1(blob.encode()).hexdigest()[:12] + ".json")
    with open(path, "w") as f:
        f.write(blob + "\n")
    return path


def cpu_seconds() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser(description="The long fuzz run of the viewer's message handler.")
    ap.add_argument("--seconds", type=float, default=1800, help="CPU seconds to spend (default: 1800)")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--batch", type=int, default=2000, help="examples per Hypothesis run")
    ap.add_argument("--inflight", default="/dev/shm/tetvr_viewer_fuzz_inflight.json",
                    help="the example being run, written before it runs (kept if the process dies)")
    a = ap.parse_args()
    faulthandler.enable()
    LAST["inflight"] = a.inflight
    cpu0, wall0, findings, runs = cpu_seconds(), time.time(), [], 0
    seed = a.seed if a.seed is not None else int.from_bytes(os.urandom(4), "little")
    while cpu_seconds() - cpu0 < a.seconds:
        prop = settings(deadline=None, database=None, suppress_health_check=list(HealthCheck),
                        max_examples=a.batch)(given(sequence)(_property))
        prop = hypothesis.seed(seed + runs)(prop)
        try:
            prop()
        except Exception as e:  # Hypothesis re-raises the shrunk example's failure; LAST holds that example
            texts = LAST["texts"] or []
            path = keep_finding(texts, f"{type(e).__name__}: {str(e)[:500]}")
            findings.append(path)
            print(f"finding: {path}: {type(e).__name__}: {str(e)[:200]}", flush=True)
            harness().close()
            globals()["_harness"] = None
        runs += 1
        used = cpu_seconds() - cpu0
        print(f"run {runs}: {LAST['messages']} messages so far, {used / 60:.1f} CPU-min, "
              f"{(time.time() - wall0) / 60:.1f} wall-min, {len(findings)} findings", flush=True)
    used = cpu_seconds() - cpu0
    print(f"viewer fuzz: seed {seed}, {runs} runs of up to {a.batch} examples, {LAST['messages']} messages handled, "
          f"{used / 60:.1f} CPU-minutes ({(time.time() - wall0) / 60:.1f} wall), {len(findings)} findings", flush=True)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
