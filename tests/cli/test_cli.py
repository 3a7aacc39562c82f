#!/usr/bin/python3
"""End-to-end tests of the `hairlod` program: help, info, simulate outputs, bad input.

Usage: test_cli.py HAIRLOD_BINARY REPO_ROOT [unittest options]

Standard library only. Every case uses a tiny scene written into a temporary folder, and
runs the program from another folder, so that paths inside a scene must resolve against
the scene's folder.
"""

import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import unittest

BINARY = None  # set from argv in main()
REPO_ROOT = None

TINY_SCENE = {"name": "tiny", "hair": {"strands": 200, "strips": 10}, "simulation": {"frames": 3}}
TINY_STRANDS = 200
TINY_STRIPS = 10
TINY_CLUSTERS = 30  # 10 strips × the default 3 clusters per strip

# .hair format (Cem Yuksel): 128-byte header, then the arrays the flags name
HAIR_HEADER = 128
HAIR_SEGMENTS, HAIR_POINTS, HAIR_THICKNESS, HAIR_TRANSPARENCY, HAIR_COLORS = 1, 2, 4, 8, 16


def run(args, cwd, timeout=120):
    """Runs the program; returns the CompletedProcess with text stdout and stderr."""
    return subprocess.run([BINARY] + list(args), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def parse_hair(data):
    """Parses .hair bytes into a dict; raises AssertionError when they are inconsistent."""
    assert len(data) >= HAIR_HEADER, "file shorter than the header: %d bytes" % len(data)
    magic, hair_count, point_count, flags, default_segments = struct.unpack_from("<4sIIII", data, 0)
    assert magic == b"HAIR", "magic %r" % magic
    assert flags & HAIR_POINTS, "no points array, flags %d" % flags
    at = HAIR_HEADER
    if flags & HAIR_SEGMENTS:
        segments = list(struct.unpack_from("<%dH" % hair_count, data, at))
        at += 2 * hair_count
    else:
        segments = [default_segments] * hair_count
    assert all(s >= 1 for s in segments), "a hair with 0 segments"
    assert sum(s + 1 for s in segments) == point_count, \
        "point_count %d, segments need %d" % (point_count, sum(s + 1 for s in segments))
    points = struct.unpack_from("<%df" % (3 * point_count), data, at)
    at += 12 * point_count
    thickness = None
    if flags & HAIR_THICKNESS:
        thickness = struct.unpack_from("<%df" % point_count, data, at)
        at += 4 * point_count
    if flags & HAIR_TRANSPARENCY:
        at += 4 * point_count
    colors = None
    if flags & HAIR_COLORS:
        colors = struct.unpack_from("<%df" % (3 * point_count), data, at)
        at += 12 * point_count
    assert at == len(data), "arrays end at byte %d, file has %d bytes" % (at, len(data))
    return {"hair_count": hair_count, "point_count": point_count, "flags": flags,
            "segments": segments, "points": points, "thickness": thickness, "colors": colors}


def make_hair(curves, segments_array=True):
    """Serialises a list of curves (lists of (x, y, z)) to .hair bytes, points only."""
    hair_count = len(curves)
    point_count = sum(len(c) for c in curves)
    flags = HAIR_POINTS | (HAIR_SEGMENTS if segments_array else 0)
    default_segments = len(curves[0]) - 1 if curves else 0
    header = struct.pack("<4sIIII", b"HAIR", hair_count, point_count, flags, default_segments)
    header += struct.pack("<5f", 1.0, 0.0, 1.0, 1.0, 1.0)
    header += b"test".ljust(88, b"\0")
    assert len(header) == HAIR_HEADER
    body = b""
    if segments_array:
        body += struct.pack("<%dH" % hair_count, *[len(c) - 1 for c in curves])
    for c in curves:
        for p in c:
            body += struct.pack("<3f", *p)
    return header + body


def sphere_obj(radius, rings, segments):
    """A closed latitude-longitude sphere as OBJ text, faces counter-clockwise outside."""
    lines = ["v 0 %g 0" % radius]
    for r in range(1, rings):
        theta = math.pi * r / rings
        for s in range(segments):
            phi = 2 * math.pi * s / segments
            lines.append("v %.6f %.6f %.6f" % (radius * math.sin(theta) * math.cos(phi),
                                               radius * math.cos(theta),
                                               radius * math.sin(theta) * math.sin(phi)))
    lines.append("v 0 %g 0" % -radius)
    bottom = 2 + (rings - 1) * segments  # 1-based index of the bottom pole

    def ring(r, s):  # 1-based index of vertex s on ring r (1 .. rings-1)
        return 2 + (r - 1) * segments + s % segments

    for s in range(segments):
        lines.append("f 1 %d %d" % (ring(1, s + 1), ring(1, s)))
        for r in range(1, rings - 1):
            a, b = ring(r, s), ring(r, s + 1)
            c, d = ring(r + 1, s + 1), ring(r + 1, s)
            lines.append("f %d %d %d" % (a, b, c))
            lines.append("f %d %d %d" % (a, c, d))
        lines.append("f %d %d %d" % (ring(rings - 1, s), ring(rings - 1, s + 1), bottom))
    return "\n".join(lines) + "\n"


def output_leftovers(out_dir):
    """Files a failed run must not leave: stats.json, .hair files, temporaries."""
    found = []
    if not os.path.exists(out_dir):
        return found
    for folder, _, files in os.walk(out_dir):
        for f in files:
            if f == "stats.json" or f.endswith(".hair") or ".tmp" in f:
                found.append(os.path.join(folder, f))
    return found


class CliTestCase(unittest.TestCase):
    """A temporary folder per test: scenes go in `scenes/`, the program runs in `cwd/`."""

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="hairlod-cli-")
        self.tmp = self._tmp.name
        self.scenes = os.path.join(self.tmp, "scenes")
        self.cwd = os.path.join(self.tmp, "cwd")
        os.makedirs(self.scenes)
        os.makedirs(self.cwd)

    def tearDown(self):
        self._tmp.cleanup()

    def write(self, name, content):
        """Writes a file into the scenes folder (str, bytes, or a dict as JSON); returns its path."""
        path = os.path.join(self.scenes, name)
        if isinstance(content, dict):
            content = json.dumps(content)
        mode = "wb" if isinstance(content, bytes) else "w"
        with open(path, mode) as f:
            f.write(content)
        return path

    def tiny_scene(self, name="tiny.json", **sections):
        """The tiny scene, with top-level objects merged in (e.g. hair={...})."""
        scene = json.loads(json.dumps(TINY_SCENE))
        for key, value in sections.items():
            if isinstance(value, dict) and isinstance(scene.get(key), dict):
                scene[key].update(value)
            else:
                scene[key] = value
        return self.write(name, scene)

    def simulate(self, scene, out, *extra):
        return run(["simulate", scene, "--out", out] + list(extra), cwd=self.cwd)

    def assert_one_line(self, result, what):
        lines = result.stderr.splitlines()
        self.assertEqual(len(lines), 1, "%s: expected one line on stderr, got %d:\n%s"
                         % (what, len(lines), result.stderr))
        self.assertTrue(result.stderr.endswith("\n"), "%s: stderr %r" % (what, result.stderr))
        return lines[0]

    def assert_bad_input(self, scene, names):
        """simulate and info on `scene` exit 2 with one line naming each of `names`, and
        simulate leaves nothing in its output folder."""
        out = os.path.join(self.tmp, "out")
        for command in ("simulate", "info"):
            with self.subTest(command=command):
                if command == "simulate":
                    result = self.simulate(scene, out, "--frames", "2")
                else:
                    result = run(["info", scene], cwd=self.cwd)
                what = "hairlod %s %s" % (command, os.path.basename(scene))
                self.assertNotEqual(result.returncode, 0, "%s succeeded" % what)
                self.assertGreaterEqual(result.returncode, 0,
                                        "%s died of signal %d\nstderr: %s"
                                        % (what, -result.returncode, result.stderr))
                self.assertEqual(result.returncode, 2, "%s: exit status\nstderr: %s"
                                 % (what, result.stderr))
                line = self.assert_one_line(result, what)
                for name in names:
                    self.assertIn(name, line, "%s: message does not name %r" % (what, name))
                self.assertEqual(output_leftovers(out), [], "%s left output behind" % what)


class HelpTest(CliTestCase):
    def test_help(self):
        for args in (["--help"], ["simulate", "--help"], ["info", "--help"], ["run", "--help"],
                     ["render", "--help"]):
            with self.subTest(args=args):
                result = run(args, cwd=self.cwd)
                self.assertEqual(result.returncode, 0, result.stderr)
                self.assertIn("Usage", result.stdout)
        self.assertIn("simulate", run(["--help"], cwd=self.cwd).stdout)
        self.assertIn("--frames", run(["simulate", "--help"], cwd=self.cwd).stdout)

    def test_no_subcommand_fails(self):
        result = run([], cwd=self.cwd)
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")

    def test_unknown_subcommand_fails(self):
        result = run(["rendr"], cwd=self.cwd)
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")


class InfoTest(CliTestCase):
    def test_info_prints_the_counts(self):
        scene = self.tiny_scene()
        result = run(["info", scene], cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        expected = "%d strands = %d clusters = %d strips" % (TINY_STRANDS, TINY_CLUSTERS,
                                                             TINY_STRIPS)
        self.assertIn(expected, result.stdout)
        self.assertIn("tiny", result.stdout)

    def test_info_says_what_each_section_keeps_of_its_rest_curves(self):
        # 20-point zig-zags: their turning asks for every point, so every point is kept; by
        # the style's rule (hair.file_nodes "style") fewer nodes keep less of the arc, and
        # simulate says so on stderr
        curves = []
        for i in range(TINY_STRANDS):
            x, z = (i % 20 - 10) * 0.005, (i // 20 - 5) * 0.005
            curves.append([(x + 0.004 * (k % 2), 0.09 - 0.01 * k, z) for k in range(20)])
        self.write("zigzag.hair", make_hair(curves))
        scene = self.tiny_scene(hair={"file": "zigzag.hair"})
        result = run(["info", scene], cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("sections keep 20–20 nodes of curves of 20–20 points", result.stdout)
        self.assertIn("arc length kept 100.0 % mean", result.stdout)
        self.assertIn("section    0: 20 nodes of  20 points", result.stdout)
        scene = self.tiny_scene("rule.json", hair={"file": "zigzag.hair", "file_nodes": "style"})
        result = run(["info", scene], cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("(hair.file_nodes \"style\")", result.stdout)
        self.assertNotIn("arc length kept 100.0 % mean", result.stdout)
        result = self.simulate(scene, os.path.join(self.tmp, "out"), "--frames", "1")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("note: ", result.stderr)
        self.assertIn("of their arc length at least", result.stderr)


class SimulateTest(CliTestCase):
    def test_writes_frames_and_stats(self):
        scene = self.tiny_scene()
        out = os.path.join(self.tmp, "out")
        result = self.simulate(scene, out, "--frames", "3", "--lod", "strands")
        self.assertEqual(result.returncode, 0, result.stderr)

        # the cache: exactly frames 1..3, each a consistent .hair of every strand
        cache = os.path.join(out, "cache")
        self.assertEqual(sorted(os.listdir(cache)),
                         ["frame_0001.hair", "frame_0002.hair", "frame_0003.hair"])
        point_counts = set()
        for f in sorted(os.listdir(cache)):
            with open(os.path.join(cache, f), "rb") as fh:
                hair = parse_hair(fh.read())
            self.assertEqual(hair["hair_count"], TINY_STRANDS, f)
            point_counts.add(hair["point_count"])
            self.assertTrue(all(math.isfinite(v) for v in hair["points"]), f)
            self.assertTrue(all(abs(v) < 10 for v in hair["points"]), f + ": points metres away")
            if hair["colors"] is not None:
                self.assertTrue(all(0.0 <= v <= 1.0 for v in hair["colors"]), f)
            if hair["thickness"] is not None:
                self.assertTrue(all(v > 0 for v in hair["thickness"]), f)
        self.assertEqual(len(point_counts), 1, "point count changes between frames")
        self.assertGreaterEqual(point_counts.pop(), 2 * TINY_STRANDS)

        # stats.json
        with open(os.path.join(out, "stats.json")) as fh:
            stats = json.load(fh)
        for key in ("scene", "strands", "clusters", "strips", "frames"):
            self.assertIn(key, stats)
        self.assertEqual(stats["scene"], "tiny")
        self.assertEqual(stats["strands"], TINY_STRANDS)
        self.assertEqual(stats["clusters"], TINY_CLUSTERS)
        self.assertEqual(stats["strips"], TINY_STRIPS)
        self.assertEqual(len(stats["frames"]), 3)
        numbers = ("dyn_ms", "collide_ms", "hidden_sections", "transitions",
                   "max_transition_jump_mm", "active_skeletons", "max_penetration_mm",
                   "hair_contacts", "head_contacts", "hair_pairs_tested", "max_length_error")
        for i, frame in enumerate(stats["frames"]):
            with self.subTest(frame=i + 1):
                self.assertEqual(frame["frame"], i + 1)
                for key in numbers:
                    self.assertIn(key, frame)
                for key in numbers + tuple(k for k in ("substeps", "resets") if k in frame):
                    self.assertIsInstance(frame[key], (int, float), key)
                    self.assertTrue(math.isfinite(frame[key]) and frame[key] >= 0, key)
                # a calm tiny scene needs no numerical safety net
                self.assertEqual(frame.get("resets", 0), 0)
                at = frame["sections_at"]
                self.assertEqual(sorted(at), ["cluster", "strand", "strip"])
                self.assertEqual(at["strip"] + at["cluster"] + at["strand"], TINY_STRIPS)
                self.assertEqual(at["strand"], TINY_STRIPS)  # --lod strands
                self.assertEqual(frame["active_skeletons"], TINY_STRANDS)

        # nothing temporary left behind
        for folder, _, files in os.walk(out):
            for f in files:
                self.assertNotIn(".tmp", f, os.path.join(folder, f))

    def test_thread_count_does_not_change_the_frames(self):
        scene = self.tiny_scene()
        frames = {}
        for threads in ("1", "2"):
            out = os.path.join(self.tmp, "out" + threads)
            result = self.simulate(scene, out, "--frames", "3", "--threads", threads)
            self.assertEqual(result.returncode, 0, result.stderr)
            cache = os.path.join(out, "cache")
            frames[threads] = {}
            for f in sorted(os.listdir(cache)):
                with open(os.path.join(cache, f), "rb") as fh:
                    frames[threads][f] = fh.read()
        self.assertEqual(sorted(frames["1"]), sorted(frames["2"]))
        self.assertEqual(len(frames["1"]), 3)
        for f in frames["1"]:
            self.assertTrue(frames["1"][f] == frames["2"][f],
                            "%s differs between --threads 1 and --threads 2" % f)

    def test_relative_hair_file_resolves_against_the_scene_folder(self):
        # 200 straight curves on a small grid above the head, 21 points each
        curves = []
        for i in range(TINY_STRANDS):
            x, z = (i % 20 - 10) * 0.005, (i // 20 - 5) * 0.005
            curves.append([(x, 0.09 - 0.01 * k, z) for k in range(21)])
        self.write("rest.hair", make_hair(curves))
        scene = self.tiny_scene(hair={"file": "rest.hair"})
        result = self.simulate(scene, os.path.join(self.tmp, "out"), "--frames", "1")
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_relative_head_mesh_resolves_against_the_scene_folder(self):
        self.write("sphere.obj", sphere_obj(0.09, 12, 24))
        scene = self.tiny_scene(head={"mesh": "sphere.obj"})
        result = run(["info", scene], cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("sphere.obj", result.stdout)
        result = self.simulate(scene, os.path.join(self.tmp, "out"), "--frames", "1")
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_fixed_lod_modes_keep_every_section_at_their_level(self):
        for mode, key, count in (("strands", "strand", TINY_STRANDS),
                                 ("clusters", "cluster", TINY_CLUSTERS),
                                 ("strips", "strip", TINY_STRIPS)):
            with self.subTest(mode=mode):
                out = os.path.join(self.tmp, "out-" + mode)
                result = self.simulate(self.tiny_scene(), out, "--frames", "3", "--lod", mode)
                self.assertEqual(result.returncode, 0, result.stderr)
                with open(os.path.join(out, "stats.json")) as fh:
                    stats = json.load(fh)
                self.assertEqual(stats["lod"], mode)
                for frame in stats["frames"]:
                    self.assertEqual(frame["sections_at"][key], TINY_STRIPS)
                    self.assertEqual(frame["active_skeletons"], count)
                    self.assertEqual(frame["transitions"], 0)
                # the cache holds every strand whatever level simulates them
                with open(os.path.join(out, "cache", "frame_0003.hair"), "rb") as fh:
                    self.assertEqual(parse_hair(fh.read())["hair_count"], TINY_STRANDS)

    def test_auto_lod_follows_the_camera(self):
        # a fixed camera far away: every section at strips; close up: at strands
        for distance, key in ((20.0, "strip"), (0.45, "strand")):
            with self.subTest(distance=distance):
                scene = self.tiny_scene(camera={"keyframes": [], "position": [0.0, 0.0, -distance],
                                                "target": [0.0, -0.1, 0.0]})
                out = os.path.join(self.tmp, "out-%g" % distance)
                result = self.simulate(scene, out, "--frames", "3", "--lod", "auto")
                self.assertEqual(result.returncode, 0, result.stderr)
                with open(os.path.join(out, "stats.json")) as fh:
                    stats = json.load(fh)
                last = stats["frames"][-1]
                visible = TINY_STRIPS - last["hidden_sections"]
                self.assertGreater(visible, 0)
                self.assertEqual(last["sections_at"][key], TINY_STRIPS if key == "strip" else visible)
                for frame in stats["frames"]:
                    self.assertLess(frame["max_transition_jump_mm"], 2.0)

    def test_unknown_lod_mode_is_refused(self):
        out = os.path.join(self.tmp, "out")
        result = self.simulate(self.tiny_scene(), out, "--frames", "2", "--lod", "fine")
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")
        self.assert_one_line(result, "--lod fine")

    def test_unwritable_output_folder(self):
        scene = self.tiny_scene()
        blocker = os.path.join(self.tmp, "file.txt")
        with open(blocker, "w") as fh:
            fh.write("not a folder\n")
        out = os.path.join(blocker, "sub")
        result = self.simulate(scene, out, "--frames", "2")
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")
        line = self.assert_one_line(result, "--out below a file")
        self.assertIn(out, line)
        with open(blocker) as fh:
            self.assertEqual(fh.read(), "not a folder\n")


def png_size(path):
    """(width, height) of a PNG file from its IHDR chunk."""
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", "%s is not a PNG" % path
    return struct.unpack(">II", head[16:24])


def has_ffmpeg():
    return any(os.access(os.path.join(d, "ffmpeg"), os.X_OK)
               for d in os.environ.get("PATH", "").split(os.pathsep) if d)


class RunTest(CliTestCase):
    """hairlod run and render: tiny scenes, tiny images, a few frames."""

    def run_scene(self, out, *extra, env=None, size="64x48"):
        scene = self.tiny_scene()
        return subprocess.run([BINARY, "run", scene, "--out", out, "--frames", "2",
                               "--size", size] + list(extra), cwd=self.cwd,
                              capture_output=True, text=True, timeout=300, env=env)

    def test_run_writes_frames_video_and_stats(self):
        out = os.path.join(self.tmp, "out")
        result = self.run_scene(out)
        self.assertEqual(result.returncode, 0, result.stderr)
        frames = sorted(os.listdir(os.path.join(out, "frames")))
        self.assertEqual(frames, ["frame_0001.png", "frame_0002.png"])
        for f in frames:
            self.assertEqual(png_size(os.path.join(out, "frames", f)), (64, 48))
        if has_ffmpeg():
            video = os.path.join(out, "tiny.mp4")
            self.assertTrue(os.path.getsize(video) > 0, video)
        with open(os.path.join(out, "stats.json")) as fh:
            stats = json.load(fh)
        self.assertEqual(stats["width"], 64)
        self.assertEqual(len(stats["frames"]), 2)
        for frame in stats["frames"]:
            for key in ("render_ms", "dyn_ms", "geometry_ms"):
                self.assertIsInstance(frame[key], (int, float), key)
                self.assertTrue(math.isfinite(frame[key]) and frame[key] >= 0, key)
        for folder, _, files in os.walk(out):
            for f in files:
                self.assertNotIn(".tmp", f, os.path.join(folder, f))

    def test_odd_size_is_refused(self):
        out = os.path.join(self.tmp, "out")
        result = self.run_scene(out, size="65x48")
        self.assertEqual(result.returncode, 2, result.stderr)
        line = self.assert_one_line(result, "--size 65x48")
        self.assertIn("--size", line)
        self.assertIn("even", line)

    def test_malformed_size_is_refused(self):
        result = self.run_scene(os.path.join(self.tmp, "out"), size="big")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("--size", self.assert_one_line(result, "--size big"))

    def test_unwritable_output_folder(self):
        blocker = os.path.join(self.tmp, "file.txt")
        with open(blocker, "w") as fh:
            fh.write("not a folder\n")
        out = os.path.join(blocker, "sub")
        result = self.run_scene(out)
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")
        self.assertIn(out, self.assert_one_line(result, "--out below a file"))

    def test_ffmpeg_missing_still_writes_the_frames(self):
        out = os.path.join(self.tmp, "out")
        env = dict(os.environ, PATH=os.path.join(self.tmp, "empty-bin"))
        result = self.run_scene(out, env=env)
        self.assertNotEqual(result.returncode, 0)
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")
        line = self.assert_one_line(result, "no ffmpeg")
        self.assertIn("ffmpeg", line)
        self.assertEqual(sorted(os.listdir(os.path.join(out, "frames"))),
                         ["frame_0001.png", "frame_0002.png"])
        self.assertFalse(os.path.exists(os.path.join(out, "tiny.mp4")))
        self.assertTrue(os.path.exists(os.path.join(out, "stats.json")))

    def test_render_a_cache(self):
        scene = self.tiny_scene()
        out = os.path.join(self.tmp, "out")
        result = self.simulate(scene, out, "--frames", "2")
        self.assertEqual(result.returncode, 0, result.stderr)
        result = run(["render", os.path.join(out, "cache"), "--scene", scene, "--size", "64x48",
                      "--no-video"], cwd=self.cwd, timeout=300)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(sorted(os.listdir(os.path.join(out, "frames"))),
                         ["frame_0001.png", "frame_0002.png"])
        with open(os.path.join(out, "stats.json")) as fh:
            stats = json.load(fh)
        # render_ms is added to the simulation's own frames
        self.assertEqual(len(stats["frames"]), 2)
        for frame in stats["frames"]:
            self.assertIn("dyn_ms", frame)
            self.assertGreaterEqual(frame["render_ms"], 0)

    def test_render_of_a_missing_cache_is_bad_input(self):
        result = run(["render", os.path.join(self.tmp, "nowhere")], cwd=self.cwd)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("nowhere", self.assert_one_line(result, "render nowhere"))


class BadSceneTest(CliTestCase):
    def test_json_syntax_error(self):
        scene = self.write("syntax.json", '{"hair": {"strands": 200, "strips": 10,}}')
        self.assert_bad_input(scene, ["syntax.json", "byte"])

    def test_unknown_field(self):
        scene = self.tiny_scene("unknown.json", hair={"strandz": 200})
        self.assert_bad_input(scene, ["unknown.json", "hair.strandz"])

    def test_wrong_type(self):
        scene = self.tiny_scene("type.json", hair={"strands": "many"})
        self.assert_bad_input(scene, ["type.json", "hair.strands"])

    def test_negative_length(self):
        scene = self.tiny_scene("negative.json", hair={"style": {"length": -0.2}})
        self.assert_bad_input(scene, ["negative.json", "hair.style.length"])

    def test_absurd_strand_count(self):
        scene = self.write("absurd.json", '{"hair": {"strands": 1e12, "strips": 10}}')
        self.assert_bad_input(scene, ["absurd.json", "hair.strands"])

    def test_missing_scene_file(self):
        scene = os.path.join(self.scenes, "nowhere.json")
        self.assert_bad_input(scene, ["nowhere.json"])


class BadHeadMeshTest(CliTestCase):
    def scene_with_mesh(self, mesh):
        return self.tiny_scene("mesh.json", head={"mesh": mesh})

    def test_missing_obj(self):
        self.assert_bad_input(self.scene_with_mesh("absent.obj"), ["absent.obj"])

    def test_garbage_obj(self):
        self.write("garbage.obj", bytes((i * 97 + 13) % 256 for i in range(300)))
        self.assert_bad_input(self.scene_with_mesh("garbage.obj"), ["garbage.obj"])

    def test_truncated_obj(self):
        self.write("truncated.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nv 0.1 0.")
        self.assert_bad_input(self.scene_with_mesh("truncated.obj"), ["truncated.obj", "line 5"])

    def test_obj_without_faces(self):
        self.write("nofaces.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\n")
        self.assert_bad_input(self.scene_with_mesh("nofaces.obj"), ["nofaces.obj"])


class BadHairFileTest(CliTestCase):
    def setUp(self):
        super().setUp()
        curves = [[(0.001 * i, 0.09 - 0.01 * k, 0.0) for k in range(11)] for i in range(20)]
        self.good = make_hair(curves)
        self.good_uniform = make_hair(curves, segments_array=False)

    def scene_with_hair(self, name, data):
        self.write(name, data)
        return self.tiny_scene("hairfile.json", hair={"file": name})

    def test_bad_magic(self):
        scene = self.scene_with_hair("magic.hair", b"HIAR" + self.good[4:])
        self.assert_bad_input(scene, ["magic.hair", "byte 0"])

    def test_truncated_header(self):
        scene = self.scene_with_hair("short.hair", self.good[:100])
        self.assert_bad_input(scene, ["short.hair", "byte"])

    def test_truncated_body(self):
        scene = self.scene_with_hair("cut.hair", self.good[:len(self.good) - 7])
        self.assert_bad_input(scene, ["cut.hair", "byte"])

    def test_point_count_larger_than_the_file(self):
        data = bytearray(self.good)
        struct.pack_into("<I", data, 8, 1000000000)
        scene = self.scene_with_hair("points.hair", bytes(data))
        self.assert_bad_input(scene, ["points.hair", "byte 8"])

    def test_hair_count_larger_than_the_file(self):
        data = bytearray(self.good)
        struct.pack_into("<I", data, 4, 1000000000)
        scene = self.scene_with_hair("hairs.hair", bytes(data))
        self.assert_bad_input(scene, ["hairs.hair", "byte 4"])

    def test_zero_segments_in_the_array(self):
        data = bytearray(self.good)
        struct.pack_into("<H", data, HAIR_HEADER + 2 * 3, 0)  # hair 3
        scene = self.scene_with_hair("zero.hair", bytes(data))
        self.assert_bad_input(scene, ["zero.hair", "byte %d" % (HAIR_HEADER + 6)])

    def test_absurd_coordinates_never_give_non_finite_frames(self):
        # finite but absurd points (1e30 m): either refused as bad input, or simulated into
        # frames whose every point is finite
        curves = [[(1e30 * (i % 20), 1e30 - 1e29 * k, 1e30 * (i // 20)) for k in range(5)]
                  for i in range(TINY_STRANDS)]
        self.write("huge.hair", make_hair(curves))
        scene = self.tiny_scene("hairfile.json", hair={"file": "huge.hair"})
        out = os.path.join(self.tmp, "out")
        result = self.simulate(scene, out, "--frames", "2")
        self.assertGreaterEqual(result.returncode, 0, "killed by a signal")
        if result.returncode != 0:
            self.assert_bad_input(scene, ["huge.hair"])
            return
        cache = os.path.join(out, "cache")
        for f in sorted(os.listdir(cache)):
            with open(os.path.join(cache, f), "rb") as fh:
                hair = parse_hair(fh.read())
            bad = sum(1 for v in hair["points"] if not math.isfinite(v))
            self.assertEqual(bad, 0, "%s: %d of %d coordinates are not finite (exit status 0)"
                             % (f, bad, len(hair["points"])))

    def test_zero_default_segments(self):
        data = bytearray(self.good_uniform)
        struct.pack_into("<I", data, 16, 0)
        scene = self.scene_with_hair("zerodefault.hair", bytes(data))
        self.assert_bad_input(scene, ["zerodefault.hair", "byte 16"])


def main():
    global BINARY, REPO_ROOT
    if len(sys.argv) < 3:
        sys.stderr.write("usage: test_cli.py HAIRLOD_BINARY REPO_ROOT [unittest options]\n")
        return 2
    BINARY = os.path.abspath(sys.argv[1])
    REPO_ROOT = os.path.abspath(sys.argv[2])
    if not os.access(BINARY, os.X_OK):
        sys.stderr.write("test_cli.py: %s is not an executable\n" % BINARY)
        return 2
    program = unittest.main(argv=[sys.argv[0]] + sys.argv[3:], exit=False, verbosity=2)
    return 0 if program.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
