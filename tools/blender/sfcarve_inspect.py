"""Inspect a carve in Blender: the carved mesh, the .vdb grids and a cut-away render.

Run (Blender 3.4, headless):
    blender -b --python tools/blender/sfcarve_inspect.py -- OUTDIR/NAME.json \
        [--png FILE] [--blend FILE] [--cut x|y|z|none] [--at MM] [--size WxH] [--samples N] \
        [--volume] [--beside INPUT_MESH]

The argument after "--" is a carve report (OUTDIR/NAME.json, written by `sfcarve carve`); the
mesh OUTDIR/NAME.stl (or .obj) and the grids OUTDIR/NAME.vdb beside it are loaded. A plain
mesh (.stl or .obj, e.g. the uncarved input) is accepted too: then there are no grids.

What the scene holds (world millimetres, 1 Blender unit = 1 mm, +z up):
  * "carved": the written mesh, all shells. Material slot 0 "outer" (opaque steel blue) on
    the outer surface, slot 1 "void" (red) on the void shells (inward-facing components:
    negative signed volume), slot 2 "section" (light tan) on faces made by the cut.
    Its origin is Blender's centre of volume of the mesh (ORIGIN_CENTER_OF_VOLUME), which
    for this mesh (outer surface outward, voids inward) is the carved solid's centroid.
  * "grids": a Volume object reading NAME.vdb: grids shell (SDF of the carvable region, mm),
    cells (one voxel per lattice cell, sheared lattice transform) and voids (void distance in
    samples on the sheared sample transform). Blender reads each grid's affine index->world
    map, shear included, into VolumeGrid.matrix_object. With --volume the voids grid (value
    < 0) is rendered as a faint orange volume, restricted to the side that the cut keeps;
    otherwise the volume object is in the scene (and the .blend) but not rendered.
  * A Boolean (exact) difference with a box removes the half of the model on the camera's
    side of the plane AXIS = AT (default: y at the report's measured centre of mass), so the
    section and the voids behind it are seen. --cut none keeps the whole model.
  * "ground": a dark plane at the ground height (the report's contact.ground_z_mm, else the
    lowest vertex); "support_polygon": the report's support polygon on it (green); and
    "com_marker": a magenta ball at the measured centre of mass with a plumb line down to the
    ground, so the picture shows whether the centre of mass lies over the polygon.
  * "water": for a float carve (the report has "float"), a translucent blue plane at the
    written mesh's waterline (float.stages.mesh.waterline_z_mm).
  * With --beside INPUT_MESH: "input", the uncarved mesh, to the left of the carve, cut the
    same way, with its own centre-of-mass marker over a copy of the support polygon (before /
    after in one picture).
  * An orthographic camera looking at the cut face, a key light (sun, with shadows) and a
    weaker fill light, a dark world, the "Standard" view transform (no Filmic washing out).
    Cycles on the CPU.
"""

import argparse
import json
import math
import os
import struct
import sys

import bpy
import mathutils

try:
    import numpy as np
except ImportError:  # Blender always ships numpy; keep the module importable regardless
    np = None


def parse_args(argv):
    if "--" in argv:
        argv = argv[argv.index("--") + 1:]
    else:
        argv = []
    p = argparse.ArgumentParser(prog="sfcarve_inspect.py")
    p.add_argument("input", help="OUTDIR/NAME.json carve report, or a .stl/.obj mesh")
    p.add_argument("--png", help="render a PNG to this file")
    p.add_argument("--blend", help="save the scene as this .blend file")
    p.add_argument("--cut", default="y", choices=["x", "y", "z", "none"],
                   help="axis of the cut-away plane (default y: the front half is removed)")
    p.add_argument("--at", type=float, default=None,
                   help="cut plane position, mm (default: measured centre of mass)")
    p.add_argument("--size", default="480x360", help="render size WxH, pixels")
    p.add_argument("--samples", type=int, default=32, help="Cycles samples")
    p.add_argument("--volume", action="store_true",
                   help="also render the voids grid as an orange volume (slower)")
    p.add_argument("--beside", metavar="MESH",
                   help="the uncarved input mesh, shown to the left of the carve (before / after)")
    return p.parse_args(argv)


# ---------------------------------------------------------------------------------------------
# Input files


def carve_paths(path):
    """(report dict or None, mesh path, vdb path or None) for a report or a plain mesh."""
    stem, ext = os.path.splitext(path)
    if ext.lower() == ".json":
        with open(path) as f:
            report = json.load(f)
        for e in (".stl", ".obj"):
            if os.path.exists(stem + e):
                mesh = stem + e
                break
        else:
            raise SystemExit("sfcarve_inspect: no %s.stl or .obj beside %s" % (stem, path))
        vdb = stem + ".vdb" if os.path.exists(stem + ".vdb") else None
        return report, mesh, vdb
    return None, path, None


def read_stl(path):
    """Vertices (welded on exact float32 positions) and triangles of a binary or ascii STL."""
    with open(path, "rb") as f:
        data = f.read()
    tris = []
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            if np is not None:
                rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                          ("a", "<u2")]), count=n, offset=84)
                pts = rec["v"].reshape(-1, 3)
                uniq, inv = np.unique(pts, axis=0, return_inverse=True)
                return uniq.astype(float).tolist(), inv.reshape(-1, 3).tolist()
            for t in range(n):
                v = struct.unpack_from("<9f", data, 84 + 50 * t + 12)
                tris.append((v[0:3], v[3:6], v[6:9]))
    if not tris:
        cur = []
        for line in data.decode("ascii", "replace").splitlines():
            w = line.split()
            if w and w[0] == "vertex":
                cur.append(tuple(float(x) for x in w[1:4]))
                if len(cur) == 3:
                    tris.append(tuple(cur))
                    cur = []
    index, verts, faces = {}, [], []
    for t in tris:
        face = []
        for v in t:
            if v not in index:
                index[v] = len(verts)
                verts.append(list(v))
            face.append(index[v])
        faces.append(face)
    return verts, faces


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                verts.append([float(x) for x in w[1:4]])
            elif w[0] == "f":
                idx = [int(x.split("/")[0]) for x in w[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    faces.append([idx[0], idx[k], idx[k + 1]])
    return verts, faces


def shells_of(verts, faces):
    """Component id per face (vertex-connected) and the signed volume of each component."""
    parent = list(range(len(verts)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for f in faces:
        ra = find(f[0])
        for v in f[1:]:
            rb = find(v)
            if ra != rb:
                parent[rb] = ra
    comp, ids = [], {}
    for f in faces:
        r = find(f[0])
        comp.append(ids.setdefault(r, len(ids)))
    vol = [0.0] * len(ids)
    for f, c in zip(faces, comp):
        a, b, d = (mathutils.Vector(verts[i]) for i in f)
        vol[c] += a.dot(b.cross(d)) / 6.0
    return comp, vol


# ---------------------------------------------------------------------------------------------
# Scene


def material(name, rgba, alpha=1.0, emission=0.0):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = rgba
    bsdf.inputs["Roughness"].default_value = 0.6
    bsdf.inputs["Specular"].default_value = 0.15  # matte: less sampling noise, truer colours
    if alpha < 1.0:
        bsdf.inputs["Alpha"].default_value = alpha
        m.blend_method = "BLEND"
    if emission > 0.0:
        bsdf.inputs["Emission"].default_value = rgba
        bsdf.inputs["Emission Strength"].default_value = emission
    m.diffuse_color = rgba
    return m


def load_mesh(path, name="carved"):
    """The mesh as object `name` with materials outer / void / section; returns (obj, info)."""
    if path.lower().endswith(".obj"):
        verts, faces = read_obj(path)
    else:
        verts, faces = read_stl(path)
    comp, vol = shells_of(verts, faces)
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.validate(clean_customdata=False)
    me.update()
    for m in (material("outer", (0.30, 0.42, 0.60, 1.0)),
              material("void", (0.85, 0.06, 0.04, 1.0), emission=0.25),
              material("section", (0.90, 0.74, 0.46, 1.0))):
        me.materials.append(m)
    void_comp = [v < 0.0 for v in vol]
    me.polygons.foreach_set("material_index", [1 if void_comp[c] else 0 for c in comp])
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    info = {"vertices": len(verts), "triangles": len(faces), "shells": len(vol),
            "void_shells": sum(void_comp), "signed_volume_mm3": sum(vol)}
    return obj, info


def centre_of_volume(obj):
    """Blender's centre of volume of obj's mesh (world mm): sets the origin there."""
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.origin_set(type="ORIGIN_CENTER_OF_VOLUME", center="MEDIAN")
    return tuple(obj.matrix_world.translation)


def load_grids(vdb_path, name="grids"):
    """A Volume object reading the .vdb; its grids loaded (names, matrices available)."""
    vol = bpy.data.volumes.new(name)
    vol.filepath = vdb_path
    obj = bpy.data.objects.new(name, vol)
    bpy.context.scene.collection.objects.link(obj)
    vol.grids.load()
    for g in vol.grids:
        g.load()
    return obj


def grid_matrix(vol_obj, grid_name):
    """Blender's index -> world matrix of a grid (object matrix times VolumeGrid.matrix_object)."""
    g = vol_obj.data.grids[grid_name]
    return vol_obj.matrix_world @ g.matrix_object


def voids_volume_material(cut_axis, cut_at, keep_sign):
    """Volume shader: density where voids < 0, only on the kept side of the cut."""
    m = bpy.data.materials.new("voids_volume")
    m.use_nodes = True
    nt = m.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    pv = nt.nodes.new("ShaderNodeVolumePrincipled")
    pv.inputs["Color"].default_value = (1.0, 0.5, 0.05, 1.0)
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = "voids"
    lt = nt.nodes.new("ShaderNodeMath")
    lt.operation = "LESS_THAN"
    lt.inputs[1].default_value = 0.0
    nt.links.new(attr.outputs["Fac"], lt.inputs[0])
    dens = nt.nodes.new("ShaderNodeMath")
    dens.operation = "MULTIPLY"
    dens.inputs[1].default_value = 0.4
    nt.links.new(lt.outputs[0], dens.inputs[0])
    if cut_axis is not None:
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        sep = nt.nodes.new("ShaderNodeSeparateXYZ")
        nt.links.new(geo.outputs["Position"], sep.inputs[0])
        side = nt.nodes.new("ShaderNodeMath")
        side.operation = "GREATER_THAN" if keep_sign > 0 else "LESS_THAN"
        side.inputs[1].default_value = cut_at
        nt.links.new(sep.outputs["XYZ".index(cut_axis.upper())], side.inputs[0])
        both = nt.nodes.new("ShaderNodeMath")
        both.operation = "MULTIPLY"
        nt.links.new(dens.outputs[0], both.inputs[0])
        nt.links.new(side.outputs[0], both.inputs[1])
        dens = both
    nt.links.new(dens.outputs[0], pv.inputs["Density"])
    nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
    return m


def add_cut(obj, axis, at, lo, hi):
    """Boolean difference with a box covering the camera's side of the plane axis = at."""
    k = "xyz".index(axis)
    size = [h - l for l, h in zip(lo, hi)]
    pad = max(size) * 0.5 + 1.0
    blo = [l - pad for l in lo]
    bhi = [h + pad for h in hi]
    # Camera side: -y for a y cut, -x for x, +z (from above) for z.
    if axis == "z":
        blo[k] = at
    else:
        bhi[k] = at
    me = bpy.data.meshes.new("cutter")
    corners = [(blo[0] if i & 1 == 0 else bhi[0], blo[1] if i & 2 == 0 else bhi[1],
                blo[2] if i & 4 == 0 else bhi[2]) for i in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    me.from_pydata(corners, [], quads)
    me.update()
    me.materials.append(obj.data.materials[2])  # the mesh's "section" slot
    cutter = bpy.data.objects.new("cutter", me)
    bpy.context.scene.collection.objects.link(cutter)
    cutter.hide_render = True
    cutter.hide_viewport = True
    mod = obj.modifiers.new("cut", "BOOLEAN")
    mod.operation = "DIFFERENCE"
    mod.solver = "EXACT"
    mod.object = cutter
    return cutter


def add_ground(z, lo, hi):
    """A dark ground plane at height z under the box lo..hi (and well beyond it)."""
    ext = max(b - a for a, b in zip(lo, hi))
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    r = 3.0 * ext
    me = bpy.data.meshes.new("ground")
    me.from_pydata([(cx - r, cy - r, z), (cx + r, cy - r, z), (cx + r, cy + r, z),
                    (cx - r, cy + r, z)], [], [(0, 1, 2, 3)])
    me.materials.append(material("ground", (0.05, 0.055, 0.065, 1.0)))
    ground = bpy.data.objects.new("ground", me)
    # Seen by the camera and shadowed, but no light bounces off it onto the model: the bounce
    # from a large sunlit plane is what makes a section noisy at a few samples.
    ground.visible_diffuse = False
    ground.visible_glossy = False
    bpy.context.scene.collection.objects.link(ground)
    return ground


def add_support_polygon(points, z, ext, name="support_polygon", dx=0.0):
    """The report's support polygon (xy, mm) as a green face just above the ground."""
    lift = 0.002 * ext  # just above the ground, so it is not z-fighting with it
    pm = bpy.data.meshes.new(name)
    pm.from_pydata([(p[0] + dx, p[1], z + lift) for p in points], [],
                   [list(range(len(points)))])
    pm.materials.append(material("support", (0.1, 0.75, 0.2, 1.0), emission=0.1))
    poly = bpy.data.objects.new(name, pm)
    poly.visible_diffuse = False
    poly.visible_glossy = False
    bpy.context.scene.collection.objects.link(poly)
    return poly


def add_com_marker(com, z, ext, name="com_marker"):
    """A magenta ball at the centre of mass and a plumb line from it down to the ground."""
    magenta = material("com", (0.75, 0.15, 1.0, 1.0), emission=0.5)
    rad = 0.025 * ext
    bpy.ops.mesh.primitive_uv_sphere_add(radius=rad, location=com, segments=24, ring_count=12)
    marker = bpy.context.active_object
    marker.name = name
    marker.data.materials.append(magenta)
    h = com[2] - z
    if h > 0:
        bpy.ops.mesh.primitive_cylinder_add(radius=0.25 * rad, depth=h, vertices=12,
                                            location=(com[0], com[1], z + h / 2))
        line = bpy.context.active_object
        line.name = name + "_plumb_line"
        line.data.materials.append(magenta)
    return marker


def add_water(z, lo, hi, name="water"):
    """A float carve's waterline: a translucent blue plane at height z around the model."""
    ext = max(b - a for a, b in zip(lo, hi))
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    r = 0.5 * ext + 0.25 * ext
    me = bpy.data.meshes.new(name)
    me.from_pydata([(cx - r, cy - r, z), (cx + r, cy - r, z), (cx + r, cy + r, z),
                    (cx - r, cy + r, z)], [], [(0, 1, 2, 3)])
    me.materials.append(material(name, (0.1, 0.45, 0.9, 1.0), alpha=0.35, emission=0.05))
    water = bpy.data.objects.new(name, me)
    water.visible_diffuse = False
    water.visible_glossy = False
    water.visible_shadow = False
    bpy.context.scene.collection.objects.link(water)
    return water


def bounds(obj):
    pts = [obj.matrix_world @ v.co for v in obj.data.vertices]
    return ([min(p[k] for p in pts) for k in range(3)], [max(p[k] for p in pts) for k in range(3)])


def setup_render(lo, hi, cut_axis, size, samples, labels=(), low_view=False):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.sample_clamp_indirect = 1.0  # fewer fireflies from the emissive voids
    scene.cycles.max_bounces = 4
    scene.cycles.transparent_max_bounces = 8
    scene.cycles.volume_step_rate = 4.0
    scene.cycles.seed = 1
    w, h = (int(x) for x in size.lower().split("x"))
    scene.render.resolution_x = w
    scene.render.resolution_y = h
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    scene.render.film_transparent = False
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (0.035, 0.04, 0.055, 1.0)
    world.node_tree.nodes["Background"].inputs[1].default_value = 1.0
    scene.world = world
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    centre = mathutils.Vector([(a + b) / 2 for a, b in zip(lo, hi)])
    ext = max(b - a for a, b in zip(lo, hi))
    # View direction: from the front-left, above; for an x cut from -x, for z from above.
    if cut_axis == "x":
        d = mathutils.Vector((-1.0, -0.45, 0.55))
    elif cut_axis == "z":
        d = mathutils.Vector((-0.35, -0.6, 1.0))
    elif low_view:  # nearly from the front: the lean over the support polygon shows best
        d = mathutils.Vector((-0.05, -1.0, 0.5))
    else:
        d = mathutils.Vector((-0.45, -1.0, 0.55))
    d.normalize()
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = ext * 1.6
    cam_data.clip_end = ext * 20
    cam = bpy.data.objects.new("camera", cam_data)
    cam.location = centre + d * ext * 4
    # Camera frame: local -Z looks at the model, local +Y is the world's up projected.
    fwd = -d
    right = fwd.cross(mathutils.Vector((0.0, 0.0, 1.0)))
    if right.length < 1e-6:
        right = mathutils.Vector((1.0, 0.0, 0.0))
    right.normalize()
    up = right.cross(fwd)
    cam.rotation_euler = mathutils.Matrix((right, up, d)).transposed().to_euler()
    scene.collection.objects.link(cam)
    scene.camera = cam
    # Key light from the camera's left and above, a weaker fill from its right (no shadows).
    for name, energy, to_light, shadow in (("key", 4.0, d + 1.0 * up - 0.8 * right, True),
                                           ("fill", 1.2, d + 0.2 * up + 1.0 * right, False)):
        data = bpy.data.lights.new(name, "SUN")
        data.energy = energy
        data.angle = math.radians(3)
        data.cycles.cast_shadow = shadow
        light = bpy.data.objects.new(name, data)
        # A sun shines along its local -Z: point -Z from the light towards the model.
        light.rotation_euler = (-to_light).to_track_quat("-Z", "Y").to_euler()
        scene.collection.objects.link(light)
    # Labels facing the camera (Blender's built-in font).
    white = material("label", (0.92, 0.92, 0.92, 1.0), emission=1.0)
    for text, where in labels:
        curve = bpy.data.curves.new("label_" + text, "FONT")
        curve.body = text
        curve.size = 0.07 * ext
        curve.align_x = "CENTER"
        curve.materials.append(white)
        label = bpy.data.objects.new("label_" + text, curve)
        label.location = where
        label.rotation_euler = cam.rotation_euler
        scene.collection.objects.link(label)


def build_scene(input_path, cut="y", at=None, render_volume=False, beside=None):
    """Loads everything; returns a dict with the objects and facts (used by the tests).

    beside: a mesh (the uncarved input) shown to the left of the carve, cut the same way, with
    its own centre-of-mass marker over the same support polygon: a before / after picture."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    report, mesh_path, vdb_path = carve_paths(input_path)
    obj, info = load_mesh(mesh_path)
    com = centre_of_volume(obj)
    # Bounds of the mesh in world mm (after origin_set the vertices moved, the object too).
    lo, hi = bounds(obj)
    ext = max(b - a for a, b in zip(lo, hi))
    grids = load_grids(vdb_path) if vdb_path else None
    cut_axis = None if cut == "none" else cut
    if cut_axis is not None:
        k = "xyz".index(cut_axis)
        if at is None:
            at = report["measured_on_mesh"]["com_mm"][k] if report else com[k]
        add_cut(obj, cut_axis, at, lo, hi)
    z = report["contact"]["ground_z_mm"] if report else lo[2]
    polygon_pts = report["contact"]["support_polygon_mm"] if report else []
    polygon = add_support_polygon(polygon_pts, z, ext) if len(polygon_pts) >= 3 else None
    marker = add_com_marker(tuple(report["measured_on_mesh"]["com_mm"]) if report else com, z, ext)
    before, labels = None, []
    if beside:
        before, _ = load_mesh(beside, name="input")
        before_com = centre_of_volume(before)
        blo, bhi = bounds(before)
        dx = lo[0] - bhi[0] - 0.25 * ext  # to the left of the carve, a quarter extent apart
        before.location.x += dx
        blo[0] += dx
        bhi[0] += dx
        if cut_axis is not None:
            add_cut(before, cut_axis, at, blo, bhi)
        if len(polygon_pts) >= 3:
            add_support_polygon(polygon_pts, z, ext, name="input_support_polygon", dx=dx)
        before_com = (before_com[0] + dx, before_com[1], before_com[2])
        add_com_marker(before_com, z, ext, name="input_com_marker")
        labels = [("solid", ((blo[0] + bhi[0]) / 2, (blo[1] + bhi[1]) / 2, bhi[2] + 0.06 * ext)),
                  ("carved", ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2] + 0.06 * ext))]
        lo = [min(a, b) for a, b in zip(lo, blo)]
        hi = [max(a, b) for a, b in zip(hi, bhi)]
        hi[2] += 0.12 * ext  # room for the labels
    ground = add_ground(z, lo, hi)
    water = None
    if report and "float" in report:
        water = add_water(report["float"]["stages"]["mesh"]["waterline_z_mm"], lo, hi)
    if grids is not None:
        if render_volume:
            keep = -1 if cut_axis == "z" else 1
            grids.data.materials.append(voids_volume_material(cut_axis, at, keep))
        else:
            grids.hide_render = True
    return {"report": report, "mesh_path": mesh_path, "vdb_path": vdb_path, "mesh": obj,
            "mesh_info": info, "centre_of_volume": com, "grids": grids, "lo": lo, "hi": hi,
            "cut_axis": cut_axis, "cut_at": at, "ground": ground, "support_polygon": polygon,
            "com_marker": marker, "input": before, "labels": labels, "water": water}


def render(path, facts, size="480x360", samples=32):
    setup_render(facts["lo"], facts["hi"], facts["cut_axis"], size, samples, facts["labels"],
                 bool(facts["labels"]))
    bpy.context.scene.render.filepath = os.path.abspath(path)
    bpy.ops.render.render(write_still=True)


def main():
    args = parse_args(sys.argv)
    facts = build_scene(args.input, args.cut, args.at, args.volume, args.beside)
    info = facts["mesh_info"]
    print("sfcarve_inspect: mesh %s: %d triangles, %d shells (%d voids)"
          % (facts["mesh_path"], info["triangles"], info["shells"], info["void_shells"]))
    print("sfcarve_inspect: Blender centre of volume (mm): %.4f %.4f %.4f"
          % facts["centre_of_volume"])
    if facts["report"]:
        m = facts["report"]["measured_on_mesh"]["com_mm"]
        d = math.dist(m, facts["centre_of_volume"])
        print("sfcarve_inspect: report measured com (mm): %.4f %.4f %.4f (distance %.4f mm)"
              % (m[0], m[1], m[2], d))
    if facts["grids"] is not None:
        for g in facts["grids"].data.grids:
            print("sfcarve_inspect: grid %-6s %s, index->world:" % (g.name, g.data_type))
            for row in grid_matrix(facts["grids"], g.name):
                print("    % .6f % .6f % .6f % .6f" % tuple(row))
    if args.png:
        render(args.png, facts, args.size, args.samples)
        print("sfcarve_inspect: wrote %s" % args.png)
    if args.blend:
        if not args.png:
            setup_render(facts["lo"], facts["hi"], facts["cut_axis"], args.size, args.samples,
                         facts["labels"], bool(facts["labels"]))
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.blend))
        print("sfcarve_inspect: wrote %s" % args.blend)


if __name__ == "__main__":
    main()
