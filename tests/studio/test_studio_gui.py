#!/usr/bin/env python3
"""mrta-studio under a virtual X server (Xvfb + Mesa): renders frames and checks what
they show, drives the editor and the what-if tool with real X input (xdotool), opens bad files, runs
Improve plan while measuring the frames, and follows a 2-rank training run's directory.

Usage: test_studio_gui.py STUDIO MRTA
Exit 77 (skipped) only when no X server can be started.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

STUDIO, MRTA = sys.argv[1], sys.argv[2]
SKIP = 77
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def start_xvfb():
    if not shutil.which("Xvfb"):
        print("Xvfb not installed: skipping")
        sys.exit(SKIP)
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    number = b""
    deadline = time.time() + 20
    while time.time() < deadline:
        chunk = os.read(r, 16)
        if not chunk:
            break
        number += chunk
        if number.endswith(b"\n"):
            break
    os.close(r)
    if not number.strip():
        proc.kill()
        print("Xvfb did not start: skipping")
        sys.exit(SKIP)
    return proc, ":" + number.decode().strip()


xvfb, display = start_xvfb()
env = dict(os.environ, DISPLAY=display)
tmp = tempfile.mkdtemp(prefix="mrta-studio-test-")

from PIL import Image  # noqa: E402  (after the skip checks)


def studio(*args, timeout=180):
    cmd = [STUDIO, "--size", "1280x800", *args]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
    return p


def shot(name, *args):
    out = os.path.join(tmp, name + ".png")
    p = studio("--settings", os.path.join(tmp, "cfg-" + name), "--screenshot", out, *args)
    check(p.returncode == 0 and os.path.exists(out), f"{name}: screenshot written")
    with open(out + ".json") as f:
        meta = json.load(f)
    return Image.open(out).convert("RGB"), meta


def empty_spot(view):
    """A point of the area far from every marker, in the free part of the map:
    (screen x, screen y, world x, world y)."""
    x0, y0, x1, y1 = view["frame"]
    ppk, left, top = view["view"]["px_per_km"], view["view"]["x_at_left"], view["view"]["y_at_top"]
    best = None
    for gx in range(10):
        for gy in range(10):
            wx, wy = 0.05 + 0.1 * gx, 0.05 + 0.1 * gy
            sx, sy = (wx - left) * ppk, (top - wy) * ppk
            if not (x0 + 20 < sx < x1 - 220 and y0 + 140 < sy < y1 - 60):
                continue
            d = min((m["x"] - sx) ** 2 + (m["y"] - sy) ** 2 for m in view["markers"])
            if best is None or d > best[0]:
                best = (d, sx, sy, wx, wy)
    return best[1:]


def click_and_save(path, args, sx, sy, keys, tasks):
    """Runs the studio on `path` with `args`, presses `keys` and clicks at (sx, sy) with
    real X input, saves with Ctrl+S; the saved scenario once it holds `tasks` tasks, or None."""
    proc = subprocess.Popen([STUDIO, "--size", "1280x800", "--settings", path + ".cfg", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        found = subprocess.run(["xdotool", "search", "--sync", "--name", "MRTA Studio"], env=env, timeout=60,
                               capture_output=True, text=True)
        window = found.stdout.split()[0]
        time.sleep(1.0)
        # No window manager: give the window the input focus ourselves (GLFW reads the
        # pointer only while its window has the focus).
        subprocess.run(["xdotool", "windowfocus", "--sync", window], env=env, timeout=20)
        time.sleep(1.5)
        subprocess.run(["xdotool", "mousemove", str(int(sx)), str(int(sy))], env=env, check=True)
        time.sleep(0.3)
        for key in keys:  # held for a few frames: ImGui 1.86 samples the key state once per frame
            subprocess.run(["xdotool", "keydown", key], env=env, check=True)
            time.sleep(0.3)
            subprocess.run(["xdotool", "keyup", key], env=env, check=True)
            time.sleep(0.3)
        subprocess.run(["xdotool", "click", "1"], env=env, check=True)
        time.sleep(0.8)
        subprocess.run(["xdotool", "keydown", "ctrl", "keydown", "s"], env=env, check=True)
        time.sleep(0.3)
        subprocess.run(["xdotool", "keyup", "s", "keyup", "ctrl"], env=env, check=True)
        deadline = time.time() + 20
        while time.time() < deadline:
            with open(path) as f:
                data = json.load(f)
            if len(data["tasks"]) == tasks:
                return data
            time.sleep(0.3)
        return None
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()


def close(a, b, tol=40):
    return all(abs(int(x) - int(y)) <= tol for x, y in zip(a, b))


def near_colour(img, x, y, rgb, radius=1, tol=40):
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            px, py = int(round(x)) + dx, int(round(y)) + dy
            if 0 <= px < img.width and 0 <= py < img.height and close(img.getpixel((px, py)), rgb, tol):
                return True
    return False


def isolated(markers, m, dist=14):
    return all(o is m or (o["x"] - m["x"]) ** 2 + (o["y"] - m["y"]) ** 2 > dist * dist for o in markers)


def inside(meta, m):
    x0, y0, x1, y1 = meta["frame"]
    return x0 + 5 < m["x"] < x1 - 200 and y0 + 130 < m["y"] < y1 - 60  # clear of the legend and scale bar


try:
    # 1. What the map shows: depot, task and UAV colours at their projected positions.
    scenario = os.path.join(tmp, "paper.json")
    subprocess.run([MRTA, "gen", "--generator", "paper", "--tasks", "40", "--robots", "4", "--count", "1",
                    "--seed", "5", "--out", scenario], check=True, capture_output=True)
    early, m1 = shot("early", "--scenario", scenario, "--policy", "edf", "--time", "0.04")
    late, m2 = shot("late", "--scenario", scenario, "--policy", "edf", "--time", "5")
    check(m1["tasks"] == 40 and "plan" in m1, "early: the mission is planned")
    for img, meta, name in ((early, m1, "early"), (late, m2, "late")):
        markers = meta["markers"]
        depot = [m for m in markers if m["kind"] == "depot"][0]
        check(near_colour(img, depot["x"], depot["y"], depot["rgb"]), f"{name}: depot red at its position")
        tasks = [m for m in markers if m["kind"] == "task" and isolated(markers, m) and inside(meta, m)]
        good = sum(near_colour(img, m["x"], m["y"], m["rgb"]) for m in tasks)
        check(len(tasks) >= 8 and good >= 0.9 * len(tasks),
              f"{name}: {good}/{len(tasks)} isolated tasks show their state's colour")
        uavs = [m for m in markers if m["kind"] == "uav" and isolated(markers, m) and inside(meta, m)]
        good = sum(near_colour(img, m["x"], m["y"], m["rgb"], radius=2) for m in uavs)
        check(good == len(uavs) and (uavs or name == "late"),
              f"{name}: {good}/{len(uavs)} isolated UAVs drawn in their colour")
    # The tasks served in between change colour: pending (deadline colour) -> completed (white).
    before = {m["index"]: m for m in m1["markers"] if m["kind"] == "task"}
    after = {m["index"]: m for m in m2["markers"] if m["kind"] == "task"}
    changed = [i for i in before if before[i]["state"] == "pending" and after[i]["state"] == "completed"
               and isolated(m2["markers"], after[i]) and isolated(m1["markers"], before[i])
               and inside(m1, before[i])]
    check(len(changed) >= 3, f"{len(changed)} tasks went from pending to completed")
    flips = sum(near_colour(early, before[i]["x"], before[i]["y"], before[i]["rgb"]) and
                near_colour(late, after[i]["x"], after[i]["y"], (250, 250, 250)) and
                not near_colour(early, before[i]["x"], before[i]["y"], (250, 250, 250), radius=0, tol=20)
                for i in changed)
    check(changed and flips >= 0.9 * len(changed), f"{flips}/{len(changed)} of them change colour on screen")
    uav_moved = [a for a in m1["markers"] if a["kind"] == "uav"]
    uav_later = {a["index"]: a for a in m2["markers"] if a["kind"] == "uav"}
    check(any(abs(a["x"] - uav_later[a["index"]]["x"]) + abs(a["y"] - uav_later[a["index"]]["y"]) > 5 for a in uav_moved),
          "UAVs are elsewhere at the two times")

    # 2. A scripted click with the add-task tool adds a task, and Ctrl+S saves it.
    if shutil.which("xdotool"):
        edit = os.path.join(tmp, "edit.json")
        shutil.copy(scenario, edit)
        _, view = shot("editview", "--scenario", edit, "--policy", "edf", "--edit")
        ppk = view["view"]["px_per_km"]
        sx, sy, wx, wy = empty_spot(view)
        saved = click_and_save(edit, ["--scenario", edit, "--policy", "edf", "--edit"], sx, sy, [], 41)
        check(saved is not None, "the clicked task is in the saved file (41 tasks)")
        if saved:
            t = saved["tasks"][-1]
            tx, ty = t["x"], t["y"]
            err = ((tx - wx) ** 2 + (ty - wy) ** 2) ** 0.5 * ppk
            check(err < 3.0, f"the new task is where the click was ({err:.2f} px away)")
        # 2b. The what-if tool (R) with a real click at the playback time of a paused
        # mission reports a victim now: saved with its release at t, and the decisions
        # taken before t are those of the mission without it.
        live = os.path.join(tmp, "whatif.json")
        shutil.copy(scenario, live)
        _, first = shot("whatifend", "--scenario", live, "--policy", "slack")
        t = "%.6f" % (first["plan"]["end_h"] / 3)  # paused a third into the mission
        _, wview = shot("whatifview", "--scenario", live, "--policy", "slack", "--time", t)
        before_t = wview["plan"]["decisions_before"]
        sx, sy, _, _ = empty_spot(wview)
        saved = click_and_save(live, ["--scenario", live, "--policy", "slack", "--time", t], sx, sy, ["r"], 41)
        check(saved is not None, "what-if: the victim reported by the click is in the saved file (41 tasks)")
        if saved:
            new = saved["tasks"][-1]
            check(abs(new.get("release", 0) - float(t)) < 1e-5, f"what-if: reported at the playback time ({new.get('release')} h)")

            def trace(path):
                out = path + ".trace.jsonl"
                subprocess.run([MRTA, "eval", "-p", "slack", "-d", path, "--trace", out], check=True,
                               capture_output=True)
                with open(out) as f:
                    return json.loads(f.readline())["decisions"]
            a, b = trace(scenario), trace(live)
            check(before_t > 0 and a[:before_t] == b[:before_t],
                  f"what-if: the {before_t} decisions before t = {t} h are unchanged ({len(a)} -> {len(b)} decisions)")
            check(any(d[1] == 41 for d in b[before_t:]), "what-if: a UAV flies to the reported victim after t")
    else:
        check(False, "xdotool is installed (scripts/setup.sh)")

    # 3. Bad files give a message, never a crash.
    bad = os.path.join(tmp, "bad.json")
    with open(bad, "w") as f:
        f.write('{"area": [1, 1], "depot": [0.5, 0.5], "fleet": {"robots": 2, "range": 4, "capacity": 10, '
                '"speed": 10}, "tasks": [{"x": 0.2, "y": 0.3, "deadline": -1}]}')
    _, meta = shot("bad", "--scenario", bad)
    check("bad.json" in meta["error"] and "deadline" in meta["error"], "a bad scenario file: " + meta["error"])
    check(meta["tasks"] > 0 and "plan" in meta, "the studio still shows its default scenario")
    badw = os.path.join(tmp, "bad.bin")
    with open(badw, "wb") as f:
        f.write(b"MRTAWTS\x00garbage")
    _, meta = shot("badw", "--policy", "cam:" + badw, "--generate", "paper:30:20:1")
    check("bad.bin" in meta.get("plan_error", "") and "plan" not in meta,
          "a bad weight file: no plan, a message: " + meta.get("plan_error", ""))

    # 3b. Invalid UTF-8 in a scenario's path and in a file: the PNG and its sidecar are
    # written (U+FFFD for each bad byte), the studio does not abort.
    odd_dir = os.path.join(os.fsencode(tmp), b"odd-\xff\xfe")
    os.makedirs(odd_dir, exist_ok=True)
    good = os.path.join(odd_dir, b"good.json")
    with open(good, "wb") as f:
        f.write(b'{"name": "ok", "area": [1, 1], "depot": [0.5, 0.5], "fleet": {"robots": 2, "range": 4, '
                b'"capacity": 10, "speed": 10}, "tasks": [{"x": 0.2, "y": 0.3, "deadline": 0.5}]}')
    broken = os.path.join(odd_dir, b"broken.json")
    with open(broken, "wb") as f:
        f.write(b'{"name": "bad \xff name", "area": [1, 1]}')
    for name, scenario, field in (("utf8-path", good, "message"), ("utf8-content", broken, "error")):
        out = os.path.join(tmp, name + ".png")
        p = subprocess.run([STUDIO, "--size", "1280x800", "--settings", os.path.join(tmp, "cfg-" + name),
                            "--screenshot", out, "--scenario", scenario], env=env, capture_output=True, timeout=180)
        check(p.returncode == 0 and os.path.exists(out) and os.path.exists(out + ".json"),
              f"{name}: the PNG and its sidecar are written (exit {p.returncode}, {p.stderr[-300:]!r})")
        if os.path.exists(out + ".json"):
            with open(out + ".json", encoding="utf-8") as f:
                meta = json.load(f)
            check("\ufffd" in meta[field], f"{name}: the bad bytes are replaced: {meta[field]!r}")

    # 4. Settings persist: the theme written by one run is read by the next.
    cfg = os.path.join(tmp, "cfg-persist")
    os.makedirs(cfg, exist_ok=True)
    with open(os.path.join(cfg, "settings.ini"), "w") as f:
        f.write("theme=light\nrecent=/nowhere/x.json\n")
    studio("--settings", cfg, "--screenshot", os.path.join(tmp, "persist.png"), "--generate", "paper:20:3:1",
           "--policy", "edf")
    text = open(os.path.join(cfg, "settings.ini")).read()
    check("theme=light" in text and "recent=/nowhere/x.json" in text and "policy=edf" in text,
          "settings survive a run (theme, recent files, policy)")
    check(os.path.exists(os.path.join(cfg, "imgui.ini")), "the window layout is saved (imgui.ini)")

    # 5. Improve plan: the search runs on its own thread; the plan on the map gets better
    # while the UI thread's frames stay short.
    cam = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "assets", "policies", "cam-pooled.bin")
    out = os.path.join(tmp, "improve.json")
    p = studio("--settings", os.path.join(tmp, "cfg-improve"), "--generate", "paper:100:3:2", "--policy",
               "cam:" + cam, "--improve", "--measure-frames", "300", "--measure-out", out)
    check(p.returncode == 0 and os.path.exists(out), "improve: frames measured")
    if os.path.exists(out):
        r = json.load(open(out))
        check(r["cost_drops"] >= 1 and r["cost_last"] < r["cost_first"],
              f"improve: the plan shown improves ({r['cost_first']:.4f} -> {r['cost_last']:.4f}, "
              f"{r['cost_drops']} drops, {r['improve_rollouts']} rollouts)")
        check(r["cpu_ms_median"] < 40, f"improve: UI thread CPU per frame median {r['cpu_ms_median']:.1f} ms < 40 ms")

    # 6. Following a run another process trains: two data-parallel ranks of mrta train
    # write the run directory; the studio's dashboard reads its metrics as they grow.
    run = os.path.join(tmp, "followed-run")
    tiny = ["--set", "model.robots=4", "--set", "tasks_min=20", "--set", "tasks_max=20", "--set", "robots_min=4",
            "--set", "robots_max=4", "--set", "batch=8", "--set", "instances_per_epoch=64", "--set",
            "baseline_instances=24", "--set", "validation_instances=24", "--set", "threads=1", "--set", "epochs=5000"]
    trainer = subprocess.Popen([MRTA, "train", "--nproc", "2", "--out", run, *tiny], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    try:
        metrics = os.path.join(run, "metrics.jsonl")
        deadline = time.time() + 120
        while time.time() < deadline and not (os.path.exists(metrics) and os.path.getsize(metrics) > 0):
            time.sleep(0.2)
        check(os.path.exists(metrics) and os.path.getsize(metrics) > 0, "follow: the 2-rank run writes metrics")
        out = os.path.join(tmp, "follow.json")
        p = studio("--settings", os.path.join(tmp, "cfg-follow"), "--generate", "paper:20:4:1", "--policy", "edf",
                   "--follow-run", run, "--measure-frames", "600", "--measure-out", out)
        check(p.returncode == 0 and os.path.exists(out), "follow: frames measured")
        if os.path.exists(out):
            r = json.load(open(out))
            check(r["training_following"] == run, "follow: the dashboard follows the run directory")
            check(r["training_steps_first"] >= 1 and r["training_steps_last"] > r["training_steps_first"],
                  f"follow: the dashboard's steps grow with the run ({r['training_steps_first']} -> "
                  f"{r['training_steps_last']})")
        check(trainer.poll() is None, "follow: the run was still training meanwhile (read-only follower)")
    finally:
        trainer.terminate()  # SIGTERM: every rank stops at a step boundary with a checkpoint
        trainer.wait(timeout=120)
finally:
    xvfb.terminate()
    shutil.rmtree(tmp, ignore_errors=True)

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
