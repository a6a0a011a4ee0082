"""Checks tools/blender/sfcarve_inspect.py from inside Blender; exits non-zero on a failure.

    blender -b --python-exit-code 1 --python tests/blender/check_inspect.py -- \
        CARVED.json FACTS.json UNCARVED_MESH WORKDIR

FACTS.json comes from grid_facts (C++/OpenVDB side). Voxel values and active counts are read
with pyopenvdb (python3-openvdb) inside Blender, from the file Blender's volume object loaded;
grid names, types and index->world matrices are Blender's own (VolumeGrid.matrix_object).
"""

import json
import math
import os
import sys

import bpy
import mathutils

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "blender"))
import sfcarve_inspect as si  # noqa: E402

failures = []


def check(ok, what):
    print("check_inspect: %s: %s" % ("ok  " if ok else "FAIL", what))
    if not ok:
        failures.append(what)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    carved_json, facts_json, uncarved_mesh, work = argv
    with open(facts_json) as f:
        facts = json.load(f)
    try:
        import pyopenvdb as vdb
    except ImportError:
        check(False, "pyopenvdb importable in Blender (apt-get install python3-openvdb)")
        return

    scene = si.build_scene(carved_json, cut="y")
    grids = scene["grids"]
    check(grids is not None and grids.type == "VOLUME", "a volume object reads the .vdb")
    names = sorted(g.name for g in grids.data.grids)
    check(names == ["cells", "shell", "voids"], "grids named cells, shell, voids (got %s)" % names)
    path = bpy.path.abspath(grids.data.filepath)
    for name in ("shell", "cells", "voids"):
        g = grids.data.grids.get(name)
        check(g is not None and g.data_type == "FLOAT", "grid %s is a float grid in Blender" % name)
        count = vdb.read(path, name).activeVoxelCount()
        check(count == facts["counts"][name], "grid %s: %d active voxels (C++ side: %d)"
              % (name, count, facts["counts"][name]))
    report = scene["report"]
    check(facts["counts"]["cells"] == report["lattice"]["cells"],
          "cells grid has one voxel per lattice cell (%d, report: %d)"
          % (facts["counts"]["cells"], report["lattice"]["cells"]))

    # Known world points through Blender's own transform of the voids grid.
    m = si.grid_matrix(grids, "voids")
    shear = abs(m[0][1]) + abs(m[0][2]) + abs(m[1][2]) + abs(m[2][0]) + abs(m[2][1])
    check(shear > 1e-3, "Blender keeps the shear of the voids transform (off-diagonal sum %.4f)"
          % shear)
    inv = m.inverted()
    voids = vdb.read(path, "voids")
    acc = voids.getConstAccessor()

    def lookup(p):
        x = inv @ mathutils.Vector(p)
        ijk = tuple(int(math.floor(c + 0.5)) for c in x)
        return ijk, acc.getValue(ijk)

    ijk, val = lookup(facts["void_point_mm"])
    check(list(ijk) == facts["void_voxel"] and val < 0.0,
          "void point %s mm -> Blender index %s (expected %s), value %.3f samples < 0"
          % (["%.3f" % c for c in facts["void_point_mm"]], ijk, facts["void_voxel"], val))
    ijk, val = lookup(facts["wall_point_mm"])
    check(val > 0.0, "wall point %s mm (solid cell %s) -> Blender index %s, value %.3f >= 0"
          % (["%.3f" % c for c in facts["wall_point_mm"]], facts["cells_index"], ijk, val))
    # The cells grid: the solid cell's centre lands on its own voxel through Blender's matrix.
    cinv = si.grid_matrix(grids, "cells").inverted()
    c = cinv @ mathutils.Vector(facts["wall_point_mm"])
    cijk = [int(math.floor(x + 0.5)) for x in c]
    check(cijk == facts["cells_index"], "wall point -> Blender cells index %s (expected %s)"
          % (cijk, facts["cells_index"]))

    # Centre of volume of the imported mesh against the report's measured centre of mass.
    com = scene["centre_of_volume"]
    meas = report["measured_on_mesh"]["com_mm"]
    d = math.dist(com, meas)
    check(d < 0.1, "Blender centre of volume %s vs report %s: %.4f mm < 0.1 mm"
          % (["%.3f" % x for x in com], ["%.3f" % x for x in meas], d))

    # The ground plane at the report's ground height, the support polygon on it and the
    # centre-of-mass marker at the report's measured centre of mass.
    ground = scene["ground"]
    gz = report["contact"]["ground_z_mm"]
    check(ground is not None and bpy.data.objects.get("ground") is ground and
          all(abs(v.co.z - gz) < 1e-6 for v in ground.data.vertices),
          "ground plane at the report's ground z %.4f mm" % gz)
    poly = scene["support_polygon"]
    pts = report["contact"]["support_polygon_mm"]
    check(poly is not None and len(poly.data.vertices) == len(pts) and
          all(abs(v.co.x - p[0]) < 1e-4 and abs(v.co.y - p[1]) < 1e-4
              for v, p in zip(poly.data.vertices, pts)),
          "support polygon object with the report's %d points" % len(pts))
    marker = scene["com_marker"]
    check(marker is not None and math.dist(tuple(marker.location), meas) < 1e-4,
          "centre-of-mass marker at the report's measured centre of mass")

    # Before / after: the uncarved input beside the carve; its centre of mass (Blender's centre
    # of volume) is outside the support polygon, the carve's inside.
    def inside(p, poly_pts):
        sides = []
        for k in range(len(poly_pts)):
            a, b = poly_pts[k], poly_pts[(k + 1) % len(poly_pts)]
            sides.append((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
        return all(x > 0 for x in sides) or all(x < 0 for x in sides)

    both = si.build_scene(carved_json, cut="y", beside=uncarved_mesh)
    before = bpy.data.objects.get("input_com_marker")
    before_poly = bpy.data.objects.get("input_support_polygon")
    check(both["input"] is not None and before is not None and before_poly is not None,
          "--beside: objects input, input_com_marker, input_support_polygon")
    if before is not None and before_poly is not None:
        dx = before_poly.data.vertices[0].co.x - pts[0][0]
        solid_xy = (before.location.x - dx, before.location.y)
        carved_xy = tuple(bpy.data.objects["com_marker"].location)[:2]
        check(not inside(solid_xy, pts) and inside(carved_xy, pts),
              "solid centre of mass %s outside the support polygon, carved %s inside"
              % (["%.2f" % c for c in solid_xy], ["%.2f" % c for c in carved_xy]))
    both_png = os.path.join(work, "before_after.png")
    si.render(both_png, both, size="240x120", samples=4)
    check(os.path.exists(both_png), "%s written" % both_png)

    # Renders: carved (cut-away, red voids) and the uncarved input, same settings.
    scene = si.build_scene(carved_json, cut="y")
    carved_png = os.path.join(work, "carved.png")
    si.render(carved_png, scene, size="160x120", samples=4)
    solid = si.build_scene(uncarved_mesh, cut="y", at=meas[1])
    solid_png = os.path.join(work, "uncarved.png")
    si.render(solid_png, solid, size="160x120", samples=4)
    for p in (carved_png, solid_png):
        check(os.path.exists(p) and os.path.getsize(p) > 0, "%s written" % p)
    if failures:
        return

    def red_pixels(p):
        img = bpy.data.images.load(p)
        px = list(img.pixels)
        n = 0
        for k in range(0, len(px), img.channels):
            r, g, b = px[k:k + 3]
            n += r > 0.5 and r > g + 0.25 and r > b + 0.25
        return n, px

    # Contrast: the corner of the picture (ground or world) is dark, and the support polygon
    # shows in green.
    img = bpy.data.images.load(carved_png)
    px = list(img.pixels)
    w, c = img.size[0], img.channels
    corner = px[(img.size[1] - 1) * w * c:(img.size[1] - 1) * w * c + 3]  # top-left pixel
    lum = 0.2126 * corner[0] + 0.7152 * corner[1] + 0.0722 * corner[2]
    check(lum < 0.45, "dark background: top-left pixel luminance %.3f < 0.45" % lum)
    green = sum(1 for k in range(0, len(px), c)
                if px[k + 1] > 0.4 and px[k + 1] > px[k] + 0.2 and px[k + 1] > px[k + 2] + 0.2)
    check(green > 20, "support polygon visible: %d green pixels" % green)

    rc, pc = red_pixels(carved_png)
    rs, ps = red_pixels(solid_png)
    diff = sum(1 for a, b in zip(pc, ps) if abs(a - b) > 0.05)
    check(len(pc) == len(ps) and diff > len(pc) // 100,
          "carved and uncarved renders differ (%d of %d channel values)" % (diff, len(pc)))
    check(rc > 100 and rs == 0, "red void pixels: carved %d, uncarved %d" % (rc, rs))


main()
if failures:
    print("check_inspect: %d check(s) failed" % len(failures))
    sys.exit(1)
print("check_inspect: all checks passed")
